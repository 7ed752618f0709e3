"""A griffe extension (``mkdocs.yml``: ``extensions: [docsgen/griffe_roles.py]``): the Sphinx
roles of every docstring of a loaded package become mkdocs-autorefs cross-references
(:func:`docsgen.roles.rewrite_roles`), resolved in the scope of the docstring's object."""

from __future__ import annotations

import sys
from pathlib import Path

import griffe

# mkdocstrings loads this file by path: make ``docsgen`` importable from the checkout.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from docsgen.roles import rewrite_roles  # noqa: E402

__all__ = ["SphinxRoles"]


def _objects(obj: griffe.Object):
    """``obj`` and every object defined under it (aliases are documented where they point)."""
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _objects(member)


class SphinxRoles(griffe.Extension):
    """Rewrites the roles once the whole package is loaded, so names imported from other
    modules resolve to the module that defines them."""

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        for obj in _objects(pkg):
            if obj.docstring is None:
                continue
            module = obj.module
            package = module.path if module.is_init_module else module.parent.path

            def resolve(name: str, scope: griffe.Object = obj) -> str | None:
                try:
                    return scope.resolve(name)
                except griffe.NameResolutionError:
                    return None

            obj.docstring.value = rewrite_roles(obj.docstring.value, package, resolve)
