"""docs/architecture.md stays true: every file, module and name it cites exists, and its picture of
the layers is the layers contract of pyproject.toml.

What counts as a citation (in inline code, and in fenced blocks for paths and modules):

* a path of the checkout, ``framework/...``, ``sim/...``, ``docs/...`` (globs allowed): it exists;
* a bare file name, ``team.toml``: some file of the checkout has that name;
* a dotted module, ``framework.server.core`` (maybe followed by ``.Class.member``): its module
  file exists (or it imports), and the names after it are defined there;
* a code name, ``ServerCore.on_frame``, ``encode_packet``, ``kfw_control_step``, ``Simulator``: it
  is defined in a file cited in the same table row, list item or paragraph (so a name always
  stands beside its file). ``Class.member`` needs the class and the member (a method, a class
  attribute, a dataclass field or a ``self.`` attribute); in C files the identifier must appear.
"""

from __future__ import annotations

import ast
import functools
import importlib
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from tests.paths import DOCS, REPOSITORY

DOC = DOCS / "architecture.md"
MODULE_ROOTS = ("framework", "sim", "firmware", "solutions", "baseline", "exercises")
PATH_ROOTS = MODULE_ROOTS + ("docs", "tests", "tools")
SKIPPED_FOLDERS = {".git", ".venv", "node_modules", "__pycache__", "build"}
SOURCE_SUFFIXES = (".py", ".c", ".h", ".proto")

PATH = re.compile(rf"(?<![\w./-])(?:{'|'.join(PATH_ROOTS)})/[\w./*-]*")
DOTTED = re.compile(rf"(?<![\w./-])(?:{'|'.join(MODULE_ROOTS)})(?:\.[A-Za-z_]\w*)+")
FILE_NAME = re.compile(r"(?<![\w./-])[\w-]+\.(?:py|toml|md|c|h|proto|json|txt)(?![\w/])")
NAME = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*(?:\(\))?")
FENCED_NAME = re.compile(r"(?<![\w./-])(?:[A-Z]\w*\.[a-z_]\w*|[a-z_]\w*\(\))(?![\w/])")
LAYER = re.compile(r"[a-z]\w*(?:\.\w+)*(?:\s+[|:]\s+[a-z]\w*(?:\.\w+)*)*")


@dataclass(frozen=True)
class Unit:
    """A piece of the page whose citations belong together: a table row, a list item, a
    paragraph or a fenced block."""

    line: int
    text: str
    fenced: bool


def units(text: str) -> list[Unit]:
    found: list[Unit] = []
    current: list[str] = []
    start = 0
    fence: list[str] | None = None

    def close() -> None:
        nonlocal current
        if current:
            found.append(Unit(start, " ".join(current), False))
        current = []

    for number, line in enumerate(text.splitlines(), 1):
        if fence is not None:
            if line.strip().startswith("```"):
                found.append(Unit(start, "\n".join(fence), True))
                fence = None
            else:
                fence.append(line)
            continue
        if line.strip().startswith("```"):
            close()
            fence, start = [], number
            continue
        stripped = line.strip()
        if (not stripped or stripped.startswith(("|", "#", "<!--"))
                or re.match(r"(?:\d+\.|[-*])\s", stripped)):
            close()
        if stripped.startswith(("|", "#")):
            found.append(Unit(number, stripped, False))
        elif stripped:
            if not current:
                start = number
            current.append(stripped)
    close()
    return found


def _source_files(path: Path) -> list[Path]:
    if path.is_dir():
        return sorted(p for p in path.rglob("*") if p.suffix in SOURCE_SUFFIXES)
    return [path] if path.suffix in SOURCE_SUFFIXES else []


@functools.cache
def _files_named(name: str, root: Path) -> tuple[Path, ...]:
    found = []
    for folder in [root] + [root / top for top in PATH_ROOTS]:
        if not folder.is_dir():
            continue
        candidates = folder.glob(name) if folder == root else folder.rglob(name)
        found += [p for p in candidates if p.is_file()
                  and not SKIPPED_FOLDERS & set(p.relative_to(root).parts)]
    return tuple(sorted(set(found)))


def _module_file(parts: list[str], root: Path) -> Path | None:
    base = root.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    compiled = sorted(base.parent.glob(base.name + ".*.so")) if base.parent.is_dir() else []
    return compiled[0] if compiled else None


@functools.cache
def _definitions(path: Path) -> frozenset[str]:
    """Every name a Python file defines: ``name`` at the top, ``Class.member`` inside classes
    (methods, class attributes, dataclass fields, ``self.`` attributes of its methods)."""
    names: set[str] = set()

    def targets(node: ast.AST) -> list[str]:
        if isinstance(node, ast.Name):
            return [node.id]
        if isinstance(node, ast.Tuple):
            return [name for element in node.elts for name in targets(element)]
        return []

    def assigned(statement: ast.stmt) -> list[str]:
        if isinstance(statement, ast.Assign):
            return [name for target in statement.targets for name in targets(target)]
        if isinstance(statement, ast.AnnAssign):
            return targets(statement.target)
        return []

    tree = ast.parse(path.read_text(encoding="utf-8"))
    for statement in tree.body:
        if isinstance(statement, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(statement.name)
        names.update(assigned(statement))
        if isinstance(statement, (ast.Import, ast.ImportFrom)):
            names.update((alias.asname or alias.name).split(".")[0] for alias in statement.names)
        if isinstance(statement, ast.ClassDef):
            for member in statement.body:
                if isinstance(member, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    names.add(f"{statement.name}.{member.name}")
                names.update(f"{statement.name}.{name}" for name in assigned(member))
            for node in ast.walk(statement):
                if (isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store)
                        and isinstance(node.value, ast.Name) and node.value.id == "self"):
                    names.add(f"{statement.name}.{node.attr}")
    return frozenset(names)


def _defined_in(name: str, path: Path) -> bool:
    name = name.removesuffix("()")
    if path.suffix in (".c", ".h", ".proto"):
        return re.search(rf"\b{re.escape(name.split('.')[-1])}\b",
                         path.read_text(encoding="utf-8")) is not None
    if path.suffix != ".py":
        return False
    defined = _definitions(path)
    if "." in name:
        return name in defined
    return name in defined or any(entry.endswith("." + name) for entry in defined)


def _is_code_name(span: str) -> bool:
    if not NAME.fullmatch(span):
        return False
    if "." in span or span.endswith("()") or "_" in span:
        return True
    return span[0].isupper() and any(c.islower() for c in span)


def _check_path(path: str, root: Path) -> str | None:
    path = path.rstrip(".")
    if any(c in path for c in "*?["):
        return None if any(root.glob(path)) else f"`{path}` matches no file"
    return None if (root / path).exists() else f"`{path}` does not exist"


def _check_dotted(name: str, root: Path) -> tuple[str | None, Path | None]:
    parts = name.split(".")
    for end in range(len(parts), 0, -1):
        module = _module_file(parts[:end], root)
        if module is None:
            continue
        rest = ".".join(parts[end:])
        if rest and not (module.suffix == ".py" and _defined_in(rest, module)):
            return f"`{name}`: {'.'.join(parts[:end])} defines no {rest}", module
        return None, module
    try:
        importlib.import_module(name)
    except ImportError:
        return f"`{name}` is neither a module file nor importable", None
    return None, None


def problems(text: str, root: Path = REPOSITORY) -> list[str]:
    """Every citation of ``text`` (a page of Markdown) that does not hold, as ``line N: why``."""
    found: list[str] = []
    for unit in units(text):
        spans = [unit.text] if unit.fenced else re.findall(r"`([^`]+)`", unit.text)
        sources: list[Path] = []
        names: list[str] = []
        for span in spans:
            for path in PATH.findall(span) if unit.fenced or " " in span else (
                    [span] if PATH.fullmatch(span) else []):
                problem = _check_path(path, root)
                if problem:
                    found.append(f"line {unit.line}: {problem}")
                else:
                    sources += _source_files(root / path.rstrip("."))
            for dotted in DOTTED.findall(span) if unit.fenced else (
                    [span] if DOTTED.fullmatch(span) else []):
                problem, module = _check_dotted(dotted, root)
                if problem:
                    found.append(f"line {unit.line}: {problem}")
                elif module is not None:
                    sources.append(module)
            for file_name in FILE_NAME.findall(span) if unit.fenced or " " in span else (
                    [span] if FILE_NAME.fullmatch(span) else []):
                files = _files_named(file_name, root)
                if not files:
                    found.append(f"line {unit.line}: no file of the checkout is named "
                                 f"`{file_name}`")
                sources += [f for f in files if f.suffix in SOURCE_SUFFIXES]
            if unit.fenced:
                names += FENCED_NAME.findall(span)
            elif (_is_code_name(span) and not DOTTED.fullmatch(span)
                  and not FILE_NAME.fullmatch(span)):
                names.append(span)
        for name in names:
            if not sources:
                found.append(f"line {unit.line}: `{name}` is cited without its file beside it")
            elif not any(_defined_in(name, source) for source in sources):
                cited = ", ".join(sorted({str(s.relative_to(root)) for s in sources}))
                found.append(f"line {unit.line}: `{name}` is defined in none of {cited}")
    return found


def doc_layers(text: str) -> list[str]:
    """The layers of the page's picture, top to bottom, as ``a | b`` strings."""
    block = re.search(r"<!--[^>]*layer lines below.*?-->\s*```[^\n]*\n(.*?)```", text, re.S)
    assert block, "docs/architecture.md has no layer picture after its 'layer lines below' note"
    layers = []
    for line in block.group(1).splitlines():
        match = LAYER.match(line.strip())
        if match and match.group(0).split(".")[0].split()[0] in MODULE_ROOTS:
            layers.append(re.sub(r"\s+", " ", match.group(0)))
    return layers


def doc_teams(text: str) -> list[str]:
    """The team folders the picture's arrow names (``<---  solutions/  baseline/ ...``)."""
    block = re.search(r"<!--[^>]*layer lines below.*?-->\s*```[^\n]*\n(.*?)```", text, re.S)
    assert block
    arrows = [line.split("<-", 1)[1] for line in block.group(1).splitlines() if "<-" in line]
    return sorted(name for line in arrows for name in re.findall(r"(\w+)/", line))


def pyproject_contracts() -> list[dict]:
    with open(REPOSITORY / "pyproject.toml", "rb") as file:
        return tomllib.load(file)["tool"]["importlinter"]["contracts"]


def pyproject_layers() -> list[str]:
    (contract,) = [c for c in pyproject_contracts() if c["type"] == "layers"]
    return [re.sub(r"\s+", " ", layer.strip()) for layer in contract["layers"]]


def test_every_path_module_and_name_the_page_cites_exists():
    assert problems(DOC.read_text(encoding="utf-8")) == []


def test_the_picture_shows_the_layers_of_pyproject_toml_top_to_bottom():
    assert doc_layers(DOC.read_text(encoding="utf-8")) == pyproject_layers()


def test_the_picture_names_the_teams_the_contracts_hold_to_framework_student():
    (teams,) = [c for c in pyproject_contracts()
                if c["type"] == "forbidden" and "framework.student" not in c["forbidden_modules"]
                and "framework" not in c["source_modules"]]
    assert doc_teams(DOC.read_text(encoding="utf-8")) == sorted(teams["source_modules"])


def test_the_checker_finds_what_does_not_exist():
    """The checks above can fail: a small page with one wrong citation of each kind."""
    bad = "\n".join([
        "| `framework/server/no_such_file.py` | a file |",
        "| `framework.server.no_such_module` | a module |",
        "| `framework.server.core.ServerCore.no_such_method` | a member after a module |",
        "| `framework/server/core.py` (`ServerCore.no_such_method`, `no_such_function()`) |",
        "| `ServerCore.on_frame` and no file |",
        "| `no_such_file_anywhere.toml` |",
        "",
        "```",
        "framework/no/such/path.py and RobotBrain.no_such_method in framework/client/engine.py",
        "```",
    ])
    found = problems(bad)
    assert len(found) == 9, found
    for expected in ("no_such_file.py", "no_such_module", "core defines no ServerCore.no_such",
                     "`ServerCore.no_such_method` is defined in none of framework/server/core.py",
                     "`no_such_function()` is defined in none",
                     "`ServerCore.on_frame` is cited without its file",
                     "`no_such_file_anywhere.toml`", "framework/no/such/path.py",
                     "`RobotBrain.no_such_method` is defined in none of framework/client"):
        assert any(expected in problem for problem in found), (expected, found)
    good = ("| `framework/server/core.py` (`ServerCore.on_frame`, `ServerCore.counters`, "
            "`encode_packet` of `framework.radio.packet`), `kfw_control_step` in "
            "`firmware/src/kfw_control.c`, `framework/**/role_table.toml`, `team.toml` |")
    assert problems(good) == []


def test_the_layer_reader_reads_the_picture_as_written():
    page = ("<!-- the layer lines below -->\n```\n top: nothing\n   framework.cli     the cli\n"
            "   sim | firmware   <----  solutions/  baseline/\n   framework.world\n```\n")
    assert doc_layers(page) == ["framework.cli", "sim | firmware", "framework.world"]
    assert doc_layers(page) != pyproject_layers()
    assert doc_teams(page) == ["baseline", "solutions"]
