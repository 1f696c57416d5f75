"""``kickoff compose --grades DIR... --out TEAM``: a field team from the best modules of the class.

Each ``DIR`` is the output of one ``kickoff grade`` run (``DIR/grades/<student>.json``, written
by :mod:`framework.grading.grader`); the exercise of each grade file names the module it graded
(:data:`framework.grading.checks.EXERCISES`: ``kicking`` -> ``kicking.py``, ``team`` ->
``roles.py``...). For every exercise the submission with the best grade wins; ties go to the
higher score on the hidden checks, then to the student's name (alphabetical). The grade files
record no CPU time of the student's code (``seconds`` is the wall time of the whole grading of
that student, which depends on the machine's load), so CPU time does not break ties. The
instructor can ``--pin exercise=student`` and ``--exclude student``.

The team folder is the generated ``exercises/`` package with each winner's file laid over it;
for the team exercise, the winner's ``roles.py`` and every other file it changed that is not
another exercise's module (``skills.py``, ``set_plays.py``...), since its roles may need them.
``team.toml`` gets a ``[provenance."file.py"]`` table per file: student, exercise, grade, the
maximum, the hidden checks' points and the sha256 of the file.

:func:`check` then checks the team: it loads in the sandbox (``resolve_team`` and every entry
of its manifest), the public checks of every exercise are run on it, and it plays matches
against the reference (through the league's match function), with the results in
``TEAM-check/compose-report.json`` and ``.md``.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from framework.grading.storage import write_atomic

MARKER = ".kickoff-compose"
"""A file compose leaves in a team folder it wrote: only such a folder is ever overwritten."""
TEAM_EXERCISE = "team"


class ComposeError(ValueError):
    """Bad input: a grades folder, a pin, a student; the message names what was wrong."""


@dataclass
class Candidate:
    """One student's graded file for one exercise."""

    student: str
    exercise: str
    score: float
    max_score: float
    hidden: float
    submissions: Path

    def key(self) -> tuple:
        return (-self.score, -self.hidden, self.student)


@dataclass
class Choice:
    """What the team takes for one exercise (or the stub when nobody qualifies)."""

    exercise: str
    candidate: Candidate | None
    files: dict[str, str] = field(default_factory=dict)   # file -> sha256
    note: str = ""


def parse_grades(items: list[str], submissions: Path | None) -> list[tuple[Path, Path]]:
    """``DIR`` or ``DIR=SUBMISSIONS`` -> (grades folder, submissions folder).

    Raises:
        ComposeError: a folder that is missing, or a grades folder without submissions.
    """
    out = []
    for item in items:
        grades_text, _, subs_text = item.partition("=")
        grades = Path(grades_text)
        subs = Path(subs_text) if subs_text else submissions
        if not (grades / "grades").is_dir():
            raise ComposeError(f"--grades {item}: {grades}/grades is not a folder; give the "
                               f"--out folder of a kickoff grade run")
        if subs is None:
            raise ComposeError(f"--grades {item}: where are the submissions? give "
                               f"--submissions SUBMISSIONS or --grades {grades}=SUBMISSIONS")
        if not subs.is_dir():
            raise ComposeError(f"--grades {item}: the submissions folder {subs} does not exist")
        out.append((grades, subs))
    return out


def parse_pins(items: list[str]) -> dict[str, str]:
    """``exercise=student`` -> {exercise: student}."""
    from framework.grading.checks import EXERCISES

    pins = {}
    for item in items:
        exercise, sep, student = item.partition("=")
        if not sep or not exercise or not student:
            raise ComposeError(f"--pin {item!r}: write it as EXERCISE=STUDENT, e.g. "
                               f"--pin kicking=alice")
        if exercise not in EXERCISES:
            raise ComposeError(f"--pin {item!r}: no exercise {exercise!r}; the exercises are "
                               f"{', '.join(sorted(EXERCISES))}")
        pins[exercise] = student
    return pins


def read_candidates(grades: list[tuple[Path, Path]]) -> tuple[dict[str, list[Candidate]],
                                                               list[str]]:
    """Every grade file of every folder, by exercise; notes about files that were skipped."""
    from framework.grading.checks import EXERCISES
    from framework.grading.grader import STUDENT_RE

    found: dict[str, list[Candidate]] = {}
    notes = []
    for folder, submissions in grades:
        for path in sorted((folder / "grades").glob("*.json")):
            try:
                doc = json.loads(path.read_text(encoding="utf-8"))
                student = str(doc["student"])
                exercise = str(doc["exercise"])
                score = float(doc["score"])
                max_score = float(doc["max_score"])
                hidden = sum(float(c["points"]) for c in doc.get("checks", [])
                             if c.get("hidden"))
            except (OSError, ValueError, KeyError, TypeError) as error:
                notes.append(f"{path}: not a grade file ({error}); skipped")
                continue
            if exercise not in EXERCISES or not STUDENT_RE.match(student):
                notes.append(f"{path}: exercise {exercise!r} or student {student!r} unknown; "
                             f"skipped")
                continue
            found.setdefault(exercise, []).append(
                Candidate(student, exercise, score, max_score, hidden, submissions))
    return found, notes


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def files_of(candidate: Candidate) -> dict[str, Path]:
    """The files a candidate brings to the team (see the module doc)."""
    from framework.course.league import submission_files
    from framework.grading.checks import EXERCISES
    from framework.paths import layout

    folder = candidate.submissions / candidate.student
    if not folder.is_dir() or folder.is_symlink():
        return {}
    exercise = EXERCISES[candidate.exercise]
    if candidate.exercise != TEAM_EXERCISE:
        return {name: folder / name for name in exercise.files
                if (folder / name).is_file() and not (folder / name).is_symlink()}
    others = {name for key, ex in EXERCISES.items() if key != TEAM_EXERCISE for name in ex.files}
    stubs = layout().exercises
    taken = {}
    for path in submission_files(folder):
        if path.name in others or path.name == "__init__.py":
            continue
        stub = stubs / path.name
        if stub.is_file() and stub.read_bytes() == path.read_bytes():
            continue   # the stub as it ships: nothing to take
        taken[path.name] = path
    return taken


def choose(candidates: dict[str, list[Candidate]], pins: dict[str, str],
           exclude: set[str]) -> dict[str, Choice]:
    """The winner of every exercise (see the module doc)."""
    from framework.grading.checks import EXERCISES

    choices = {}
    for exercise in sorted(EXERCISES):
        pool = candidates.get(exercise, [])
        if exercise in pins:
            student = pins[exercise]
            if student in exclude:
                raise ComposeError(f"--pin {exercise}={student}: {student} is also excluded")
            match = [c for c in pool if c.student == student]
            if not match:
                known = ", ".join(sorted(c.student for c in pool)) or "nobody"
                raise ComposeError(f"--pin {exercise}={student}: no grade of {student!r} for "
                                   f"{exercise}; graded: {known}")
            order = sorted(match, key=Candidate.key)
        else:
            order = sorted((c for c in pool if c.student not in exclude and c.score > 0),
                           key=Candidate.key)
        choice = Choice(exercise, None, note="no graded submission with points: the stub")
        for candidate in order:
            files = files_of(candidate)
            if files:
                choice = Choice(exercise, candidate,
                                {name: _sha256(path) for name, path in files.items()},
                                "pinned" if exercise in pins else "")
                break
        choices[exercise] = choice
    return choices


def _toml_string(text: str) -> str:
    return json.dumps(text)   # a JSON string is a valid TOML basic string


def compose(grades: list[tuple[Path, Path]], out: Path, pins: dict[str, str] | None = None,
            exclude: set[str] | None = None) -> dict:
    """Choose and write the team folder ``out``; return what was chosen (the ``team`` dict).

    Raises:
        ComposeError: bad input, or ``out`` exists and was not written by compose.
    """
    from framework.paths import layout

    candidates, notes = read_candidates(grades)
    if not candidates:
        raise ComposeError("no grade files in " + ", ".join(str(g) for g, _ in grades))
    choices = choose(candidates, pins or {}, exclude or set())
    if out.exists():
        if not (out / MARKER).is_file():
            raise ComposeError(f"{out} exists and was not written by kickoff compose; give a "
                               f"new folder")
        shutil.rmtree(out)
    stubs = layout().exercises
    out.mkdir(parents=True)
    for path in sorted(stubs.iterdir()):
        if path.is_file() and path.suffix in (".py", ".toml"):
            shutil.copyfile(path, out / path.name)
    provenance = []
    for choice in choices.values():
        if choice.candidate is None:
            continue
        folder = choice.candidate.submissions / choice.candidate.student
        for name, digest in sorted(choice.files.items()):
            shutil.copyfile(folder / name, out / name)
            provenance.append((name, choice, digest))
    manifest = (out / "team.toml").read_text(encoding="utf-8")
    manifest = re.sub(r"^# Given:.*\n", "", manifest, flags=re.M)
    lines = ["# Composed by kickoff compose from the best graded modules of the class; each",
             "# [provenance] table says where a file came from (the client does not read it).",
             manifest.rstrip("\n"), ""]
    for name, choice, digest in provenance:
        c = choice.candidate
        assert c is not None
        lines += [f"[provenance.{_toml_string(name)}]",
                  f"student = {_toml_string(c.student)}",
                  f"exercise = {_toml_string(c.exercise)}",
                  f"grade = {c.score:g}", f"max_grade = {c.max_score:g}",
                  f"hidden_points = {c.hidden:g}", f"sha256 = {_toml_string(digest)}"]
        if choice.note:
            lines.append(f"note = {_toml_string(choice.note)}")
        lines.append("")
    write_atomic(out / "team.toml", "\n".join(lines))
    (out / MARKER).write_text("written by kickoff compose\n", encoding="utf-8")
    return {"out": str(out), "notes": notes,
            "choices": {exercise: {
                "student": choice.candidate.student if choice.candidate else None,
                "grade": choice.candidate.score if choice.candidate else None,
                "max_grade": choice.candidate.max_score if choice.candidate else None,
                "hidden_points": choice.candidate.hidden if choice.candidate else None,
                "files": choice.files, "note": choice.note}
                for exercise, choice in choices.items()}}


def choices_markdown(team: dict) -> str:
    lines = ["| exercise | student | grade | hidden points | files |", "|---|---|---:|---:|---|"]
    for exercise, c in team["choices"].items():
        if c["student"] is None:
            lines.append(f"| {exercise} | (stub) | | | {c['note']} |")
        else:
            lines.append(f"| {exercise} | {c['student']} | {c['grade']:g} / {c['max_grade']:g} "
                         f"| {c['hidden_points']:g} | {', '.join(sorted(c['files']))}"
                         + (f" ({c['note']})" if c["note"] else "") + " |")
    for note in team["notes"]:
        lines.append(f"\nnote: {note}")
    return "\n".join(lines)


def check(team_folder: Path, team: dict, kind: str = "bwrap", matches: int = 2,
          duration_s: float = 20.0, robots: int = 3, seed: int = 0, progress=print,
          exercises: tuple[str, ...] | None = None) -> dict:
    """Check the composed team (see the module doc); the report, also written to
    ``TEAM-check/compose-report.json`` and ``.md``. ``exercises``: whose public checks to run
    (default all)."""
    from framework.course import league
    from framework.grading.checks import EXERCISES
    from framework.grading.grader import GradeOptions, grade_one
    from framework.grading.runner import prepare_work
    from framework.grading.sandbox import Limits
    from framework.grading.team_match import SandboxedTeam, team_imports

    folder = team_folder.parent / f"{team_folder.name}-check"
    folder.mkdir(parents=True, exist_ok=True)
    report: dict = {"team": str(team_folder), "choices": team["choices"]}
    with tempfile.TemporaryDirectory(prefix="kickoff-compose-") as tmp:
        work = Path(tmp) / "load"
        prepare_work(team_folder, work, ())
        progress("loading the team in the sandbox")
        report["load_error"] = team_imports(SandboxedTeam(work, kind, league.FIRST_SLOT,
                                                          Limits(cpu_s=60)))
        public = {}
        if report["load_error"] is None:
            for name, exercise in sorted(EXERCISES.items()):
                if exercises is not None and name not in exercises:
                    continue
                progress(f"public checks of {name}")
                doc = grade_one(team_folder.name, team_folder.parent, exercise,
                                GradeOptions(kind=kind, include_hidden=False), Path(tmp),
                                league.FIRST_SLOT)
                public[name] = {"score": doc["score"], "max_score": doc["max_score"],
                                "failed": [c["check_id"] for c in doc["checks"]
                                           if c["label"] != "pass"]}
        report["public"] = public
    results = []
    if report["load_error"] is None and matches:
        (folder / "matches").mkdir(exist_ok=True)
        composed = league.submission_entrant("composed", team_folder)
        reference = league.anchor_entrants()[0]
        options = league.LeagueOptions(seed=seed, duration_s=duration_s, robots=robots,
                                       kind=kind)
        for index in range(matches):
            blue, yellow = (composed, reference) if index % 2 == 0 else (reference, composed)
            spec = league.match_spec(blue, yellow, index // 2 + 1, index, options, folder)
            progress(f"match {index + 1}/{matches}: {blue.name} (blue) against {yellow.name}")
            try:
                results.append(league.play_one(spec))
            except RuntimeError as error:
                results.append({"id": spec["id"], "error": str(error)})
    report["matches"] = results
    played = [r for r in results if "score" in r]
    won = sum(r["winner"] == ("blue" if r["blue"] == "composed" else "yellow") for r in played)
    drawn = sum(r["winner"] is None for r in played)
    report["against_reference"] = {"played": len(played), "won": won, "drawn": drawn,
                                   "lost": len(played) - won - drawn}
    function_checks = {k: v for k, v in public.items() if k != TEAM_EXERCISE}
    report["ok"] = report["load_error"] is None and all(
        v["score"] == v["max_score"] for v in function_checks.values())
    write_atomic(folder / "compose-report.json", json.dumps(report, indent=1))
    write_atomic(folder / "compose-report.md", report_markdown(report) + "\n")
    return report


def report_markdown(report: dict) -> str:
    lines = [f"# Composed team {report['team']}", ""]
    if report["load_error"] is not None:
        lines += ["**Does not load:**", "", "```", report["load_error"], "```"]
        return "\n".join(lines)
    lines += ["Loads in the sandbox: yes.", "", "| exercise | public checks | failed |",
              "|---|---:|---|"]
    for name, v in report["public"].items():
        lines.append(f"| {name} | {v['score']:g} / {v['max_score']:g} | "
                     f"{', '.join(v['failed'])} |")
    a = report["against_reference"]
    lines += ["", f"Against the reference: {a['played']} matches, {a['won']} won, "
                  f"{a['drawn']} drawn, {a['lost']} lost.", ""]
    for r in report["matches"]:
        if "score" in r:
            lines.append(f"- {r['blue']} {r['score']['blue']} : {r['score']['yellow']} "
                         f"{r['yellow']} (seed {r['seed']}; kickoff replay {r['log']})")
        else:
            lines.append(f"- {r['id']}: not played: {r['error']}")
    lines += ["", f"Ready for the field (loads, every function exercise's public checks "
                  f"pass): {'yes' if report['ok'] else 'no'}."]
    return "\n".join(lines)
