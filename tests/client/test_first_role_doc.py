"""docs/first-role.md: every python block runs, in order, in one namespace; its TOML is a team
that resolves."""

import re
import tomllib

from framework.client.team import resolve_team
from tests.paths import DOCS

DOC = DOCS / "first-role.md"


def blocks(language):
    return re.findall(rf"```{language}\n(.*?)```", DOC.read_text(), flags=re.S)


def test_the_python_examples_run():
    namespace = {}
    code = blocks("python")
    assert len(code) >= 4
    for block in code:
        exec(compile(block, str(DOC), "exec"), namespace)
    assert namespace["report"].ok is False          # the careless role's report, last


def test_the_team_example_is_a_working_team(tmp_path):
    (manifest,) = blocks("toml")
    tomllib.loads(manifest)
    folder = tmp_path / "my_team"
    folder.mkdir()
    (folder / "__init__.py").write_text("")
    code = blocks("python")
    # the import, the chasing role and the polite one (which checks itself on import)
    (folder / "my_roles.py").write_text("\n\n".join([code[0], code[1], code[4]]))
    (folder / "team.toml").write_text(manifest)
    spec = resolve_team(folder)
    assert spec.roles.load("AT1").__name__ == "PoliteChaseRole"
    assert spec.roles.load("GK").__name__ == "GoalkeeperRole"
