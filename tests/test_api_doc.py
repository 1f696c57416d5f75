"""docs/api.md, the student's API page, against the code: every name framework.student exports,
every field of the world's dataclasses and every ready-made task with its parameters is on the
page, and every task the page lists is in the student's team."""

from __future__ import annotations

import dataclasses
import importlib
import re
import tomllib

import framework.student as student
from tests.paths import DOCS, REPOSITORY

PAGE = (DOCS / "api.md").read_text()
QUOTED = set(re.findall(r"`([^`]+)`", PAGE))
WORDS = {word for quoted in QUOTED for word in re.findall(r"[A-Za-z_][A-Za-z_0-9]*", quoted)}


def missing_names(names, words=WORDS) -> list[str]:
    return [name for name in names if name not in words]


def test_every_exported_name_is_on_the_page():
    assert missing_names(student.__all__) == []


def test_every_field_of_the_world_and_the_command_is_on_the_page():
    for cls in (student.World, student.Robot, student.Ball, student.Command, student.PassMessage,
                student.GameInfo, student.FieldGeometry):
        fields = [field.name for field in dataclasses.fields(cls)]
        public = [name for name, value in vars(cls).items() if not name.startswith("_")
                  and (callable(value) or isinstance(value, property | staticmethod
                                                     | classmethod))]
        assert missing_names(fields + public) == [], cls.__name__


def test_every_state_and_set_play_is_on_the_page():
    names = [m.name for m in student.GameState] + [m.name for m in student.SetPlay]
    assert missing_names(names) == []


def test_every_ready_made_task_and_its_parameters_are_on_the_page():
    team = tomllib.loads((REPOSITORY / "exercises" / "team.toml").read_text())
    listed = set(re.findall(r"^\| `(\w+)\(world, number, params", PAGE, re.MULTILINE))
    assert listed == set(team["tasks"]), "the page's task table and exercises/team.toml differ"
    skills = importlib.import_module("exercises.skills")
    for name in ("GoTo", "Kick", "ReflectiveKick"):
        fields = [field.name for field in dataclasses.fields(getattr(skills, name))]
        row = next(line for line in PAGE.splitlines() if f"`{name}(" in line)
        assert missing_names(fields, set(re.findall(r"\w+", row))) == [], name


def test_the_checker_finds_a_missing_name():
    assert missing_names(["World", "no_such_thing"]) == ["no_such_thing"]
