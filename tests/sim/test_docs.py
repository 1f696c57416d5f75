"""docs/simulator.md must stay true: its Python examples run, in order, in one namespace."""

from __future__ import annotations

import re

from tests.paths import DOCS

DOC = DOCS / "simulator.md"


def test_every_python_example_in_the_simulator_page_runs():
    examples = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert len(examples) == 3
    namespace: dict = {}
    for example in examples:
        exec(compile(example, str(DOC), "exec"), namespace)
