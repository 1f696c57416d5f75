"""kickoff.toml, the course layout: read, checked, and a broken one reported in one line."""

from __future__ import annotations

import pytest

from framework import cli, paths
from framework.paths import CourseLayout, LayoutError, read_layout
from tests.paths import REPOSITORY


def test_the_repository_layout_names_the_reference_team_and_the_hidden_checks():
    found = read_layout(REPOSITORY / "kickoff.toml")
    assert "solutions" in found.named_teams
    assert found.reference == REPOSITORY / "solutions"
    assert found.hidden_checks == REPOSITORY / "instructor" / "hidden"


def test_no_file_gives_the_defaults(tmp_path):
    assert read_layout(tmp_path / "kickoff.toml") == CourseLayout()


@pytest.mark.parametrize("text, says", [
    ("[teams\nnamed = 1\n", "not valid TOML"),
    ("[teams]\nblue = 3\n", "[teams] blue must be a string"),
    ("[teams]\nnamed = \"exercises\"\n", "[teams] named must be a list of folder names"),
    ("[course]\nhidden_checks = [\"x\"]\n", "[course] hidden_checks must be a string"),
    (b"[teams]\nblue = \"\xff\"\n", "not valid TOML"),
])
def test_a_broken_layout_is_refused_naming_the_file_and_the_key(tmp_path, text, says):
    path = tmp_path / "kickoff.toml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    with pytest.raises(LayoutError) as raised:
        read_layout(path)
    assert str(path) in str(raised.value) and says in str(raised.value)


@pytest.fixture
def broken_layout(tmp_path, monkeypatch):
    path = tmp_path / "kickoff.toml"
    path.write_text("[teams]\nblue = 3\n")
    monkeypatch.setattr(paths, "LAYOUT_FILE", path)
    paths.layout.cache_clear()
    yield path
    paths.layout.cache_clear()


@pytest.mark.parametrize("argv", [["match", "--help"], ["check", "turn"], ["client", "--help"]])
def test_kickoff_reports_a_broken_layout_in_one_line_and_exits_2(broken_layout, capsys, argv):
    # The match, check and client options read the layout (the named teams, the defaults), so
    # each command meets the broken file before it does anything.
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("kickoff: ") and "Traceback" not in err
    assert str(broken_layout) in err and "[teams] blue must be a string" in err
    assert "Fix kickoff.toml" in err
