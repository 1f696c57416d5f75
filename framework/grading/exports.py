"""Where grades go: grades.csv, Gradescope results.json, feedback pages, the nbgrader gradebook.

Everything here is rebuilt from ``OUT/grades/*.json`` (the one source of truth), so it can be
re-run at any time and always agrees with the grade files.

The grade files are the instructor's and complete. What a student sees (the feedback page and
Gradescope's results.json) is made from :func:`student_view`, which keeps of a hidden check only
its title, points and label: its reason (which may name an input, or hold the student's
exception message or returned value, either of which can carry the inputs), its picture and what
the code printed during hidden checks are left out. grades.csv and the gradebook hold points and
labels only.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import os
import sys
import warnings
from pathlib import Path

from framework.grading import attempt
from framework.grading.checks import Drawing, Exercise, drawing_from_json
from framework.grading.storage import write_atomic
from framework.world.robot import robot_by_name


def load_grades(out: Path) -> list[dict]:
    """All grade documents in ``out/grades``, sorted by student."""
    docs = []
    for path in sorted((out / "grades").glob("*.json")):
        try:
            docs.append(json.loads(path.read_text(encoding="utf-8")))
        except ValueError:
            continue
    return sorted(docs, key=lambda doc: doc["student"])


HIDDEN_HINTS = {
    "pass": "passed.",
    "fail": "failed: a hidden case gave a wrong answer.",
    "timeout": "failed: your code took too long on a hidden case.",
    "crash": "failed: your code raised an exception (or its process ended) on a hidden case.",
    "illegal output": "failed: your code returned a value of the wrong type or shape on a hidden "
                      "case.",
    "memory": "failed: your code ran out of memory on a hidden case.",
    "rule violation": "failed: your code did something a task must not do (exit, start a "
                      "process, open a socket, write a large file) on a hidden case.",
}
HIDDEN_NOTE = ("This is a hidden check: its inputs, its details and what your code printed "
               "are not shown. Test your code on the cases the exercise describes (edge cases "
               "included) and run `kickoff check`.")


def hidden_reason(check: dict) -> str:
    """What a student is told about a hidden check: pass/fail and a generic hint, no input."""
    label = check["label"]
    if label == attempt.NOT_ATTEMPTED:
        return check["reason"]  # the same friendly line for every check; it names no input
    if label == attempt.NOT_YOUR_CODE:
        return ("not your code: a function this check calls is not defined in your own file "
                "(it is imported or assigned from another module), so it earns nothing. Write "
                "it yourself where it says # YOUR CODE HERE.")
    hint = HIDDEN_HINTS.get(label, "failed.")
    return hint if label == "pass" else f"{hint} {HIDDEN_NOTE}"


def student_view(doc: dict) -> dict:
    """The part of a grade document a student may see (see the module docstring).

    Hidden checks: title, points, max points and label; the reason becomes
    :func:`hidden_reason`, no drawing. ``output``: what the code printed during the public
    checks only (``output_hidden`` is the instructor's); a grade file older than that split
    (format 1) shows no output at all.
    """
    view = {key: value for key, value in doc.items() if key not in ("output", "output_hidden")}
    view["checks"] = []
    for check in doc["checks"]:
        if check.get("hidden"):
            check = {"check_id": check["check_id"], "title": check["title"],
                     "points": check["points"], "max_points": check["max_points"],
                     "label": check["label"], "reason": hidden_reason(check), "hidden": True}
        view["checks"].append(check)
    view["output"] = doc.get("output", "") if doc.get("format", 1) >= 2 else ""
    return view


def write_csv(out: Path, docs: list[dict]) -> Path:
    """``grades.csv``: student, exercise, seed, score, max_score, faults, then one column per
    check."""
    check_ids: list[str] = []
    for doc in docs:
        for check in doc["checks"]:
            if check["check_id"] not in check_ids:
                check_ids.append(check["check_id"])
    path = out / "grades.csv"
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(["student", "exercise", "seed", "score", "max_score", "faults"] + check_ids)
        for doc in docs:
            points = {check["check_id"]: check["points"] for check in doc["checks"]}
            writer.writerow([doc["student"], doc["exercise"], doc["seed"], doc["score"],
                             doc["max_score"], ";".join(doc["faults"])]
                            + [points.get(check_id, "") for check_id in check_ids])
    return path


GRADESCOPE_VISIBILITY = ("hidden", "after_due_date", "after_published", "visible")
GRADESCOPE_FORMATS = ("text", "html", "simple_format", "md", "ansi")


def gradescope_results(doc: dict) -> dict:
    """One student's grade in Gradescope's autograder ``results.json`` format.

    The format of https://gradescope-autograders.readthedocs.io/en/latest/specs/ ("Output
    format"). Top level: ``score`` (the total, which Gradescope takes over the tests' sum),
    ``execution_time`` (s), ``output``, ``output_format``, ``test_output_format``,
    ``test_name_format``, ``visibility``, ``stdout_visibility``, ``extra_data`` and ``tests``;
    each test: ``score``, ``max_score``, ``status`` (``passed``/``failed``), ``name``,
    ``name_format``, ``number``, ``output``, ``output_format``, ``tags``, ``visibility`` and
    ``extra_data``. Public checks are ``visible``; hidden checks ``after_published`` (students
    see their title and reason once grades are published; never their code or inputs).
    ``hidden`` would be wrong for them: the specification keeps it for tests that give no
    points, and a hidden check gives points. The grader's standard output is ``hidden`` from
    students. No ``leaderboard`` (optional; for contests). ``status`` follows the check's label
    (a passed check with partial points is "passed"), which the format allows to override the
    score-based default. Made from :func:`student_view`: a hidden test's ``output`` is its label
    and a generic hint, never its reason, inputs or what the code printed.
    """
    doc = student_view(doc)
    tests = []
    for number, check in enumerate(doc["checks"], start=1):
        tests.append({
            "score": float(check["points"]),
            "max_score": float(check["max_points"]),
            "status": "passed" if check["label"] == "pass" else "failed",
            "name": check["title"] + (" (hidden)" if check["hidden"] else ""),
            "name_format": "text",
            "number": str(number),
            "output": f"[{check['label']}] {check['reason']}",
            "output_format": "text",
            "tags": [check["label"]],
            "visibility": "after_published" if check["hidden"] else "visible",
            "extra_data": {"check_id": check["check_id"], "label": check["label"]},
        })
    return {
        "score": float(doc["score"]),
        "execution_time": int(round(doc.get("seconds", 0))),
        "output": f"{doc['exercise']}: {doc['score']:g} of {doc['max_score']:g} points"
                  + (f"; faults: {', '.join(doc['faults'])}" if doc["faults"] else "")
                  + "".join(f"\nnote: {note}" for note in doc.get("notes", [])),
        "output_format": "text",
        "test_output_format": "text",
        "test_name_format": "text",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "extra_data": {"exercise": doc["exercise"], "seed": doc["seed"],
                       "max_score": float(doc["max_score"]), "faults": doc["faults"]},
        "tests": tests,
    }


def _figure(drawing: Drawing):
    """A matplotlib figure with the static part of ``drawing`` (Agg, no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.artist import Artist
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    figure = Figure(figsize=(4.5, 3.5), dpi=80)
    axes = figure.add_subplot()
    legend: dict[str, Artist] = {}  # label -> the swatch the legend shows for it
    for centre, radius, label, colour in drawing.circles:
        legend.setdefault(label, axes.add_patch(Circle(tuple(centre), radius, color=colour,
                                                       alpha=0.5)))
    for points, label, colour in drawing.paths:
        if points:
            xs, ys = zip(*points)
            legend.setdefault(label, axes.plot(xs, ys, "-", color=colour, lw=1.5)[0])
    for start, end, label, colour in drawing.segments:
        axes.annotate("", xy=tuple(end), xytext=tuple(start),
                      arrowprops={"arrowstyle": "->", "color": colour, "lw": 2})
        # an arrow has no legend entry of its own: a line with an arrow head stands for it, and
        # an invisible line through both ends lets autoscale see the arrow
        axes.plot([start[0], end[0]], [start[1], end[1]], lw=0)
        legend.setdefault(label, Line2D([], [], color=colour, lw=2, marker=">", markevery=[-1],
                                        markersize=5))
    for point, label, colour in drawing.points:
        legend.setdefault(label, axes.plot([point[0]], [point[1]], "o", color=colour)[0])
    if legend:
        axes.legend(list(legend.values()), list(legend.keys()), fontsize=7, loc="best")
    axes.set_aspect("equal", adjustable="datalim")
    axes.autoscale_view()
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_title(drawing.title, fontsize=9)
    axes.grid(alpha=0.3)
    return figure, axes


def draw(drawing: Drawing | dict) -> bytes:
    """The PNG picture of a check's drawing (matplotlib, Agg)."""
    if isinstance(drawing, dict):
        drawing = drawing_from_json(drawing)
    figure, _ = _figure(drawing)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()


def animate(drawing: Drawing | dict, fps: int = 15) -> bytes | None:
    """An animated GIF of ``drawing.replay`` (the robot moving over the static picture).

    Returns:
        The GIF's bytes (matplotlib's Pillow writer), or None when there is nothing to replay.
    """
    import tempfile

    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    if isinstance(drawing, dict):
        drawing = drawing_from_json(drawing)
    if not drawing.replay:
        return None
    figure, axes = _figure(drawing)
    robot = Circle(tuple(drawing.replay[0]), robot_by_name().body.radius_m, color="tab:blue",
                   alpha=0.9)
    axes.add_patch(robot)
    clock = axes.text(0.02, 0.95, "", transform=axes.transAxes, fontsize=8, va="top")

    def frame(index):
        robot.center = tuple(drawing.replay[index])
        clock.set_text(f"t = {index / fps:.1f} s")
        return robot, clock

    animation = FuncAnimation(figure, frame, frames=len(drawing.replay), blit=False)
    with tempfile.TemporaryDirectory(prefix="kickoff-gif-") as folder:
        path = Path(folder) / "replay.gif"
        animation.save(str(path), writer=PillowWriter(fps=fps), dpi=60)
        return path.read_bytes()


def feedback_html(doc: dict, exercise: Exercise) -> str:
    """The student's feedback page: points per check, the reasons and pictures.

    Made from :func:`student_view`: a hidden check shows its title, points and label with a
    generic hint; never its reason, picture, inputs or what the code printed while it ran.
    """
    doc = student_view(doc)
    esc = html.escape
    rows = []
    not_attempted = next((check["reason"] for check in doc["checks"]
                          if check["label"] == attempt.NOT_ATTEMPTED), "")
    replayed = False  # one animated replay per page: the first failed scenario's
    for check in doc["checks"]:
        ok = check["label"] == "pass"
        why = "see above" if check["label"] == attempt.NOT_ATTEMPTED else check["reason"]
        picture = ""
        if check.get("drawing"):
            data = base64.b64encode(draw(check["drawing"])).decode()
            picture = f'<br><img alt="what your code did" src="data:image/png;base64,{data}">'
            if not ok and not replayed and check["drawing"].get("replay"):
                replayed = True
                gif = animate(check["drawing"])
                if gif is not None:
                    data = base64.b64encode(gif).decode()
                    picture += (f'<br>Replay of the failed scenario:<br><img alt="replay" '
                                f'src="data:image/gif;base64,{data}">')
        rows.append(
            f'<tr class="{"pass" if ok else "fail"}"><td>{esc(check["title"])}'
            f'{" (hidden)" if check["hidden"] else ""}</td><td>{esc(check["label"])}</td>'
            f'<td>{check["points"]:g} / {check["max_points"]:g}</td>'
            f'<td><pre>{esc(why)}</pre>{picture}</td></tr>')
    notes = "".join(f"<li>{esc(note)}</li>" for note in doc.get("notes", []))
    output = doc.get("output", "")
    faults = " Faults: " + esc(", ".join(doc["faults"])) + "." if doc["faults"] else ""
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{esc(doc['student'])}: {esc(exercise.name)}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:.4em;vertical-align:top}}
tr.pass td:nth-child(2){{color:#070}}tr.fail td:nth-child(2){{color:#a00}}
pre{{white-space:pre-wrap;margin:0}}</style>
</head><body>
<h1>{esc(exercise.name)}: {esc(exercise.summary)}</h1>
<p>Student <b>{esc(doc['student'])}</b>: <b>{doc['score']:g} of {doc['max_score']:g} points</b>
(seed {doc['seed']}).{faults}</p>
{'<ul>' + notes + '</ul>' if notes else ''}
{'<p class="not-attempted"><b>' + esc(not_attempted) + '</b></p>' if not_attempted else ''}
<table><tr><th>check</th><th>result</th><th>points</th><th>why</th></tr>
{''.join(rows)}
</table>
<h2>What your code printed during the public checks</h2><pre>{esc(output) or '(nothing)'}</pre>
<p>What it printed during hidden checks is not shown.</p>
</body></html>
"""


def write_gradebook(out: Path, exercise: Exercise, docs: list[dict]) -> Path:
    """Store the grades in an nbgrader gradebook, ``out/gradebook.db`` (SQLite).

    The assignment and notebook are named after the exercise; every check is a *task cell*
    ``kickoff-<check id>`` whose grade is stored as its **manual score**. nbgrader's autograde
    only ever sets ``auto_score`` (and leaves ``manual_score`` alone), so a re-run of autograde
    on the same assignment keeps these scores.
    """
    from nbgrader.api import Gradebook

    # nbgrader runs the `alembic` program of its environment; make sure that one is found.
    scripts = str(Path(sys.executable).parent)
    if scripts not in os.environ.get("PATH", "").split(os.pathsep):
        os.environ["PATH"] = scripts + os.pathsep + os.environ.get("PATH", "")
    path = out / "gradebook.db"
    warnings.filterwarnings("ignore", module="nbgrader")  # nbgrader's own SQLAlchemy 2 notices
    warnings.filterwarnings("ignore", message=".*not in session.*")
    with Gradebook(f"sqlite:///{path}") as gradebook:
        gradebook.update_or_create_assignment(exercise.name)
        gradebook.update_or_create_notebook(exercise.name, exercise.name)
        cells: dict[str, float] = {}
        for doc in docs:
            for check in doc["checks"]:
                cells[check["check_id"]] = check["max_points"]
        for check_id, max_points in cells.items():
            gradebook.update_or_create_task_cell(
                f"kickoff-{check_id}", exercise.name, exercise.name, max_score=max_points,
                cell_type="markdown")
        for doc in docs:
            gradebook.update_or_create_student(doc["student"])
            gradebook.update_or_create_submission(exercise.name, doc["student"])
            for check in doc["checks"]:
                grade = gradebook.find_grade(f"kickoff-{check['check_id']}", exercise.name,
                                             exercise.name, doc["student"])
                grade.manual_score = check["points"]
                grade.needs_manual_grade = False
        gradebook.db.commit()
    return path


def write_all(out: Path, exercise: Exercise, seed: int) -> None:
    """Rebuild grades.csv, the Gradescope files, the feedback pages and the gradebook."""

    docs = [doc for doc in load_grades(out) if doc.get("exercise") == exercise.name]
    write_csv(out, docs)
    for doc in docs:
        write_atomic(out / "gradescope" / doc["student"] / "results.json",
                     json.dumps(gradescope_results(doc), indent=1))
        page = out / "feedback" / f"{doc['student']}.html"
        grade_file = out / "grades" / f"{doc['student']}.json"
        if (page.exists() and grade_file.exists()
                and page.stat().st_mtime_ns >= grade_file.stat().st_mtime_ns):
            continue  # the page was made from this very grade file (a resumed run)
        write_atomic(page, feedback_html(doc, exercise))
    write_gradebook(out, exercise, docs)
