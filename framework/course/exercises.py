"""Generate ``exercises/`` from ``solutions/`` by stripping the marked solution regions.

Only ``solutions/`` is edited by hand (the project's style guide, "Exercises from solutions").
A solution region is the code between two comment lines::

    # BEGIN SOLUTION
    ...the reference code...
    # END SOLUTION

In the exercise the region becomes a *runnable default* at the indentation of the BEGIN line::

    # YOUR CODE HERE
    return 0.0

so that every generated stub imports and runs (a freshly generated team plays a legal, if poor,
match). The default is chosen in this order:

1. ``# DEFAULT: <statement>`` lines written directly after ``# BEGIN SOLUTION`` (one statement
   per line, e.g. ``# DEFAULT: return RobotCommand()``). They are copied as code.
2. If the region does not end its function (code after the region still runs and returns), the
   default is nothing when the region's block has other statements, else ``pass``.
3. Otherwise the default is ``return <value>``, where the value is derived from the function's
   return annotation: ``float`` -> ``0.0``, ``int`` -> ``0``, ``bool`` -> ``False``, ``str`` ->
   ``""``, ``X | None`` -> ``None``, ``tuple[A, B]`` -> ``(a, b)``, ``tuple[A, ...]``/``list``/
   ``Sequence`` -> empty, a module-level alias (``Point = tuple[float, float]``) is resolved, a
   dataclass defined in the same module is built from its fields' defaults, and ``RobotCommand``
   is the stop command ``RobotCommand()`` (see :data:`KNOWN_DEFAULTS`). A function returning
   anything else needs an explicit ``# DEFAULT:`` line; the generator says so, with file and line.

Imports of the reference package are rewritten for the exercise package: ``from solutions.x
import y`` -> ``from exercises.x import y``, ``import solutions.x`` -> ``import exercises.x``, and a
string that starts with ``solutions.`` (a registry entry ``"solutions.roles:AttackerRole"``) ->
``exercises.``.

Errors (nested BEGIN, END without BEGIN, a region left open at the end of the file, marker text
that is not on a comment line of its own, a default that cannot be chosen, a stub that does not
parse) are :class:`ExerciseError` with ``file:line``.

Run it as ``kickoff exercises`` or ``python -m framework.course.exercises`` from the repository.
"""

from __future__ import annotations

import argparse
import ast
import filecmp
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from framework.paths import REPOSITORY

SOLUTIONS_DIR = REPOSITORY / "solutions"
EXERCISES_DIR = REPOSITORY / "exercises"

BEGIN_RE = re.compile(r"^(?P<indent>[ \t]*)#+[ \t]*BEGIN SOLUTION[ \t]*$")
END_RE = re.compile(r"^[ \t]*#+[ \t]*END SOLUTION[ \t]*$")
DEFAULT_RE = re.compile(r"^[ \t]*#[ \t]*DEFAULT:[ \t]?(?P<code>.*)$")
MARKER_TEXT_RE = re.compile(r"(BEGIN|END) SOLUTION")
IMPORT_RE = re.compile(r"^(?P<head>[ \t]*(?:from|import)[ \t]+)solutions(?=[.\s])")
STRING_RE = re.compile(r"""(?P<quote>["'])solutions\.""")
CITED_RE = re.compile(r"\bsolutions(?=[./][A-Za-z_])")

YOUR_CODE_HERE = "# YOUR CODE HERE"

KNOWN_DEFAULTS: dict[str, str] = {
    "RobotCommand": "RobotCommand()",  # the stop command: no motion, kicker and dribbler off
    "float": "0.0",
    "int": "0",
    "bool": "False",
    "str": '""',
    "None": "None",
    "list": "[]",
    "dict": "{}",
    "set": "set()",
    "tuple": "()",
    "Sequence": "()",
    "Iterable": "()",
    "Mapping": "{}",
}
"""Default values by type name. ``RobotCommand()`` is the stop command (framework.world.state)."""

COMMENT_SUFFIXES = (".py", ".toml", ".txt", ".cfg", ".ini", ".yaml", ".yml")
"""Files copied with a ``#`` comment header; any other kind of file in solutions/ is an error."""


class ExerciseError(ValueError):
    """A problem in a solution file, with the place it is at (``path:line: message``)."""

    def __init__(self, path: Path | str, line: int, message: str) -> None:
        super().__init__(f"{path}:{line}: {message}")
        self.path = str(path)
        self.line = line
        self.message = message


@dataclass(frozen=True)
class Region:
    """One solution region: the 1-based line numbers of its markers and its default lines."""

    begin: int
    end: int
    indent: str
    defaults: tuple[str, ...]


EXERCISE_HEADER = (
    "# Your exercise: write your code where it says YOUR CODE HERE; the rest is given.")
"""The first line of a generated file with solution regions: it speaks to the student."""
GIVEN_HEADER = "# Given: this file works as it is; read it, use it, change it if you need to."
"""The first line of a generated file without solution regions."""
GENERATED_HEADERS = (EXERCISE_HEADER, GIVEN_HEADER)
"""Every generated file starts with one of these (and so says it was made by the generator:
``kickoff exercises`` writes nothing else with these lines)."""


def header_line(relative: str, has_regions: bool = True) -> str:
    """The first line of a generated file (short enough for the line-length lint).

    ``relative`` is kept for the callers' sake: the header does not name the reference file,
    since the student's copy of the course has none.
    """
    del relative
    return EXERCISE_HEADER if has_regions else GIVEN_HEADER


def find_regions(lines: list[str], path: Path | str) -> list[Region]:
    """The solution regions of a file, checked for nesting and termination.

    Args:
        lines: the file's lines without line endings.
        path: the file's name, for error messages.

    Raises:
        ExerciseError: a nested or unterminated region, an END without BEGIN, or marker text
            that is not on a comment line of its own.
    """
    regions: list[Region] = []
    open_at: int | None = None
    indent = ""
    for number, line in enumerate(lines, start=1):
        begin, end = BEGIN_RE.match(line), END_RE.match(line)
        if begin:
            if open_at is not None:
                raise ExerciseError(path, number, f"BEGIN SOLUTION inside the region opened at "
                                                  f"line {open_at}; regions cannot be nested: "
                                                  f"close the first one with END SOLUTION")
            open_at, indent = number, begin.group("indent")
        elif end:
            if open_at is None:
                raise ExerciseError(path, number, "END SOLUTION without a BEGIN SOLUTION before it")
            defaults = []
            for inner in lines[open_at:number - 1]:
                match = DEFAULT_RE.match(inner)
                if not match:
                    break
                defaults.append(match.group("code").rstrip())
            regions.append(Region(open_at, number, indent, tuple(defaults)))
            open_at = None
        elif MARKER_TEXT_RE.search(line):
            raise ExerciseError(path, number, "the text 'BEGIN/END SOLUTION' is only allowed as a "
                                              "marker comment on a line of its own, e.g. "
                                              "'    # BEGIN SOLUTION'")
    if open_at is not None:
        raise ExerciseError(path, open_at, "BEGIN SOLUTION is never closed; add '# END SOLUTION' "
                                           "after the reference code")
    return regions


def _enclosing_function(tree: ast.AST, line: int) -> ast.FunctionDef | ast.AsyncFunctionDef | None:
    best = None
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if node.lineno <= line <= (node.end_lineno or node.lineno):
                if best is None or node.lineno > best.lineno:
                    best = node
    return best


class _Defaults:
    """Derives a default value expression from a return annotation (see the module docstring)."""

    def __init__(self, tree: ast.Module) -> None:
        self.aliases: dict[str, ast.expr] = {}
        self.dataclasses: dict[str, ast.ClassDef] = {}
        for node in tree.body:
            if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(
                    node.targets[0], ast.Name) and isinstance(node.value, (ast.Subscript, ast.Name,
                                                                           ast.BinOp)):
                self.aliases[node.targets[0].id] = node.value
            elif isinstance(node, ast.ClassDef) and any(
                    "dataclass" in ast.unparse(decorator) for decorator in node.decorator_list):
                self.dataclasses[node.name] = node

    def value(self, annotation: ast.expr, depth: int = 0) -> str | None:
        if depth > 8:
            return None
        if isinstance(annotation, ast.Constant):
            if annotation.value is None:
                return "None"
            if isinstance(annotation.value, str):  # a string annotation "X"
                try:
                    return self.value(ast.parse(annotation.value, mode="eval").body, depth + 1)
                except SyntaxError:
                    return None
            return None
        if isinstance(annotation, ast.BinOp) and isinstance(annotation.op, ast.BitOr):
            parts = [ast.unparse(annotation.left), ast.unparse(annotation.right)]
            return "None" if "None" in parts else self.value(annotation.left, depth + 1)
        name = ast.unparse(annotation.value if isinstance(annotation, ast.Subscript)
                           else annotation).split(".")[-1]
        if isinstance(annotation, ast.Subscript):
            args = annotation.slice
            items = list(args.elts) if isinstance(args, ast.Tuple) else [args]
            if name == "Optional":
                return "None"
            if name == "tuple":
                if len(items) == 2 and isinstance(items[1], ast.Constant) and items[1].value is ...:
                    return "()"
                values = [self.value(item, depth + 1) for item in items]
                known = [value for value in values if value is not None]
                if len(known) < len(values):
                    return None
                return "(" + ", ".join(known) + ("," if len(known) == 1 else "") + ")"
            return KNOWN_DEFAULTS.get(name)
        if name in self.aliases:
            return self.value(self.aliases[name], depth + 1)
        if name in self.dataclasses:
            fields = []
            for statement in self.dataclasses[name].body:
                if isinstance(statement, ast.AnnAssign) and statement.value is None:
                    if "ClassVar" in ast.unparse(statement.annotation):
                        continue
                    value = self.value(statement.annotation, depth + 1)
                    if value is None:
                        return None
                    fields.append(value)
            return f"{name}({', '.join(fields)})"
        return KNOWN_DEFAULTS.get(name)


def unbound_after(function: ast.FunctionDef | ast.AsyncFunctionDef, region: Region) -> list[str]:
    """Names the region binds that the function reads after it and binds nowhere else."""
    def bound(node: ast.AST) -> bool:
        return isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store)
    inside: set[str] = set()
    outside: set[str] = set()
    read_after: set[str] = set()
    arguments = function.args
    for arg in arguments.posonlyargs + arguments.args + arguments.kwonlyargs + [
            arguments.vararg, arguments.kwarg]:
        if arg is not None:
            outside.add(arg.arg)
    for node in ast.walk(function):
        if not isinstance(node, ast.Name):
            continue
        in_region = region.begin < node.lineno < region.end
        if bound(node):
            (inside if in_region else outside).add(node.id)
        elif node.lineno > region.end:
            read_after.add(node.id)
    return sorted((inside & read_after) - outside)


def _shares_its_block(tree: ast.Module, region: Region) -> bool:
    """True if the statements of ``region`` sit in a block that has statements outside it too
    (so that the block stays valid Python without them, and a ``pass`` would only be noise)."""
    def inside(statement: ast.stmt) -> bool:
        return region.begin < statement.lineno and (statement.end_lineno or 0) < region.end

    for node in ast.walk(tree):
        for name in ("body", "orelse", "finalbody"):
            block = getattr(node, name, None)
            if isinstance(block, list) and block and isinstance(block[0], ast.stmt):
                if any(inside(s) for s in block):
                    return not all(inside(s) for s in block)
    return False


def _stub_lines(region: Region, tree: ast.Module, defaults: _Defaults, path: Path | str,
                lines: list[str], warnings: list[str]) -> list[str]:
    indent = region.indent
    if region.defaults:
        return [indent + YOUR_CODE_HERE] + [indent + code for code in region.defaults]
    function = _enclosing_function(tree, region.begin)
    after = [text for text in lines[region.end:(function.end_lineno if function else len(lines))]
             if text.strip() and not text.strip().startswith("#")]
    if function is None or after:
        missing = unbound_after(function, region) if function is not None else []
        if missing:
            names = ", ".join(missing)
            warnings.append(f"{path}:{region.begin}: the code after this region uses {names}, "
                            f"which only the region sets: the stub will fail with NameError; add "
                            f"'# DEFAULT: {missing[0]} = ...' lines after BEGIN SOLUTION")
            return [indent + f"{YOUR_CODE_HERE}: set {names}", indent + "pass"]
        if _shares_its_block(tree, region):
            return [indent + YOUR_CODE_HERE]  # the block has other code: nothing to hold it
        return [indent + YOUR_CODE_HERE, indent + "pass"]
    if function.returns is None:
        raise ExerciseError(path, region.begin,
                            f"function {function.name} has no return annotation, so no default "
                            f"can be chosen; add '# DEFAULT: return ...' after BEGIN SOLUTION")
    value = defaults.value(function.returns)
    if value is None:
        raise ExerciseError(path, region.begin,
                            f"no runnable default for {function.name} returning "
                            f"{ast.unparse(function.returns)}; add a line '# DEFAULT: return "
                            f"<harmless value>' directly after BEGIN SOLUTION")
    if value == "None":
        return [indent + YOUR_CODE_HERE, indent + "return None"]
    return [indent + YOUR_CODE_HERE, indent + f"return {value}"]


def rewrite_imports(line: str) -> str:
    """``solutions`` -> ``exercises`` in import statements, in module-path strings, and in the
    module and file names that comments and docstrings cite (``solutions.skills.go_to``,
    ``solutions/skills.py``): the student's copy names only their own package."""
    line = IMPORT_RE.sub(lambda match: match.group("head") + "exercises", line)
    line = STRING_RE.sub(lambda match: match.group("quote") + "exercises.", line)
    return CITED_RE.sub("exercises", line)


def strip_solutions(source: str, path: Path | str, relative: str | None = None,
                    warnings: list[str] | None = None) -> str:
    """The exercise version of one Python solution file.

    Args:
        source: the solution file's text.
        path: its name, for error messages.
        relative: its path relative to solutions/, for the header (default: the file name).
        warnings: if given, problems that do not stop the generation are appended here
            (a region whose stub leaves a name undefined that later code reads).

    Returns:
        The generated text: the header line, then the file with each region replaced by
        ``# YOUR CODE HERE`` and its runnable default, and imports rewritten.

    Raises:
        ExerciseError: a marker problem, no default can be chosen, or the solution or the
            generated stub does not parse.
    """
    lines = source.splitlines()
    regions = find_regions(lines, path)
    try:
        tree = ast.parse(source)
    except SyntaxError as error:
        raise ExerciseError(path, error.lineno or 1,
                            f"the solution does not parse: {error.msg}") from error
    defaults = _Defaults(tree)
    warnings = [] if warnings is None else warnings
    out = [header_line(relative or Path(path).name, bool(regions))]
    origin = [1]  # the solution line each output line comes from, for error messages
    cursor = 0
    for region in regions:
        out.extend(rewrite_imports(line) for line in lines[cursor:region.begin - 1])
        origin.extend(range(cursor + 1, region.begin))
        stub = _stub_lines(region, tree, defaults, path, lines, warnings)
        out.extend(stub)
        origin.extend([region.begin] * len(stub))
        cursor = region.end
    out.extend(rewrite_imports(line) for line in lines[cursor:])
    origin.extend(range(cursor + 1, len(lines) + 1))
    text = "\n".join(out) + "\n"
    try:
        ast.parse(text)
    except SyntaxError as error:
        line = origin[min(max((error.lineno or 1) - 1, 0), len(origin) - 1)]
        raise ExerciseError(path, line,
                            f"the generated exercise does not parse ({error.msg}) at its line "
                            f"{error.lineno}; check the DEFAULT lines and the markers' "
                            f"indentation") from error
    return text


NOTEBOOKS = "notebooks"
"""``solutions/notebooks/``: nbgrader source notebooks; their student versions are made by
``nbgrader generate_assignment``, not by this generator (docs/grading.md)."""


def solution_files(solutions: Path) -> list[Path]:
    """The files of solutions/ that become exercises (no caches, no notebooks), sorted."""
    return sorted(path for path in solutions.rglob("*") if path.is_file()
                  and "__pycache__" not in path.parts and path.suffix != ".pyc"
                  and path.relative_to(solutions).parts[0] != NOTEBOOKS)


def generate(solutions: Path = SOLUTIONS_DIR, out: Path = EXERCISES_DIR,
             warnings: list[str] | None = None) -> list[Path]:
    """Write the exercise package ``out`` from ``solutions``; replaces ``out`` entirely.

    Everything is generated in memory first, so an error leaves ``out`` as it was.

    Returns:
        The files written.

    Raises:
        ExerciseError: a problem in one of the solution files (``path:line: message``).
    """
    generated: dict[Path, str] = {}
    for path in solution_files(solutions):
        relative = path.relative_to(solutions).as_posix()
        shown = Path("solutions") / relative
        if path.suffix == ".py":
            generated[Path(relative)] = strip_solutions(path.read_text(encoding="utf-8"), shown,
                                                        relative, warnings)
        elif path.suffix in COMMENT_SUFFIXES:
            text = path.read_text(encoding="utf-8")
            regions = find_regions(text.splitlines(), shown)
            if regions:
                raise ExerciseError(shown, regions[0].begin,
                                    "solution regions are only supported in .py files")
            generated[Path(relative)] = (header_line(relative, False) + "\n"
                                         + "\n".join(rewrite_imports(line)
                                                     for line in text.splitlines()) + "\n")
        else:
            raise ExerciseError(shown, 1, f"don't know how to mark a {path.suffix or 'suffix-less'}"
                                          f" file as generated; keep only .py and "
                                          f"{', '.join(COMMENT_SUFFIXES[1:])} files in solutions/")
    if out.exists():
        shutil.rmtree(out)
    written = []
    for name, text in sorted(generated.items()):
        target = out / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")
        written.append(target)
    return written


def differences(expected: Path, actual: Path) -> list[str]:
    """Files that differ between two trees (missing, extra or changed), as relative paths."""
    def listing(root: Path) -> set[str]:
        return {p.relative_to(root).as_posix() for p in root.rglob("*")
                if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"} \
            if root.exists() else set()
    left, right = listing(expected), listing(actual)
    out = [f"missing: {name}" for name in sorted(left - right)]
    out += [f"extra: {name}" for name in sorted(right - left)]
    out += [f"changed: {name}" for name in sorted(left & right)
            if not filecmp.cmp(expected / name, actual / name, shallow=False)]
    return out


def check_up_to_date(solutions: Path = SOLUTIONS_DIR, exercises: Path = EXERCISES_DIR) -> list[str]:
    """Regenerate into a temporary folder and list how ``exercises`` differs from it."""
    with tempfile.TemporaryDirectory() as tmp:
        fresh = Path(tmp) / "exercises"
        generate(solutions, fresh)
        return differences(fresh, exercises)


def main(argv: list[str] | None = None) -> int:
    """``python -m framework.course.exercises [--check]``."""
    parser = argparse.ArgumentParser(prog="kickoff exercises",
                                     description="Generate exercises/ from solutions/.")
    parser.add_argument("--check", action="store_true",
                        help="do not write; exit 1 if exercises/ differs from a fresh generation")
    parser.add_argument("--solutions", type=Path, default=SOLUTIONS_DIR, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, default=EXERCISES_DIR, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    return run(args)


def run(args: argparse.Namespace) -> int:
    try:
        if args.check:
            diff = check_up_to_date(args.solutions, args.out)
            for line in diff:
                print(line)
            if diff:
                print("exercises/ is out of date: run `kickoff exercises` and commit the result",
                      file=sys.stderr)
            return 1 if diff else 0
        warnings: list[str] = []
        written = generate(args.solutions, args.out, warnings)
        for warning in warnings:
            print(f"warning: {warning}", file=sys.stderr)
    except ExerciseError as error:
        print(f"kickoff exercises: {error}", file=sys.stderr)
        return 2
    print(f"wrote {len(written)} files to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
