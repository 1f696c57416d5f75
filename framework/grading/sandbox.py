"""Run untrusted student code in its own process, with limits and a private view of the disk.

What a sandboxed process gets (kind ``"bwrap"``, the grader's default):

* **its own process** with resource limits set before it starts: CPU time (``RLIMIT_CPU``, SIGXCPU
  then SIGKILL), memory (``RLIMIT_DATA``: heap and private mappings; not ``RLIMIT_AS``, which
  breaks numpy's address-space reservations), number of processes (``RLIMIT_NPROC``), size of a
  written file (``RLIMIT_FSIZE``), open files, and no core dumps;
* **no network**: a new, empty network namespace (only a loopback device of its own; the host's
  127.0.0.1 is not reachable), plus new PID, IPC and UTS namespaces (it sees no other process);
* **a file-system view** made by bubblewrap (Debian package ``bubblewrap``): read-only ``/usr``,
  the Python installation and the virtual environment, the framework's ``framework/``,
  ``sim/`` and ``firmware/`` packages under ``/kickoff``, a private ``/tmp``, and one writable
  folder ``/submission`` holding a *copy* of this submission's files. The rest of the checkout
  (the reference team, the hidden checks, other submissions, the grade files) is not in the
  view at all;
* **an unprivileged user**: when the grader runs as root, bubblewrap sets up the view as root and
  the code then runs as uid/gid ``60000 + slot`` with every capability dropped and
  ``no_new_privs`` set (``setpriv``); one uid per parallel job, so the process limit counts each
  job on its own and jobs cannot signal each other. As an ordinary user, bubblewrap makes an
  unprivileged user namespace instead.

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
from dataclasses import dataclass
from pathlib import Path

from framework.paths import REPOSITORY

FIRST_SANDBOX_UID = 60000
INSIDE_ROOT = "/kickoff"
INSIDE_WORK = "/submission"


class InfrastructureError(RuntimeError):
    """The grader could not run the submission (not the student's fault; never graded as such)."""


@dataclass(frozen=True)
class Limits:
    """Resource limits of one sandboxed process.

    Attributes:
        cpu_s: CPU seconds for the whole process (all checks of a submission share it).
        memory_bytes: heap and private mappings (``RLIMIT_DATA``).
        processes: processes and threads of the sandbox's user (``RLIMIT_NPROC``).
        file_bytes: the largest file the process may write (``RLIMIT_FSIZE``).
        open_files: file descriptors (``RLIMIT_NOFILE``).
    """

    cpu_s: int = 30
    memory_bytes: int = 768 * 2**20
    processes: int = 64
    file_bytes: int = 8 * 2**20
    open_files: int = 128


def bwrap_path() -> str | None:
    """The bubblewrap executable, or None if it is not installed."""
    return shutil.which("bwrap")


def apply_limits(limits: Limits) -> None:
    """Set the resource limits on this process (a ``preexec_fn`` for the sandbox's child)."""
    resource.setrlimit(resource.RLIMIT_CPU, (limits.cpu_s, limits.cpu_s + 1))
    resource.setrlimit(resource.RLIMIT_DATA, (limits.memory_bytes, limits.memory_bytes))
    resource.setrlimit(resource.RLIMIT_FSIZE, (limits.file_bytes, limits.file_bytes))
    resource.setrlimit(resource.RLIMIT_NOFILE, (limits.open_files, limits.open_files))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if os.geteuid() != 0:
        # As root the limit is set by setpriv's process after the uid change (see command()):
        # a root process is not held to RLIMIT_NPROC, and the bubblewrap helper must still fork.
        resource.setrlimit(resource.RLIMIT_NPROC, (limits.processes, limits.processes))


def submission_folder(work: Path, kind: str) -> str:
    """The submission's folder ``work`` as the sandboxed program sees it (``plain``: as is)."""
    return str(work) if kind == "plain" else INSIDE_WORK


def student_environment(work: Path, kind: str, **extra: str) -> dict[str, str]:
    """The whole environment of a student's program in the sandbox (nothing of the grader's):
    the submission and the framework on ``PYTHONPATH``, a headless matplotlib, one thread per
    numerical library, a fixed hash seed; ``extra`` adds or replaces variables."""
    path = (os.pathsep.join([str(work), str(REPOSITORY)]) if kind == "plain"
            else f"{INSIDE_ROOT}:{INSIDE_WORK}")
    return {"PYTHONPATH": path, "HOME": "/tmp", "PYTHONDONTWRITEBYTECODE": "1",
            "MPLBACKEND": "Agg", "PYTHONHASHSEED": "0", "PATH": "/usr/bin:/bin",
            "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "LANG": "C.UTF-8", **extra}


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


def command(argv: list[str], work: Path, kind: str, slot: int = 0,
            limits: Limits = Limits()) -> list[str]:
    """The full command line that runs ``argv`` sandboxed, with ``work`` as ``/submission``.

    Args:
        argv: the program and its arguments, as seen inside the sandbox.
        work: the host folder mounted writable at ``/submission``.
        kind: ``"bwrap"`` or ``"plain"``.
        slot: the parallel job's number (0, 1, ...): picks the uid when running as root.
        limits: the resource limits (the process limit is applied here when running as root).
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
             "--proc", "/proc", "--dev", "/dev", "--tmpfs", "/tmp"]
    made = {"/usr", "/etc", "/proc", "/dev", "/tmp"}
    for root in python_roots():
        _bind_with_parents(args, root, str(root), made)
    for package in ("framework", "sim", "firmware"):  # all three are in the student release
        if (REPOSITORY / package).is_dir():
            _bind_with_parents(args, REPOSITORY / package, f"{INSIDE_ROOT}/{package}", made)
    args += ["--bind", str(work), INSIDE_WORK, "--chdir", INSIDE_WORK]
    if os.geteuid() == 0:
        uid = FIRST_SANDBOX_UID + slot
        args += ["--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID", "--", "setpriv",
                 f"--reuid={uid}", f"--regid={uid}", "--clear-groups", "--inh-caps=-all",
                 "--bounding-set=-all", "--no-new-privs", "--", "prlimit",
                 f"--nproc={limits.processes}", "--"]
    else:
        args += ["--unshare-user", "--"]
    return args + list(argv)


@dataclass
class SandboxedProcess:
    """A running sandboxed process with pipes to its standard input and output.

    Its standard error goes to ``stderr_path`` (a host file outside the sandbox, limited in size
    by the file-size limit).
    """

    process: subprocess.Popen
    stderr_path: Path

    def kill(self) -> None:
        """Kill the process and everything it started (its own session)."""
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                self.process.kill()
        try:
            self.process.wait(timeout=5)
        except subprocess.TimeoutExpired:  # pragma: no cover - the kernel has it by now
            pass
        for stream in (self.process.stdin, self.process.stdout):
            if stream is not None:
                try:
                    stream.close()
                except OSError:
                    pass

    def stderr_text(self, limit: int = 4000) -> str:
        """The last ``limit`` characters the process wrote to its standard error."""
        try:
            data = self.stderr_path.read_bytes()
        except OSError:
            return ""
        text = data.decode("utf-8", "replace")
        return text if len(text) <= limit else "...\n" + text[-limit:]


def start(argv: list[str], work: Path, kind: str = "bwrap", slot: int = 0,
          limits: Limits = Limits(), env: dict[str, str] | None = None) -> SandboxedProcess:
    """Start ``argv`` sandboxed (see the module docstring).

    Args:
        argv: the program inside the sandbox, e.g. ``[sys.executable, "-m", "..."]``.
        work: the host folder that becomes ``/submission`` (kind ``"plain"``: the working folder).
        kind: ``"bwrap"`` or ``"plain"``.
        slot: the parallel job's number.
        limits: resource limits.
        env: the complete environment inside (nothing of the grader's is passed on).

    Raises:
        InfrastructureError: the sandbox could not be started.
    """
    full = command(argv, work, kind, slot, limits)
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
                preexec_fn=lambda: apply_limits(limits), close_fds=True)
        except OSError as error:
            raise InfrastructureError(f"could not start the sandbox ({full[0]}): {error}") from None
    return SandboxedProcess(process, stderr_path)
