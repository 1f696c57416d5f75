"""Grade a folder of submissions: one sandboxed process per student, resumable, deterministic.

Layout of ``OUT`` (``kickoff grade SUBMISSIONS --exercise X --out OUT``)::

    OUT/grades/<student>.json     one file per graded student, written atomically when done
    OUT/grades.csv                every student's total, rebuilt from grades/ at the end
    OUT/gradescope/<student>/results.json   Gradescope's autograder results format
    OUT/feedback/<student>.html   the student's feedback page: public checks in full; hidden
                                  checks only title, points and label (exports.student_view)
    OUT/gradebook.db              the nbgrader gradebook (SQLite), see exports.write_gradebook
    OUT/infrastructure-errors.txt submissions that could not be run (not graded; re-run retries)

A grade file is only written when a submission's checks have all run, with ``os.replace`` of a
temporary file, so an interruption loses at most the submissions in progress, and a re-run skips
every student whose grade file matches this exercise and seed.
"""

from __future__ import annotations

import json
import os
import queue
import re
import shutil
import signal
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from framework import __version__
from framework.grading import cgroups, exports, sandbox
from framework.grading.checks import Exercise, run_checks
from framework.grading.runner import StudentSession, WallBudget
from framework.grading.sandbox import InfrastructureError, Limits
from framework.grading.storage import write_atomic
from framework.process import process_alive

STUDENT_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.@-]{0,99}$")
SCRATCH_PREFIX = "kickoff-grade-"
SCRATCH_RE = re.compile(r"^kickoff-grade-(\d+)-")
GRADE_FORMAT = 2   # 2: output split into public and hidden (older files are regraded)


@dataclass(frozen=True)
class GradeOptions:
    """How to grade: seed, parallel jobs, sandbox kind, limits, per-call budget, hidden checks.

    ``wall_budget_s`` replaces the exercise's wall-clock budget per submission
    (``Exercise.wall_budget_s``); ``strict`` (the default) makes a missing cgroup or seccomp
    filter an infrastructure error instead of grading without them.
    """

    seed: int = 0
    jobs: int = 1
    kind: str = "bwrap"
    limits: Limits = Limits()
    call_timeout_s: float = 2.0
    include_hidden: bool = True
    wall_budget_s: float | None = None
    strict: bool = True


def list_students(submissions: Path) -> tuple[list[str], list[str]]:
    """Student folders in ``submissions`` (sorted) and notes about entries that were skipped."""
    if not submissions.is_dir():
        raise ValueError(f"{submissions} is not a folder; give the folder that holds one "
                         f"sub-folder per student")
    students, notes = [], []
    for entry in sorted(submissions.iterdir()):
        if entry.is_symlink() or not entry.is_dir():
            notes.append(f"{entry.name}: not a student folder (a file or a link); skipped")
        elif not STUDENT_RE.match(entry.name):
            notes.append(f"{entry.name!r}: a student folder name may only use letters, digits "
                         f"and _ . @ -; skipped")
        else:
            students.append(entry.name)
    return students, notes


def is_finished(grade_file: Path, exercise: Exercise, seed: int) -> bool:
    """True if ``grade_file`` holds a complete grade of this exercise with this seed."""
    try:
        doc = json.loads(grade_file.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return (isinstance(doc, dict) and doc.get("format") == GRADE_FORMAT
            and doc.get("exercise") == exercise.name and doc.get("seed") == seed)


def grade_one(student: str, submissions: Path, exercise: Exercise, options: GradeOptions,
              scratch: Path, slot: int) -> dict:
    """Run every check of ``exercise`` on one student's folder; return the grade document.

    Raises:
        InfrastructureError: the sandbox could not run the submission.
    """
    checks = exercise.checks(options.include_hidden)
    started = time.monotonic()
    wall = WallBudget(options.wall_budget_s or exercise.wall_budget_s)
    peak_memory = 0
    # Public and hidden checks run in two separate processes, so that what the student's code
    # prints while a hidden check runs (its inputs, if it prints its arguments) is kept apart:
    # "output" (public checks) may be shown to the student, "output_hidden" only to the
    # instructor (exports.student_view).
    results, outputs, notes = [], {}, []
    for part, hidden in (("public", False), ("hidden", True)):
        part_checks = [check for check in checks if check.hidden is hidden]
        work = scratch / f"{student}-{slot}-{part}"
        work.mkdir(parents=True, exist_ok=True)
        session = StudentSession(submissions / student, exercise.module, exercise.files, work,
                                 options.kind, slot, options.limits, options.call_timeout_s,
                                 strict=options.strict and options.kind != "plain", wall=wall)
        try:
            results += run_checks(session, exercise, part_checks, options.seed)
        finally:
            session.close()
            shutil.rmtree(work, ignore_errors=True)
        peak_memory = max(peak_memory, session.peak_memory_bytes)
        outputs[part] = session.stderr()[-4000:]
        notes += [note for note in session.notes if note not in notes]
    score = sum(result.points for result in results)
    faults = sorted({result.label for result in results if result.label not in ("pass", "fail")})
    return {
        "format": GRADE_FORMAT, "student": student, "exercise": exercise.name,
        "seed": options.seed, "kickoff": __version__,
        "score": score, "max_score": sum(result.max_points for result in results),
        "faults": faults, "notes": notes,
        "output": outputs["public"], "output_hidden": outputs["hidden"],
        "checks": [result.to_json() for result in results],
        "seconds": round(time.monotonic() - started, 3),
        "peak_memory_bytes": peak_memory or None,   # the sandboxes' cgroups (None: no cgroup)
    }


def remove_stale_scratch(folder: Path | None = None) -> list[Path]:
    """Remove the scratch folders (``kickoff-grade-<pid>-*``) of grading runs that no longer run
    (killed: SIGKILL leaves them behind) and their sandboxes' cgroups; return the folders."""
    removed = []
    root = folder or Path(tempfile.gettempdir())
    try:
        entries = list(root.iterdir())
    except OSError:
        entries = []
    for entry in entries:
        match = SCRATCH_RE.match(entry.name)
        if match and entry.is_dir() and not entry.is_symlink() and not process_alive(int(match[1])):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    cgroups.remove_stale()
    return removed


class _Stopped(SystemExit):
    """SIGTERM arrived: the sandboxes are killed, the scratch folder is removed on the way out."""


def _on_sigterm(signum, frame) -> None:
    sandbox.stop_all()
    raise _Stopped(128 + signum)


def progress(done: int, total: int, width: int = 30, stream=sys.stderr) -> None:
    """A one-line progress bar: ``[#####.....]  5/10``."""
    filled = width * done // max(total, 1)
    stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total}")
    if done >= total:
        stream.write("\n")
    stream.flush()


def grade_all(submissions: Path, exercise: Exercise, out: Path,
              options: GradeOptions = GradeOptions(), show_progress: bool = True) -> dict:
    """Grade every student folder in ``submissions`` into ``out`` (see the module docstring).

    Returns:
        A summary: ``graded`` (newly), ``skipped`` (already done), ``infrastructure`` (student ->
        error), ``notes``.
    """

    students, notes = list_students(submissions)
    grades_dir = out / "grades"
    grades_dir.mkdir(parents=True, exist_ok=True)
    todo = [s for s in students if not is_finished(grades_dir / f"{s}.json", exercise,
                                                   options.seed)]
    skipped = len(students) - len(todo)
    infrastructure: dict[str, str] = {}
    done = skipped
    if show_progress:
        progress(done, len(students))
    remove_stale_scratch()
    sandbox.allow_new()
    try:
        sandbox.check_ready(options.kind, options.strict)
    except InfrastructureError as error:
        todo, infrastructure = [], {student: str(error) for student in todo}
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        _grade_todo(todo, submissions, exercise, options, infrastructure, grades_dir,
                    show_progress, done, len(students))
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        cgroups.remove_stale()   # those of team-match launchers that were killed
    if infrastructure:
        write_atomic(out / "infrastructure-errors.txt", "".join(
            f"{student}: {error}\n" for student, error in sorted(infrastructure.items())))
    elif (out / "infrastructure-errors.txt").exists():
        (out / "infrastructure-errors.txt").unlink()
    exports.write_all(out, exercise, options.seed)
    return {"graded": sum(student not in infrastructure for student in todo), "skipped": skipped,
            "infrastructure": infrastructure, "notes": notes, "students": students}


def _grade_todo(todo: list[str], submissions: Path, exercise: Exercise, options: GradeOptions,
                infrastructure: dict[str, str], grades_dir: Path, show_progress: bool,
                done: int, total: int) -> None:
    with tempfile.TemporaryDirectory(prefix=f"{SCRATCH_PREFIX}{os.getpid()}-") as tmp:
        scratch = Path(tmp)
        free_slots: queue.Queue[int] = queue.Queue()
        for slot in range(max(1, options.jobs)):
            free_slots.put(slot)

        def job(index_student):
            _, student = index_student
            slot = free_slots.get()  # one uid per running job (see sandbox.py)
            try:
                return student, grade_one(student, submissions, exercise, options, scratch, slot)
            finally:
                free_slots.put(slot)

        with ThreadPoolExecutor(max_workers=max(1, options.jobs)) as pool:
            futures = {pool.submit(job, item): item[1] for item in enumerate(todo)}
            for future in as_completed(futures):
                student = futures[future]
                try:
                    _, doc = future.result()
                except InfrastructureError as error:
                    infrastructure[student] = str(error)
                else:
                    write_atomic(grades_dir / f"{student}.json", json.dumps(doc, indent=1))
                done += 1
                if show_progress:
                    progress(done, total)
