"""Has the student written anything, and which graded functions are their own? (trusted side)

Two rules, both decided by the grader from the submitted source, never by the student's code:

* **not attempted**: every file of the exercise the submission brings is, after normalisation,
  the stub the release ships (a missing file is the stub). Normalised = the parsed module
  (``ast.dump``: no comments, no blank lines, no formatting) without its docstring and without
  top-level imports and plain aliases (``name = other`` or ``name = module.attr``), so adding
  ``from framework.world.units import wrap_angle`` to the stub is still not an attempt. Such a
  submission gets 0 points on every check, label ``not attempted``.
* **own functions**: the names a submission binds last with a ``def`` (or a ``lambda``, or
  ``name = own_function``) at the top level of the exercise file. A graded function bound any
  other way (imported, assigned from another module's attribute) is ``not your code``: the
  call is not made and the check earns nothing; so is a ``def`` whose whole body returns the
  same function of an import (``return units.wrap_angle(a)``). The sandboxed child also
  compares each function's ``__module__`` and ``co_filename`` with the student's module
  (:mod:`framework.grading.child`), which catches ``globals()`` tricks; that side is
  untrusted, this side is not.

The stubs come from ``framework/grading/stubs.json`` (file name -> source) when it exists
(``kickoff release`` writes it, because in a release ``exercises/`` is the student's own working
copy), else from the repository's ``exercises/``.
"""

from __future__ import annotations

import ast
import hashlib
import json
import threading
from pathlib import Path

from framework.paths import REPOSITORY

NOT_ATTEMPTED = "not attempted"
NOT_YOUR_CODE = "not your code"
STUBS_FILE = Path(__file__).with_name("stubs.json")
_PARSE_LOCK = threading.Lock()


def _parse(source: str) -> ast.Module:
    """``ast.parse``, one thread at a time: CPython 3.11's parser is not safe to run in several
    threads at once (``SystemError: AST constructor recursion depth mismatch``), and the grader
    grades submissions in threads."""
    with _PARSE_LOCK:
        return ast.parse(source)


def normalised(source: str) -> str | None:
    """The source's fingerprint for the stub comparison (None if it does not parse)."""
    try:
        tree = _parse(source)
    except (SyntaxError, ValueError):
        return None
    body = list(tree.body)
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        body = body[1:]
    kept = [statement for statement in body if not _is_import_or_alias(statement)]
    text = "\n".join(ast.dump(statement, annotate_fields=False) for statement in kept)
    return hashlib.sha256(text.encode()).hexdigest()


def _is_import_or_alias(statement: ast.stmt) -> bool:
    if isinstance(statement, (ast.Import, ast.ImportFrom)):
        return True
    if isinstance(statement, ast.Assign) and all(isinstance(t, ast.Name)
                                                 for t in statement.targets):
        return _is_reference(statement.value)
    return False


def _is_reference(node: ast.expr) -> bool:
    while isinstance(node, ast.Attribute):
        node = node.value
    return isinstance(node, ast.Name)


def stub_fingerprints(exercises_dir: Path = REPOSITORY / "exercises") -> dict[str, str]:
    """File name -> fingerprint of every shipped stub (``stubs.json`` first, see the module)."""
    sources: dict[str, str] = {}
    if STUBS_FILE.is_file():
        try:
            doc = json.loads(STUBS_FILE.read_text(encoding="utf-8"))
            sources = {str(k): str(v) for k, v in doc.items()}
        except (OSError, ValueError, AttributeError):
            sources = {}
    if not sources:
        sources = {path.name: path.read_text(encoding="utf-8")
                   for path in sorted(exercises_dir.glob("*.py"))}
    out = {}
    for name, source in sources.items():
        fingerprint = normalised(source)
        if fingerprint is not None:
            out[name] = fingerprint
    return out


def _read(path: Path) -> str | None:
    try:
        if path.is_symlink() or not path.is_file():
            return None
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None


def not_attempted(submission: Path, files: tuple[str, ...] | None) -> bool:
    """True if every exercise file of ``submission`` is the untouched stub.

    ``files``: the files that count (the exercise's); None: every ``.py`` file of the
    submission that has a stub of the same name (the team exercise).
    """
    stubs = stub_fingerprints()
    if files is None:
        names = tuple(p.name for p in sorted(submission.glob("*.py")) if p.name in stubs)
    else:
        names = files
    for name in names:
        text = _read(submission / name)
        if text is None:
            continue  # missing: the stub is used
        if name not in stubs or normalised(text) != stubs[name]:
            return False
    return True


def own_functions(source: str) -> set[str] | None:
    """The names the module binds last with a top-level ``def`` (None if it does not parse).

    Statements inside top-level ``if``/``try``/``with`` blocks count as top level.
    """
    try:
        tree = _parse(source)
    except (SyntaxError, ValueError):
        return None
    own: set[str] = set()
    imported: dict[str, str] = {}   # name bound by an import -> the name it imports

    def bound_names(target: ast.AST) -> list[str]:
        return [node.id for node in ast.walk(target) if isinstance(node, ast.Name)]

    def visit(statements: list[ast.stmt]) -> None:
        for statement in statements:
            if isinstance(statement, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if _forwards(statement, imported):
                    own.discard(statement.name)
                else:
                    own.add(statement.name)
            elif isinstance(statement, ast.ClassDef):
                own.discard(statement.name)
            elif isinstance(statement, (ast.Import, ast.ImportFrom)):
                for alias in statement.names:
                    imported[alias.asname or alias.name.split(".")[0]] = alias.name
                    if alias.name == "*":
                        own.clear()  # it may rebind any name
                    own.discard((alias.asname or alias.name).split(".")[0])
            elif isinstance(statement, ast.Assign):
                value = statement.value
                names = [n for target in statement.targets for n in bound_names(target)]
                if isinstance(value, ast.Lambda) or (isinstance(value, ast.Name)
                                                     and value.id in own):
                    own.update(names)  # a lambda, or another name for an own function
                else:
                    own.difference_update(names)
            elif isinstance(statement, (ast.AnnAssign, ast.AugAssign)):
                own.difference_update(bound_names(statement.target))
            elif isinstance(statement, (ast.For, ast.AsyncFor)):
                own.difference_update(bound_names(statement.target))
                visit(statement.body)
                visit(statement.orelse)
            elif isinstance(statement, ast.Delete):
                for target in statement.targets:
                    own.difference_update(bound_names(target))
            elif isinstance(statement, ast.If):
                visit(statement.body)
                visit(statement.orelse)
            elif isinstance(statement, (ast.With, ast.AsyncWith, ast.While)):
                visit(statement.body)
            elif isinstance(statement, ast.Try):
                visit(statement.body)
                for handler in statement.handlers:
                    visit(handler.body)
                visit(statement.orelse)
                visit(statement.finalbody)
    visit(tree.body)
    return own


def _forwards(function: ast.FunctionDef | ast.AsyncFunctionDef, imported: dict[str, str]) -> bool:
    """True for a ``def name(...)`` whose whole body returns a call of the same name from an
    import: ``return units.wrap_angle(a)`` in ``def wrap_angle(a)``, or of an imported
    function of that name under another name (a wrapper around shipped code)."""
    body = function.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]
    if len(body) != 1 or not isinstance(body[0], ast.Return):
        return False
    call = body[0].value
    if not isinstance(call, ast.Call):
        return False
    callee = call.func
    if isinstance(callee, ast.Attribute):
        root = callee.value
        while isinstance(root, ast.Attribute):
            root = root.value
        return (callee.attr == function.name and isinstance(root, ast.Name)
                and root.id in imported)
    if isinstance(callee, ast.Name) and callee.id in imported:
        return imported[callee.id].rsplit(".", 1)[-1] == function.name
    return False


def not_attempted_reason(files: tuple[str, ...] | None) -> str:
    """The friendly line for an untouched stub, with the fix."""
    where = (", ".join(f"exercises/{name}" for name in files) if files
             else "any of your team's files in exercises/ (roles.py, skills.py, ...)")
    return (f"not attempted: you have not changed {where} yet (it is the stub the release "
            f"ships), so no check was run and every check scores 0. Write your code where it "
            f"says # YOUR CODE HERE, run `kickoff check`, and submit the changed file.")


def not_your_code_reason(name: str, file: str) -> str:
    """Why a graded function that is imported or aliased earns nothing."""
    return (f"not your code: {name}() is not defined in your {file} (it is imported or "
            f"assigned from another module), so this check earns nothing. Write {name}() "
            f"yourself with `def {name}(...)` in {file}, where it says # YOUR CODE HERE.")
