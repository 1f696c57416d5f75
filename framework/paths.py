"""Where things are on disk: the one place that knows the layout of a Kickoff checkout.

A checkout (or a student release) has ``framework/`` at its top, beside the teams' folders,
``docs/`` and ``kickoff.toml``, which says which folder plays which part: the teams kickoff
knows by name, the default teams of a match, and (on the course team's side only) the
reference team and the hidden checks. A student release has no reference and no hidden checks.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent
"""The top folder of the checkout or release this ``framework`` package was loaded from."""

LAYOUT_FILE = REPOSITORY / "kickoff.toml"
"""The course's layout file."""


@dataclass(frozen=True)
class CourseLayout:
    """What ``kickoff.toml`` says.

    Attributes:
        named_teams: folder names of the checkout that ``--team``, ``--blue`` and ``--yellow``
            accept by name.
        default_blue: the blue team of ``kickoff match`` when none is given; also the team
            ``kickoff tournament`` and ``kickoff bench client`` play by default.
        default_yellow: the yellow team of ``kickoff match`` when none is given.
        exercises: the folder of the students' exercise files.
        reference: the reference team that ``kickoff exercises`` strips into ``exercises``
            (None in a student release).
        hidden_checks: the folder of the grader's hidden checks (None in a student release).
    """

    named_teams: tuple[str, ...] = ("exercises",)
    default_blue: str = "exercises"
    default_yellow: str = "exercises"
    exercises: Path = REPOSITORY / "exercises"
    reference: Path | None = None
    hidden_checks: Path | None = None


class LayoutError(ValueError):
    """``kickoff.toml`` is missing a value or has one of the wrong kind; the message says where."""


def read_layout(path: Path = LAYOUT_FILE) -> CourseLayout:
    """Read a layout file; a missing file gives the defaults of :class:`CourseLayout`.

    Raises:
        LayoutError: the file is not TOML, or a value has the wrong type.
    """
    if not path.is_file():
        return CourseLayout()
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise LayoutError(f"{path}: not valid TOML: {error}") from None
    teams, course = data.get("teams", {}), data.get("course", {})

    def text(table: dict, section: str, key: str, default: str | None) -> str | None:
        value = table.get(key, default)
        if value is not None and not isinstance(value, str):
            raise LayoutError(f"{path}: [{section}] {key} must be a string, like "
                              f"{key} = \"exercises\"; it is {value!r}")
        return value

    named = teams.get("named", ["exercises"])
    if not isinstance(named, list) or not all(isinstance(n, str) for n in named):
        raise LayoutError(f"{path}: [teams] named must be a list of folder names, like "
                          f"named = [\"exercises\", \"baseline\"]; it is {named!r}")
    folder = REPOSITORY

    def where(value: str | None) -> Path | None:
        return None if value is None else folder / value

    return CourseLayout(
        named_teams=tuple(named),
        default_blue=text(teams, "teams", "blue", "exercises") or "exercises",
        default_yellow=text(teams, "teams", "yellow", "exercises") or "exercises",
        exercises=folder / (text(course, "course", "exercises", "exercises") or "exercises"),
        reference=where(text(course, "course", "reference", None)),
        hidden_checks=where(text(course, "course", "hidden_checks", None)))


@cache
def layout() -> CourseLayout:
    """This checkout's layout (``kickoff.toml``), read once."""
    return read_layout(LAYOUT_FILE)
