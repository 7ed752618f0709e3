"""The documentation site's generators (``make docs``, ``mkdocs.yml``).

- :mod:`docsgen.roles`: Sphinx roles of the docstrings (``:func:`~a.b.c```) as mkdocs-autorefs
  cross-references, which a strict build must resolve.
- :mod:`docsgen.env_pages`: one page per registered env id, from its class docstring and a
  constructed env (spaces, horizon, the per-entry observation table).
- :mod:`docsgen.api_pages`: the API reference, one page per package, ordered by layer.
- :mod:`docsgen.sweep_pages`: the leaderboard's sweeps page, from the space files and the
  studies' trials (``docs/results/sweeps/<study>.csv``).
- ``docsgen/gen_files.py``: the mkdocs-gen-files script that writes those pages at build time;
  ``docsgen/griffe_roles.py``: the griffe extension that rewrites the roles for mkdocstrings.

Nothing here is part of the library: it needs the ``docs`` extra only to build the site.
"""
