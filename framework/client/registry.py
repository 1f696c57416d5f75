"""Registries: short ids ("AT1", "move_to") for implementations written ``"module:attribute"``.

A registry imports an entry only when it is first asked for it, refuses an id given twice, and
answers a typo with "did you mean ...". A relative module (``".roles:AttackerRole"``) is
resolved against the registry's ``package`` (a team's own package).
"""

from __future__ import annotations

import difflib
import importlib
import importlib.util
import re
from collections.abc import Iterator

__all__ = ["Registry", "RegistryError"]

_TARGET = re.compile(r"\.*[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*:"
                     r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*|\.+:[A-Za-z_][A-Za-z0-9_]*")


class RegistryError(LookupError):
    """An id that is unknown, given twice, or whose target cannot be imported."""

    def __str__(self) -> str:  # KeyError-style quoting would hide the message's line breaks
        return str(self.args[0]) if self.args else ""


class Registry:
    """Maps short ids to ``"module:attribute"`` targets, importing lazily.

    Args:
        kind: what the registry holds, for messages ("role", "task").
        package: the package relative targets (``".roles:X"``) belong to.
    """

    def __init__(self, kind: str, package: str | None = None) -> None:
        self.kind = kind
        self.package = package
        self._targets: dict[str, str] = {}
        self._loaded: dict[str, object] = {}

    def register(self, entry_id: str, target: str) -> None:
        """Add ``entry_id`` -> ``target``; an id that is already there is refused.

        Raises:
            RegistryError: the id is taken, or the target is not written ``module:attribute``.
        """
        if not isinstance(entry_id, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*",
                                                             entry_id):
            raise RegistryError(f"{self.kind} id {entry_id!r} must be a short name of letters, "
                                f"digits and _ (like AT1 or move_to)")
        if entry_id in self._targets:
            raise RegistryError(f"{self.kind} {entry_id!r} is registered twice: first as "
                                f"{self._targets[entry_id]!r}, now as {target!r}; give the "
                                f"second one another id")
        if not isinstance(target, str) or not _TARGET.fullmatch(target):
            raise RegistryError(f"{self.kind} {entry_id!r}: the target must be written "
                                f"'module:attribute' (like 'exercises.roles:AttackerRole' or "
                                f"'.roles:AttackerRole'), found {target!r}")
        self._targets[entry_id] = target

    def __contains__(self, entry_id: object) -> bool:
        return entry_id in self._targets

    def __iter__(self) -> Iterator[str]:
        return iter(self._targets)

    def __len__(self) -> int:
        return len(self._targets)

    def target(self, entry_id: str) -> str:
        """The ``"module:attribute"`` text of an id."""
        self._check_known(entry_id)
        return self._targets[entry_id]

    def items(self) -> list[tuple[str, str]]:
        """(id, target) pairs in registration order."""
        return list(self._targets.items())

    def _check_known(self, entry_id: str) -> None:
        if entry_id not in self._targets:
            hint = difflib.get_close_matches(str(entry_id), self._targets, n=1, cutoff=0.5)
            tip = f" Did you mean {hint[0]!r}?" if hint else ""
            known = ", ".join(self._targets) or "none"
            raise RegistryError(f"unknown {self.kind} {entry_id!r}.{tip} Known {self.kind}s: "
                                f"{known}.")

    def load(self, entry_id: str) -> object:
        """Import and return the implementation of ``entry_id`` (once; then cached).

        Raises:
            RegistryError: unknown id (with a suggestion), or the module or attribute is missing,
                or importing the module raised (the original error is chained).
        """
        if entry_id in self._loaded:
            return self._loaded[entry_id]
        self._check_known(entry_id)
        target = self._targets[entry_id]
        module_name, _, attribute = target.partition(":")
        if module_name.startswith(".") and not self.package:
            raise RegistryError(f"{self.kind} {entry_id!r} -> {target!r}: a relative module "
                                f"needs the registry's package")
        try:
            module = importlib.import_module(module_name, self.package)
        except ModuleNotFoundError as error:
            raise RegistryError(f"{self.kind} {entry_id!r} -> {target!r}: "
                                f"{_not_found(module_name, self.package, error)}") from error
        except Exception as error:
            raise RegistryError(f"{self.kind} {entry_id!r} -> {target!r}: importing "
                                f"{module_name!r} raised {type(error).__name__}: {error}"
                                ) from error
        value: object = module
        for part in attribute.split("."):
            if not hasattr(value, part):
                names = [n for n in dir(value) if not n.startswith("_")]
                hint = difflib.get_close_matches(part, names, n=1)
                tip = f" Did you mean {hint[0]!r}?" if hint else ""
                raise RegistryError(f"{self.kind} {entry_id!r} -> {target!r}: "
                                    f"{module.__name__} has no {part!r}.{tip}")
            value = getattr(value, part)
        self._loaded[entry_id] = value
        return value


def _not_found(module_name: str, package: str | None, error: ModuleNotFoundError) -> str:
    """What a ``ModuleNotFoundError`` while importing ``module_name`` means, truthfully."""
    try:
        wanted = importlib.util.resolve_name(module_name, package)
    except (ImportError, ValueError):
        wanted = module_name
    missing = error.name or wanted
    if wanted != missing and not wanted.startswith(missing + "."):
        # the module exists, but something it imports does not
        return (f"importing {wanted!r} raised ModuleNotFoundError: {error}; that import, in "
                f"the team's code, names a module that is not installed here")
    if module_name.startswith("."):
        return (f"module {missing!r} not found: the leading dot means a module inside the "
                f"team's folder, and the team has no {module_name.lstrip('.')!r} (a "
                f"{module_name.lstrip('.').replace('.', '/')}.py next to team.toml); create "
                f"it or correct the name")
    return (f"module {missing!r} not found: {wanted!r} is neither an installed package nor a "
            f"module on the Python path (only the team folders of this checkout are). To "
            f"use code of your own, put it in the team's folder and write the target with a "
            f"leading dot ('.module:Class', inside the team)")
