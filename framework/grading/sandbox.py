"""Run untrusted student code in its own process, with limits and a private view of the disk.

What a sandboxed process gets (kind ``"bwrap"``, the grader's default):

* **its own process** with resource limits set before it starts: CPU time (``RLIMIT_CPU``, SIGXCPU
  then SIGKILL), memory (``RLIMIT_DATA``: heap and private mappings, so that a big allocation is
  a ``MemoryError``; not ``RLIMIT_AS``, which breaks numpy's address-space reservations), size of
  a written file (``RLIMIT_FSIZE``), open files, and no core dumps;
* **its own cgroup** (:mod:`framework.grading.cgroups`, grading only): the kernel counts every
  page of the whole process tree (shared memory and tmpfs files too) against the memory limit,
  with swap off, and every process and thread against the ``pids`` limit of this sandbox alone;
* **a seccomp filter** (:mod:`framework.grading.seccomp`, installed by the program inside before
  any student code runs): no new processes, no sockets but the framework's, no ``ptrace``;
* **no network**: a new, empty network namespace (only a loopback device of its own; the host's
  127.0.0.1 is not reachable), plus new PID, IPC and UTS namespaces (it sees no other process);
* **a file-system view** made by bubblewrap (Debian package ``bubblewrap``): read-only ``/usr``,
  the Python installation and the virtual environment, the framework's ``framework/``,
  ``sim/`` and ``firmware/`` packages under ``/kickoff``, and the submission's files (read-only)
  in ``/submission``. Everything it can write is a size-limited tmpfs in memory (``/submission``,
  ``/tmp``, ``/dev/shm``; :class:`Limits`), never the host's disk. The rest of the checkout (the
  reference team, the hidden checks, other submissions, the grade files) is not in the view at
  all;
* **an unprivileged user**: when the grader runs as root, bubblewrap sets up the view as root and
  the code then runs as uid/gid ``60000 + slot`` with every capability dropped and
  ``no_new_privs`` set (``setpriv``); one uid per parallel job. Two grading runs on one machine
  share these uids, which is harmless: no limit counts per uid (the process limit is the
  cgroup's), and a sandbox sees no other sandbox's processes or files. As an ordinary user,
  bubblewrap makes an unprivileged user namespace instead.

Kind ``"plain"`` is the fallback for a student's own machine (``kickoff check``): the same
resource limits, but no namespaces and no private view. The grader refuses it unless told
``--unsafe-no-sandbox``.

Only the mechanics live here; what runs inside is :mod:`framework.grading.child`.
"""

from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from framework.grading import cgroups, seccomp
from framework.paths import REPOSITORY

FIRST_SANDBOX_UID = 60000
INSIDE_ROOT = "/kickoff"
INSIDE_WORK = "/submission"
DISK_ENVIRONMENT = "KICKOFF_DISK"
"""The environment variable listing the sandbox's writable tmpfs folders (``:``-separated)."""
SECCOMP_REQUIRED_ENVIRONMENT = seccomp.REQUIRED_ENVIRONMENT


class InfrastructureError(RuntimeError):
    """The grader could not run the submission (not the student's fault; never graded as such)."""


@dataclass(frozen=True)
class Limits:
    """Resource limits of one sandboxed process.

    Attributes:
        cpu_s: CPU seconds for the whole process (all checks of a submission share it).
        memory_bytes: memory of the whole sandbox (its cgroup: heap, shared memory, files in
            its tmpfs folders) and of the process's heap and private mappings (``RLIMIT_DATA``).
        processes: processes and threads in the sandbox (its cgroup's ``pids.max``; without a
            cgroup, ``RLIMIT_NPROC`` of its user).
        file_bytes: the largest file the process may write (``RLIMIT_FSIZE``).
        open_files: file descriptors (``RLIMIT_NOFILE``).
        submission_bytes: size of the tmpfs at ``/submission``.
        tmp_bytes: size of the tmpfs at ``/tmp``.
        shm_bytes: size of the tmpfs at ``/dev/shm``.
    """

    cpu_s: int = 30
    memory_bytes: int = 768 * 2**20
    processes: int = 64
    file_bytes: int = 8 * 2**20
    open_files: int = 128
    submission_bytes: int = 32 * 2**20
    tmp_bytes: int = 24 * 2**20
    shm_bytes: int = 8 * 2**20

    def tmpfs(self) -> dict[str, int]:
        """The sandbox's writable folders and their sizes (64 MiB in all by default)."""
        return {INSIDE_WORK: self.submission_bytes, "/tmp": self.tmp_bytes,
                "/dev/shm": self.shm_bytes}


STALE_SWEEP_S = 10.0
"""At most this often, a new sandbox's cgroup first removes those of processes that are gone."""
_last_sweep = -STALE_SWEEP_S
_live: set[SandboxedProcess] = set()
_live_lock = threading.Lock()
_stopping = threading.Event()


def stop_all() -> None:
    """Kill every running sandbox and refuse new ones (the grader is being stopped)."""
    _stopping.set()
    with _live_lock:
        running = list(_live)
    for process in running:
        process.kill()


def allow_new() -> None:
    """Start sandboxes again after :func:`stop_all` (a new grading run in this process)."""
    _stopping.clear()


def bwrap_path() -> str | None:
    """The bubblewrap executable, or None if it is not installed."""
    return shutil.which("bwrap")


def apply_limits(limits: Limits, group: cgroups.Cgroup | None = None) -> None:
    """Set the resource limits on this process and put it in ``group`` (a ``preexec_fn`` for the
    sandbox's child: everything bubblewrap then starts is in the group)."""
    if group is not None:
        group.join()
    resource.setrlimit(resource.RLIMIT_CPU, (limits.cpu_s, limits.cpu_s + 1))
    resource.setrlimit(resource.RLIMIT_DATA, (limits.memory_bytes, limits.memory_bytes))
    resource.setrlimit(resource.RLIMIT_FSIZE, (limits.file_bytes, limits.file_bytes))
    resource.setrlimit(resource.RLIMIT_NOFILE, (limits.open_files, limits.open_files))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if os.geteuid() != 0 and group is None:
        # As root without a cgroup the limit is set by setpriv's process after the uid change
        # (see command()): a root process is not held to RLIMIT_NPROC, and the bubblewrap
        # helper must still fork.
        resource.setrlimit(resource.RLIMIT_NPROC, (limits.processes, limits.processes))


def make_cgroup(limits: Limits, kind: str, strict: bool) -> cgroups.Cgroup | None:
    """The cgroup of a new sandbox, or None (kind ``plain``, or none possible and not ``strict``).

    Raises:
        InfrastructureError: ``strict`` and no cgroup can be made (grading needs one).
    """
    if kind == "plain":
        return None
    if _stopping.is_set():
        raise InfrastructureError("the grader is stopping; nothing more is started")
    global _last_sweep
    now = time.monotonic()
    if now - _last_sweep > STALE_SWEEP_S:   # a killed launcher (a match's SIGKILL) leaves its
        _last_sweep = now                   # groups behind; any user of sandboxes clears them
        cgroups.remove_stale()
    try:
        return cgroups.create(limits.memory_bytes, limits.processes)
    except cgroups.CgroupUnavailable as error:
        if strict:
            raise InfrastructureError(f"no cgroup for the sandbox's memory and process limits: "
                                      f"{error}") from None
        return None


def check_ready(kind: str, strict: bool) -> None:
    """Check before grading that sandboxes of ``kind`` can be made (bubblewrap, a cgroup, the
    seccomp filter), so that a broken grading machine grades nobody.

    Raises:
        InfrastructureError: what is missing, and how to fix it.
    """
    if kind == "plain":
        return
    if bwrap_path() is None:
        raise InfrastructureError("bubblewrap (bwrap) is not installed: apt-get install -y "
                                  "bubblewrap (tools/system-packages.sh), or grade with "
                                  "--unsafe-no-sandbox on a machine you do not mind the "
                                  "submissions damaging")
    if strict:
        group = make_cgroup(Limits(), kind, strict=True)
        if group is not None:
            group.remove()
        try:
            seccomp.program(seccomp.FUNCTION)
            if sys.platform != "linux" or os.uname().machine != "x86_64":
                raise seccomp.SeccompUnavailable(f"the seccomp filter is written for Linux on "
                                                 f"x86-64, not {os.uname().machine}")
        except seccomp.SeccompUnavailable as error:
            raise InfrastructureError(str(error)) from None


def submission_folder(work: Path, kind: str) -> str:
    """The submission's folder ``work`` as the sandboxed program sees it (``plain``: as is)."""
    return str(work) if kind == "plain" else INSIDE_WORK


def student_environment(work: Path, kind: str, seccomp_mode: str = seccomp.FUNCTION,
                        strict: bool = False, **extra: str) -> dict[str, str]:
    """The whole environment of a student's program in the sandbox (nothing of the grader's):
    the submission and the framework on ``PYTHONPATH``, a headless matplotlib, one thread per
    numerical library, a fixed hash seed, the seccomp filter the program inside installs
    (``seccomp_mode``; ``strict``: it must, or it stops before running student code) and the
    tmpfs folders it watches; ``extra`` adds or replaces variables."""
    path = (os.pathsep.join([str(work), str(REPOSITORY)]) if kind == "plain"
            else f"{INSIDE_ROOT}:{INSIDE_WORK}")
    environment = {"PYTHONPATH": path, "HOME": "/tmp", "PYTHONDONTWRITEBYTECODE": "1",
                   "MPLBACKEND": "Agg", "PYTHONHASHSEED": "0", "PATH": "/usr/bin:/bin",
                   "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "LANG": "C.UTF-8",
                   seccomp.ENVIRONMENT: seccomp_mode}
    if strict:
        environment[SECCOMP_REQUIRED_ENVIRONMENT] = "1"
    if kind != "plain":
        environment[DISK_ENVIRONMENT] = ":".join(Limits().tmpfs())
    return {**environment, **extra}


def _bind_with_parents(args: list[str], source: Path | str, inside: str, made: set[str]) -> None:
    parts = Path(inside).parts[1:-1]
    for depth in range(1, len(parts) + 1):
        parent = "/" + "/".join(parts[:depth])
        if parent not in made:
            args += ["--perms", "0755", "--dir", parent]
            made.add(parent)
    args += ["--ro-bind", str(source), inside]
    made.add(inside)


def python_roots() -> list[Path]:
    """The folders the running Python needs: its installation and the virtual environment."""
    roots = {Path(sys.base_prefix).resolve(), Path(sys.prefix).resolve()}
    executable = Path(sys.executable)
    roots.add(executable.resolve().parent.parent)
    return sorted(root for root in roots if not str(root).startswith("/usr"))


def _submission_args(work: Path, limits: Limits) -> list[str]:
    """``/submission`` as a tmpfs of its own size, holding ``work``'s files read-only."""
    args = ["--perms", "0777", "--size", str(limits.submission_bytes), "--tmpfs", INSIDE_WORK]
    for path in sorted(work.rglob("*")):
        if path.is_symlink():
            continue   # prepare_work copies regular files only; never follow a link
        inside = f"{INSIDE_WORK}/{path.relative_to(work).as_posix()}"
        if path.is_dir():
            args += ["--perms", "0777", "--dir", inside]
        elif path.is_file():
            args += ["--ro-bind", str(path), inside]
    return args


def command(argv: list[str], work: Path, kind: str, slot: int = 0,
            limits: Limits = Limits(), group: cgroups.Cgroup | None = None) -> list[str]:
    """The full command line that runs ``argv`` sandboxed, with ``work``'s files in
    ``/submission``.

    Args:
        argv: the program and its arguments, as seen inside the sandbox.
        work: the host folder whose files appear (read-only) in ``/submission``.
        kind: ``"bwrap"`` or ``"plain"``.
        slot: the parallel job's number (0, 1, ...): picks the uid when running as root.
        limits: the resource limits (tmpfs sizes; without ``group``, the process limit as root).
        group: the sandbox's cgroup (then the process limit is the cgroup's).
    """
    if kind == "plain":
        return list(argv)
    bwrap = bwrap_path()
    if bwrap is None:
        raise InfrastructureError("bubblewrap (bwrap) is not installed: apt-get install -y "
                                  "bubblewrap, or grade with --unsafe-no-sandbox on a machine "
                                  "you do not mind the submissions damaging")
    args = [bwrap, "--die-with-parent", "--new-session", "--unshare-net", "--unshare-pid",
            "--unshare-ipc", "--unshare-uts", "--hostname", "sandbox",
            "--ro-bind", "/usr", "/usr"]
    for name in ("bin", "lib", "lib64", "sbin"):
        target = Path("/") / name
        if target.is_symlink():
            args += ["--symlink", os.readlink(target), f"/{name}"]
        elif target.is_dir():
            args += ["--ro-bind", str(target), f"/{name}"]
    args += ["--ro-bind-try", "/etc/ld.so.cache", "/etc/ld.so.cache",
             "--proc", "/proc", "--dev", "/dev",
             "--perms", "1777", "--size", str(limits.shm_bytes), "--tmpfs", "/dev/shm",
             "--perms", "1777", "--size", str(limits.tmp_bytes), "--tmpfs", "/tmp"]
    made = {"/usr", "/etc", "/proc", "/dev", "/tmp"}
    for root in python_roots():
        _bind_with_parents(args, root, str(root), made)
    for package in ("framework", "sim", "firmware"):  # all three are in the student release
        if (REPOSITORY / package).is_dir():
            _bind_with_parents(args, REPOSITORY / package, f"{INSIDE_ROOT}/{package}", made)
    args += _submission_args(work, limits) + ["--chdir", INSIDE_WORK]
    if os.geteuid() == 0:
        uid = FIRST_SANDBOX_UID + slot
        args += ["--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID", "--", "setpriv",
                 f"--reuid={uid}", f"--regid={uid}", "--clear-groups", "--inh-caps=-all",
                 "--bounding-set=-all", "--no-new-privs", "--"]
        if group is None:
            args += ["prlimit", f"--nproc={limits.processes}", "--"]
    else:
        args += ["--unshare-user", "--"]
    return args + list(argv)


@dataclass(eq=False)
class SandboxedProcess:
    """A running sandboxed process with pipes to its standard input and output.

    Its standard error goes to ``stderr_path`` (a host file outside the sandbox, limited in size
    by the file-size limit). ``group`` is its cgroup (None: none), removed by :meth:`kill`,
    which keeps its counters (out-of-memory kills, peak memory).
    """

    process: subprocess.Popen
    stderr_path: Path
    group: cgroups.Cgroup | None = None

    def kill(self) -> None:
        """Kill the process and everything it started (its own session and its cgroup)."""
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                self.process.kill()
        try:
            self.process.wait(timeout=5)
        except subprocess.TimeoutExpired:  # pragma: no cover - the kernel has it by now
            pass
        if self.group is not None:
            self.group.remove()
        with _live_lock:
            _live.discard(self)
        for stream in (self.process.stdin, self.process.stdout):
            if stream is not None:
                try:
                    stream.close()
                except OSError:
                    pass

    def out_of_memory(self) -> bool:
        """True if the kernel killed a process of this sandbox for its memory limit."""
        if self.group is None:
            return False
        self.group.read_counters()
        return self.group.oom_kills > 0

    def stderr_text(self, limit: int = 4000) -> str:
        """The last ``limit`` characters the process wrote to its standard error."""
        try:
            data = self.stderr_path.read_bytes()
        except OSError:
            return ""
        text = data.decode("utf-8", "replace")
        return text if len(text) <= limit else "...\n" + text[-limit:]


def start(argv: list[str], work: Path, kind: str = "bwrap", slot: int = 0,
          limits: Limits = Limits(), env: dict[str, str] | None = None,
          strict: bool = False) -> SandboxedProcess:
    """Start ``argv`` sandboxed (see the module docstring).

    Args:
        argv: the program inside the sandbox, e.g. ``[sys.executable, "-m", "..."]``.
        work: the host folder whose files are in ``/submission`` (kind ``"plain"``: the
            working folder).
        kind: ``"bwrap"`` or ``"plain"``.
        slot: the parallel job's number.
        limits: resource limits.
        env: the complete environment inside (nothing of the grader's is passed on).
        strict: a cgroup is required (grading); otherwise it is used when it can be made.

    Raises:
        InfrastructureError: the sandbox could not be started.
    """
    group = make_cgroup(limits, kind, strict)
    try:
        full = command(argv, work, kind, slot, limits, group)
    except InfrastructureError:
        if group is not None:
            group.remove()
        raise
    stderr_path = work.parent / f"{work.name}.stderr"
    environment = dict(env or {})
    environment.setdefault("PATH", "/usr/bin:/bin")
    if kind == "plain":
        inherited = environment.get("PYTHONPATH", "").split(os.pathsep)
        environment["PYTHONPATH"] = os.pathsep.join([str(REPOSITORY)] + [p for p in inherited if p])
    with open(stderr_path, "wb") as stderr:
        try:
            process = subprocess.Popen(
                full, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=stderr,
                cwd=str(work), env=environment, start_new_session=True,
                preexec_fn=lambda: apply_limits(limits, group), close_fds=True)
        except (OSError, subprocess.SubprocessError) as error:
            if group is not None:
                group.remove()
            raise InfrastructureError(f"could not start the sandbox ({full[0]}): {error}") from None
    sandboxed = SandboxedProcess(process, stderr_path, group)
    with _live_lock:
        _live.add(sandboxed)
    if _stopping.is_set():
        sandboxed.kill()
    return sandboxed
