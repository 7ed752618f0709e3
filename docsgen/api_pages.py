"""The API reference: one page per package of ``ucpr_gym``, ordered by layer.

The layers are the import-linter contract of ``pyproject.toml`` (docs/design.md §1), lowest
first: the root modules, ``laws``, ``model``, ``planning``, ``control``, the three siblings
``masts | sim | batched``, ``envs`` and so on up to ``cli``. A package's page documents its own
modules (``::: module`` blocks for mkdocstrings); its subpackages have pages of their own.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

__all__ = ["ApiPage", "api_pages", "layers"]

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "ucpr_gym"


@dataclass(frozen=True)
class ApiPage:
    """One reference page: its path under docs/, its layer and the modules it documents."""

    path: str  # e.g. "reference/planning/paths.md"
    layer: str  # e.g. "planning"
    package: str  # dotted package, e.g. "ucpr_gym.planning.paths"
    modules: tuple[str, ...]  # dotted modules, the package's own ``__init__`` first

    def markdown(self) -> str:
        """The page: a title and one mkdocstrings block per module (of a subpackage's
        ``__init__`` its docstring only: what it re-exports is documented where it is defined)."""
        blocks = [f"# `{self.package}`\n"]
        for module in self.modules:
            if module == self.package:
                # a subpackage's __init__ re-exports objects its modules document below
                members = "" if self.package == PACKAGE else "      members: false\n"
                blocks.append(
                    f"::: {module}\n    options:\n      show_root_heading: false\n{members}"
                )
            else:
                blocks.append(f"::: {module}\n")
        return "\n".join(blocks)


def layers(pyproject: Path = ROOT / "pyproject.toml") -> list[list[str]]:
    """The layer contract's layers, lowest first, each a list of its top-level names."""
    config = tomllib.loads(pyproject.read_text(encoding="utf-8"))
    (contract,) = [c for c in config["tool"]["importlinter"]["contracts"] if c["id"] == "layers"]
    return [re.split(r"\s*[|:]\s*", layer.strip()) for layer in reversed(contract["layers"])]


def _modules(folder: Path, dotted: str) -> tuple[str, ...]:
    own = [f"{dotted}.{p.stem}" for p in sorted(folder.glob("*.py")) if p.stem != "__init__"]
    return (dotted, *own)


def api_pages(root: Path = ROOT) -> list[ApiPage]:
    """Every reference page, in the order of the layers (a package before its subpackages).

    The root modules (``params``, ``settings``, ...) share the first page with the package's
    ``__init__`` (the env registration).
    """
    base = root / PACKAGE
    (root_layer, *upper) = layers(root / "pyproject.toml")
    pages = [
        ApiPage(
            "reference/index.md",
            "root",
            PACKAGE,
            (PACKAGE, *(f"{PACKAGE}.{name}" for name in root_layer)),
        )
    ]
    for layer in upper:
        for name in layer:
            top = base / name
            for init in sorted(top.rglob("__init__.py")):
                folder = init.parent
                rel = folder.relative_to(base)
                dotted = ".".join((PACKAGE, *rel.parts))
                path = f"reference/{rel.as_posix()}.md"
                pages.append(ApiPage(path, name, dotted, _modules(folder, dotted)))
    return pages
