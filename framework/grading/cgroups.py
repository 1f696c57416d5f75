"""One control group per sandboxed process tree: the kernel counts its memory and processes.

``RLIMIT_DATA`` does not count shared mappings (``mmap(-1, n)`` with ``MAP_SHARED``), files in a
tmpfs, or anything in other processes; ``RLIMIT_NPROC`` counts per uid, across every sandbox
that shares it. A cgroup counts all of it for exactly one sandbox: its ``memory`` controller
every page its processes charged (anonymous, shared, tmpfs and page cache; swap is off), its
``pids`` controller every process and thread in it.

Both layouts are supported, each controller on its own: cgroup v1 (a hierarchy per controller,
e.g. ``/sys/fs/cgroup/memory``; this machine and CI) and cgroup v2 (one unified hierarchy whose
``cgroup.controllers`` lists ``memory`` and ``pids``). :func:`detect` reads ``/proc/self/cgroup``
and ``/proc/self/mountinfo`` and takes, per controller, the v1 hierarchy if one has it, else v2.
A sandbox's group is made inside the grader's own group (``kickoff-<grader pid>-<n>``), so
whatever limit the grader itself runs under still holds, and is removed when the sandbox ends;
:func:`remove_stale` removes those of a grader that no longer runs.

Under v2 the grader's group must let its children use ``memory`` and ``pids`` (listed in its
``cgroup.subtree_control``, or allowed to be added there: a group holding processes cannot, so
run the grader where they are delegated, e.g. ``systemd-run --scope -p Delegate=yes``). Tested
here on v1 only (this machine has no v2 controllers).
"""

from __future__ import annotations

import itertools
import os
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from framework.process import process_alive

CONTROLLERS = ("memory", "pids")
PREFIX = "kickoff-"
_counter = itertools.count(1)
_lock = threading.Lock()


class CgroupUnavailable(RuntimeError):
    """No cgroup with the memory and pids controllers can be made here (no rights, none there)."""


@dataclass(frozen=True)
class Hierarchy:
    """Where one controller lives: cgroup version 1 or 2 and the grader's own group in it."""

    version: int
    base: Path


def _mounts(mountinfo: str) -> list[tuple[str, str, str, set[str]]]:
    """(mount point, root inside the hierarchy, file-system type, super options) of cgroups."""
    found: list[tuple[str, str, str, set[str]]] = []
    for line in mountinfo.splitlines():
        left, _, right = line.partition(" - ")
        fields, tail = left.split(), right.split()
        if len(fields) < 5 or len(tail) < 3 or tail[0] not in ("cgroup", "cgroup2"):
            continue
        found.append((fields[4].replace("\\040", " "), fields[3], tail[0],
                      set(tail[2].split(","))))
    return found


def _inside(mount: str, root: str, path: str) -> Path:
    relative = os.path.relpath(path, root) if path.startswith(root) else path.lstrip("/")
    return Path(mount) if relative in (".", "") else Path(mount) / relative


def detect(proc_cgroup: str | None = None, mountinfo: str | None = None) -> dict[str, Hierarchy]:
    """Per controller of :data:`CONTROLLERS`, where this process's group is (missing: none).

    Args:
        proc_cgroup: the text of ``/proc/self/cgroup`` (default: read it).
        mountinfo: the text of ``/proc/self/mountinfo`` (default: read it).
    """
    try:
        if proc_cgroup is None:
            proc_cgroup = Path("/proc/self/cgroup").read_text()
        if mountinfo is None:
            mountinfo = Path("/proc/self/mountinfo").read_text()
    except OSError:
        return {}
    lines = proc_cgroup.splitlines()
    v1: dict[str, str] = {}
    v2_path = None
    for line in lines:
        number, _, rest = line.partition(":")
        names, _, path = rest.partition(":")
        if number == "0" and names == "":
            v2_path = path
        for name in names.split(","):
            v1[name] = path
    mounts = _mounts(mountinfo)
    found: dict[str, Hierarchy] = {}
    for controller in CONTROLLERS:
        if controller in v1:
            for mount, root, kind, options in mounts:
                if kind == "cgroup" and controller in options:
                    found[controller] = Hierarchy(1, _inside(mount, root, v1[controller]))
                    break
    if v2_path is not None:
        for mount, root, kind, _ in mounts:
            if kind != "cgroup2":
                continue
            base = _inside(mount, root, v2_path)
            try:
                available = (base / "cgroup.controllers").read_text().split()
            except OSError:
                continue
            for controller in CONTROLLERS:
                if controller not in found and controller in available:
                    found[controller] = Hierarchy(2, base)
            break
    return found


def _write(path: Path, value: str) -> None:
    with open(path, "w") as stream:
        stream.write(value)


def _read_int(path: Path, key: str | None = None) -> int | None:
    try:
        text = path.read_text()
    except OSError:
        return None
    if key is None:
        try:
            return int(text.split()[0])
        except (ValueError, IndexError):
            return None
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] == key:
            return int(parts[1])
    return None


@dataclass
class Cgroup:
    """The group of one sandbox: one folder per controller (one folder for both under v2)."""

    folders: dict[str, Path]
    versions: dict[str, int]
    memory_bytes: int
    processes: int
    oom_kills: int = 0
    peak_memory_bytes: int | None = None
    pids_refused: int = 0
    removed: bool = field(default=False)

    def join(self) -> None:
        """Put the calling process in the group (a ``preexec_fn``: before bubblewrap starts)."""
        pid = str(os.getpid())
        for folder in dict.fromkeys(self.folders.values()):
            _write(folder / "cgroup.procs", pid)

    def _pids(self) -> set[int]:
        pids = set()
        for folder in dict.fromkeys(self.folders.values()):
            try:
                pids |= {int(p) for p in (folder / "cgroup.procs").read_text().split()}
            except (OSError, ValueError):
                pass
        return pids

    def read_counters(self) -> None:
        """Read the memory high-water mark, the OOM kills and the refused forks so far."""
        memory = self.folders.get("memory")
        if memory is not None:
            if self.versions["memory"] == 1:
                oom = _read_int(memory / "memory.oom_control", "oom_kill")
                peak = _read_int(memory / "memory.max_usage_in_bytes")
            else:
                oom = _read_int(memory / "memory.events", "oom_kill")
                peak = _read_int(memory / "memory.peak")
            self.oom_kills = max(self.oom_kills, oom or 0)
            if peak is not None:
                self.peak_memory_bytes = max(self.peak_memory_bytes or 0, peak)
        pids = self.folders.get("pids")
        if pids is not None:
            self.pids_refused = max(self.pids_refused, _read_int(pids / "pids.events", "max") or 0)

    def kill(self) -> None:
        """Kill every process still in the group."""
        for folder in dict.fromkeys(self.folders.values()):
            if (folder / "cgroup.kill").exists():
                try:
                    _write(folder / "cgroup.kill", "1")
                except OSError:
                    pass
        for _ in range(3):  # v1: a process may fork while we kill; the pids limit bounds it
            pids = self._pids()
            if not pids:
                break
            for pid in pids:
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass

    def remove(self, wait_s: float = 5.0) -> None:
        """Kill what is left, keep the counters, and remove the group's folders."""
        if self.removed:
            return
        self.read_counters()
        self.kill()
        deadline = time.monotonic() + wait_s
        for folder in dict.fromkeys(self.folders.values()):
            while True:
                try:
                    folder.rmdir()
                    break
                except FileNotFoundError:
                    break
                except OSError:
                    if time.monotonic() > deadline:
                        break
                    self.kill()
                    time.sleep(0.02)
        self.removed = True


def _enable_v2(base: Path) -> None:
    try:
        enabled = (base / "cgroup.subtree_control").read_text().split()
    except OSError as error:
        raise CgroupUnavailable(f"cannot read {base}/cgroup.subtree_control: {error}") from None
    wanted = [name for name in CONTROLLERS if name not in enabled]
    if wanted:
        try:
            _write(base / "cgroup.subtree_control", " ".join(f"+{name}" for name in wanted))
        except OSError as error:
            raise CgroupUnavailable(
                f"cannot enable {', '.join(wanted)} for child groups of {base} ({error}); run "
                f"the grader in a cgroup v2 group that delegates them, e.g. systemd-run --scope "
                f"-p Delegate=yes kickoff grade ...") from None


def create(memory_bytes: int, processes: int) -> Cgroup:
    """Make a new group for one sandbox with these limits (swap off).

    Raises:
        CgroupUnavailable: no memory or pids controller, or no right to make a group.
    """
    hierarchies = detect()
    missing = [name for name in CONTROLLERS if name not in hierarchies]
    if missing:
        raise CgroupUnavailable(f"no cgroup controller {', '.join(missing)} here (see "
                                f"/proc/self/cgroup and /proc/cgroups)")
    with _lock:
        name = f"{PREFIX}{os.getpid()}-{next(_counter)}"
    folders: dict[str, Path] = {}
    versions = {controller: h.version for controller, h in hierarchies.items()}
    group = Cgroup(folders, versions, memory_bytes, processes)
    try:
        for controller, hierarchy in hierarchies.items():
            folder = hierarchy.base / name
            if hierarchy.version == 2:
                _enable_v2(hierarchy.base)
            if folder not in folders.values():
                folder.mkdir()
            folders[controller] = folder
        memory, pids = folders["memory"], folders["pids"]
        if versions["memory"] == 1:
            _write(memory / "memory.limit_in_bytes", str(memory_bytes))
            if (memory / "memory.memsw.limit_in_bytes").exists():
                _write(memory / "memory.memsw.limit_in_bytes", str(memory_bytes))
            else:
                _write(memory / "memory.swappiness", "0")
        else:
            _write(memory / "memory.max", str(memory_bytes))
            if (memory / "memory.swap.max").exists():
                _write(memory / "memory.swap.max", "0")
        _write(pids / "pids.max", str(processes))
    except OSError as error:
        group.remove(wait_s=0.5)
        bases = ", ".join(sorted({str(h.base) for h in hierarchies.values()}))
        raise CgroupUnavailable(f"cannot make a cgroup for the sandbox ({error}); the grader "
                                f"needs the right to make groups in {bases} (root, or a "
                                f"delegated group)") from None
    return group


def remove_stale() -> list[str]:
    """Remove the groups of sandboxes whose grader no longer runs; return their names."""
    removed = []
    for controller, hierarchy in detect().items():
        try:
            entries = list(hierarchy.base.iterdir())
        except OSError:
            continue
        for folder in entries:
            name = folder.name
            if not (folder.is_dir() and name.startswith(PREFIX)):
                continue
            owner = name[len(PREFIX):].split("-")[0]
            if not owner.isdigit() or process_alive(int(owner)):
                continue
            group = Cgroup({controller: folder}, {controller: hierarchy.version}, 0, 0)
            group.remove(wait_s=1.0)
            if not folder.exists():
                removed.append(f"{controller}:{name}")
    return removed
