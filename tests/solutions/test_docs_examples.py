"""Every Python example in docs/algorithms/ runs, and its assertions hold.

The pages are written for the student, so their examples import ``exercises.*``; here they run
against the reference team (each ``exercises.`` import becomes ``solutions.``), whose answers
the examples' assertions state."""

import re

import pytest

from tests.paths import DOCS

DOCS = DOCS / "algorithms"
PAGES = sorted(DOCS.glob("*.md"))
BLOCK = re.compile(r"^```python\n(.*?)^```", re.DOTALL | re.MULTILINE)


def against_the_reference(block: str) -> str:
    """The example with its imports of the student's modules pointed at the reference team."""
    return re.sub(r"\b(from|import) exercises\.", r"\1 solutions.", block)


def test_every_algorithm_page_is_there():
    names = {page.name for page in PAGES}
    assert {"path-planning.md", "reflective-kick.md", "value-of-safety.md",
            "value-of-danger.md"} <= names


@pytest.mark.parametrize("page", [p for p in PAGES if BLOCK.search(p.read_text())],
                         ids=lambda p: p.name)
def test_examples_run(page, capsys):
    namespace: dict = {}
    for block in BLOCK.findall(page.read_text()):
        exec(compile(against_the_reference(block), str(page), "exec"), namespace)  # noqa: S102 - our own docs


def test_planning_example_prints_what_the_page_says():
    page = (DOCS / "path-planning.md").read_text()
    block = BLOCK.findall(page)[0]
    expected = re.search(r"^# (detour \[.*\])$", block, re.MULTILINE).group(1)
    namespace: dict = {}
    import contextlib
    import io
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(against_the_reference(block), "path-planning.md", "exec"),
             namespace)  # noqa: S102
    assert out.getvalue().strip() == expected
