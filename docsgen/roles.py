"""Sphinx roles in docstrings as mkdocs-autorefs cross-references.

The docstrings cross-reference with Sphinx roles: ``:func:`~ucpr_gym.laws.cable.tension```
(shown as ``tension``), ``:class:`Reference``` (a name of the docstring's scope) or
``:mod:`.tracking``` (relative to the docstring's package, as in a relative import).
Markdown has no roles, so :func:`rewrite_roles` turns each into
``[`tension`][ucpr_gym.laws.cable.tension]``, which mkdocs-autorefs links to the object's API
entry; a strict build fails on a target that no page documents. A role whose target lies
outside :data:`PACKAGES` (``numpy.clip``) or is private (a ``_name`` in its path: the site
documents the public API) stays code.
"""

from __future__ import annotations

import re
from collections.abc import Callable

__all__ = ["PACKAGES", "ROLE", "rewrite_roles"]

#: Top-level packages whose objects the site documents (cross-references to them must resolve).
PACKAGES = ("ucpr_gym",)

#: A Sphinx role: its kind, the ``~`` that shows the last name only, the target (or
#: ``title <target>``).
ROLE = re.compile(r":(?:py:)?(func|class|meth|mod|data|attr|exc|obj|const):`(~?)([^`]+)`")
_TITLED = re.compile(r"^(.*?)\s*<([^<>]+)>$")


def _relative(target: str, package: str) -> str:
    """``.x`` / ``..x`` relative to the dotted ``package``, as a relative import reads it."""
    dots = len(target) - len(target.lstrip("."))
    base = package.split(".")
    if dots > 1:
        base = base[: len(base) - (dots - 1)]
    return ".".join([*base, target[dots:]])


def _private(path: str) -> bool:
    return any(part.startswith("_") and not part.startswith("__") for part in path.split("."))


def rewrite_roles(text: str, package: str, resolve: Callable[[str], str | None]) -> str:
    """``text`` with every Sphinx role replaced by a Markdown cross-reference or code.

    ``package`` is the dotted package of the docstring's module (the module itself for a
    package's ``__init__``), for ``.relative`` targets;
    ``resolve(name)`` maps a name of the docstring's scope to its full dotted path, or None
    when the scope does not know it. A target that neither starts with one of
    :data:`PACKAGES` nor resolves into one is written as code: ``numpy.clip`` is documented
    elsewhere, and the site links nothing outside itself; so is a private target.
    """

    def replace(match: re.Match[str]) -> str:
        _, short, target = match.groups()
        titled = _TITLED.match(target.strip())
        target = titled.group(2) if titled else target.strip()
        shown = target.lstrip(".").rsplit(".", 1)[-1] if short else target.lstrip(".")
        shown = titled.group(1) if titled else shown
        if target.startswith("."):
            path: str | None = _relative(target, package)
        elif target.split(".", 1)[0] in PACKAGES:
            path = target
        else:
            head, _, rest = target.partition(".")
            found = resolve(head)
            path = f"{found}.{rest}" if found and rest else found
        if path is None or path.split(".", 1)[0] not in PACKAGES or _private(path):
            return f"`{shown}`"
        return f"[`{shown}`][{path}]"

    return ROLE.sub(replace, text)
