"""The repository stands on its own: references resolve inside it, pins and versions agree."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import yaml

import ucpr_gym

ROOT = Path(__file__).resolve().parents[1]
_SKIP_DIRS = {".git", ".venv", "runs", ".pytest_cache", ".ruff_cache", "build", "dist"}
_SUFFIXES = {".py", ".md", ".yaml", ".yml", ".toml", ".cff"}
#: Citations of documents that are not in the repository.
_EXTERNAL = re.compile(
    r"DESIGN(\.md|\s*§)|checklist\.md|\bthe issue\b|\bissue'?s\b|\bissue \d+|/work/"
)
_DOC_REF = re.compile(r"docs/([\w.-]+\.md)(?:\s*§\s*(\d+))?")


def _text_files() -> list[Path]:
    files = [ROOT / "Makefile", ROOT / ".ci" / "run"]
    for path in ROOT.rglob("*"):
        rel = path.relative_to(ROOT)
        if path.suffix in _SUFFIXES and not _SKIP_DIRS & set(rel.parts) and path.is_file():
            files.append(path)
    return [f for f in files if f.resolve() != Path(__file__).resolve()]


def test_no_citation_of_documents_outside_the_repository():
    hits = [
        f"{f.relative_to(ROOT)}:{n}: {line.strip()}"
        for f in _text_files()
        for n, line in enumerate(f.read_text(encoding="utf-8").splitlines(), 1)
        if _EXTERNAL.search(line)
    ]
    assert hits == []


def test_docs_references_resolve():
    missing = []
    for f in _text_files():
        for name, section in _DOC_REF.findall(f.read_text(encoding="utf-8")):
            doc = ROOT / "docs" / name
            if not doc.is_file():
                missing.append(f"{f.relative_to(ROOT)} cites missing docs/{name}")
            elif section and not re.search(
                rf"^## {section}\.", doc.read_text(encoding="utf-8"), re.MULTILINE
            ):
                missing.append(f"{f.relative_to(ROOT)} cites missing docs/{name} §{section}")
    assert missing == []


def test_versions_and_license_agree():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert project["version"] == ucpr_gym.__version__ == str(citation["version"])
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert f"## [{project['version']}]" in changelog and "## [Unreleased]" in changelog
    assert project["license"] == {"text": "MIT"} and citation["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("MIT License")
    assert "License: MIT" in (ROOT / "README.md").read_text(encoding="utf-8")


def test_ruff_is_pinned_once_for_lint_and_dev():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    dev = [r for r in project["optional-dependencies"]["dev"] if r.startswith("ruff")]
    make = re.search(r"^RUFF_SPEC \?= (\S+)$", (ROOT / "Makefile").read_text(), re.MULTILINE)
    assert make is not None and dev == [make.group(1)]
    assert re.fullmatch(r"ruff==\d+\.\d+\.\d+", make.group(1))


def test_import_linter_is_pinned_once_for_lint_and_dev():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    dev = [r for r in project["optional-dependencies"]["dev"] if r.startswith("import-linter")]
    make = re.search(r"^IMPORT_LINTER_SPEC \?= (\S+)$", (ROOT / "Makefile").read_text(), re.M)
    assert make is not None and dev == [make.group(1)]
    assert re.fullmatch(r"import-linter==\d+\.\d+(\.\d+)?", make.group(1))


def test_database_urls_given_to_other_tools_name_their_driver():
    """SQLAlchemy 2.1 maps a bare ``postgresql://`` to psycopg 3, which the tune extra does not
    install: a URL the docs hand to another tool (optuna-dashboard, optuna's CLI) names it."""
    tools = re.compile(r"^\s*(optuna-dashboard|optuna)\s.*?\b(postgresql(\+\w+)?)://", re.M)
    bare = [
        f"{f.relative_to(ROOT)}: {m.group(0).strip()}"
        for f in _text_files()
        if f.suffix == ".md"
        for m in tools.finditer(f.read_text(encoding="utf-8"))
        if m.group(3) is None
    ]
    assert bare == []
    assert any(tools.search(f.read_text(encoding="utf-8")) for f in _text_files())
