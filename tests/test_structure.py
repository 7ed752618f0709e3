"""The package's structure rules (docs/design.md §1), checked on the source as text.

import-linter (``make lint``) checks the layer contracts between packages; this file checks
what it cannot see or does not count:

- no import cycle between modules, function-local imports included;
- no private name (``_x``) imported from another module;
- a function-local import only for an optional dependency, with a comment naming it
  (``# optional: torch``), and the named dependency really imported behind it;
- no library module outside ``ucpr_gym/cli/`` imports the command line;
- no source file over 400 lines, no package folder over 16 modules;
- docs/design.md §1 names every subpackage and every module a contract forbids.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "ucpr_gym"
MAX_LINES = 400
MAX_MODULES = 16
#: Dependencies outside the core install (``pyproject.toml`` extras): the only ones a function
#: may import lazily.
OPTIONAL = {
    "flax",  # comes with sbx (the ``jax`` extra)
    "imageio",
    "imageio_ffmpeg",
    "matplotlib",
    "moviepy",
    "numba",
    "optuna",
    "psycopg2",
    "jax",
    "ruckig",
    "sb3_contrib",
    "sbx",
    "sqlalchemy",  # comes with optuna (``ucpr tune --storage``)
    "stable_baselines3",
    "toppra",
    "tqdm",  # the train extra: progress bars of ``ucpr evaluate``
    "torch",
}
_OPTIONAL_COMMENT = re.compile(r"#\s*optional:\s*(\w+(?:\s*,\s*\w+)*)")


@dataclass(frozen=True)
class Import:
    source: str  # importing module
    target: str  # imported module (ucpr_gym.*) or top-level third-party name
    names: tuple[str, ...]  # names taken by ``from target import ...``
    line: int
    local: bool  # inside a function
    comment: str  # the optional dependency named on this line or the one above ("" if none)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(module: str, modules: dict[str, Path]) -> str:
    while module not in modules and "." in module:
        module = module.rsplit(".", 1)[0]
    return module


@cache
def _imports() -> tuple[Import, ...]:
    modules = _modules()
    out = []
    for name, path in modules.items():
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        tree = ast.parse(text)
        local = {
            id(node)
            for fn in ast.walk(tree)
            if isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef)
            for node in ast.walk(fn)
        }
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(tree):
            if not isinstance(node, ast.Import | ast.ImportFrom):
                continue
            # the comment stands on the import's own lines, or alone on the line above it
            own = " ".join(lines[node.lineno - 1 : node.end_lineno])
            above = lines[node.lineno - 2].strip() if node.lineno > 1 else ""
            found = _OPTIONAL_COMMENT.search(own) or (
                _OPTIONAL_COMMENT.match(above) if above.startswith("#") else None
            )
            comment = found.group(1).strip() if found else ""
            if isinstance(node, ast.Import):
                targets = [(alias.name, ()) for alias in node.names]
            else:
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                names = tuple(alias.name for alias in node.names)
                # ``from pkg import module``: the module is the target
                subs = [n for n in names if f"{base}.{n}" in modules]
                targets = [(f"{base}.{n}", ()) for n in subs]
                rest = tuple(n for n in names if n not in subs)
                if rest or not subs:
                    targets.append((base, rest))
            for target, names in targets:
                if target.split(".")[0] == "ucpr_gym":
                    target = _resolve(target, modules)
                else:
                    target = target.split(".")[0]
                out.append(Import(name, target, names, node.lineno, id(node) in local, comment))
    return tuple(out)


def _internal() -> list[Import]:
    return [i for i in _imports() if i.target.split(".")[0] == "ucpr_gym"]


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def _edges(imports) -> dict[str, set[str]]:
    edges: dict[str, set[str]] = {}
    for i in imports:
        if i.target != i.source:
            edges.setdefault(i.source, set()).add(i.target)
    return edges


def test_the_analysis_sees_imports():
    """A guard for the tests below: the parser finds the package's real imports."""
    imports = _imports()
    assert len(_modules()) > 100 and len(_internal()) > 300
    assert any(
        i.source == "ucpr_gym.sim.bullet" and i.target == "ucpr_gym.sim._pybullet" for i in imports
    )
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles_function_local_imports_included():
    assert _cycles(_edges(_internal())) == []


def test_no_private_name_imported_across_modules():
    hits = [
        f"{i.source}:{i.line} imports {name} from {i.target}"
        for i in _internal()
        for name in i.names
        if name.startswith("_") and not name.startswith("__")
    ]
    assert hits == []


def test_library_does_not_import_the_command_line():
    hits = [
        f"{i.source}:{i.line} imports {i.target}"
        for i in _internal()
        if i.target.startswith("ucpr_gym.cli") and not i.source.startswith("ucpr_gym.cli")
    ]
    assert hits == []


@cache
def _third_party_closure(module: str) -> frozenset[str]:
    """The third-party names ``module`` imports at module level, itself or through the package
    modules it imports at module level."""
    seen, todo, names = set(), [module], set()
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        for i in _imports():
            if i.source == m and not i.local:
                if i.target.split(".")[0] == "ucpr_gym":
                    todo.append(i.target)
                else:
                    names.add(i.target)
    return frozenset(names)


def test_function_local_imports_are_optional_dependencies_named_in_a_comment():
    bad = []
    for i in _imports():
        if not i.local:
            continue
        where = f"{i.source}:{i.line} ({i.target})"
        named = {n.strip() for n in i.comment.split(",") if n.strip()}
        if not named:
            bad.append(f"{where}: no '# optional: <dependency>' comment")
        elif not named <= OPTIONAL:
            bad.append(f"{where}: {sorted(named - OPTIONAL)} is not an optional dependency")
        elif i.target.split(".")[0] == "ucpr_gym":
            if not named & _third_party_closure(i.target):
                bad.append(f"{where}: does not import {sorted(named)}")
        elif i.target not in named:
            bad.append(f"{where}: imports {i.target}, the comment names {sorted(named)}")
    assert bad == []


def test_no_source_file_over_400_lines():
    long = {
        str(p.relative_to(ROOT)): n
        for p in _modules().values()
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert long == {}


@pytest.mark.parametrize(
    "folder",
    sorted({p.parent for p in _modules().values()}),
    ids=lambda p: str(p.relative_to(ROOT)),
)
def test_no_package_folder_over_16_modules(folder):
    assert len(list(folder.glob("*.py"))) <= MAX_MODULES


def _contracts() -> dict[str, dict]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    return {c["id"]: c for c in config["tool"]["importlinter"]["contracts"]}


def test_every_package_and_root_module_is_in_a_layer():
    """A new folder or root module cannot escape the layer contract by not being named in it."""
    named = {
        name.strip()
        for layer in _contracts()["layers"]["layers"]
        for name in re.split(r"[|:]", layer)
    }
    top = {p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__"}
    top |= {p.parent.name for p in PACKAGE.glob("*/__init__.py")}
    assert top == named


def test_layer_contracts_hold():
    """``lint-imports`` (also run by ``make lint``) on this checkout: every contract kept."""
    pytest.importorskip("importlinter")
    exe = Path(sys.executable).with_name("lint-imports")
    result = subprocess.run(
        [str(exe), "--no-cache", "--no-logo"], cwd=ROOT, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout[-3000:]


#: How docs/design.md §1 names a forbidden module of a contract (otherwise by its own name).
_DOC_NAMES = {"stable_baselines3": "SB3", "sb3_contrib": "SB3", "pybullet_data": "pybullet"}


def test_design_layers_section_names_every_subpackage_and_forbidden_module():
    """docs/design.md §1 describes the layers as they are: every second-level package
    (``training/sbx/`` ...) is named as ``<name>/`` and every module a forbidden contract keeps
    out of a layer is named too."""
    design = (ROOT / "docs" / "design.md").read_text(encoding="utf-8")
    layers = design.split("## 1. Layers", 1)[1].split("\n## 2.", 1)[0]
    subpackages = {p.parent for p in PACKAGE.glob("*/*/__init__.py")}
    missing = [
        str(p.relative_to(PACKAGE)) for p in sorted(subpackages) if f"{p.name}/" not in layers
    ]
    for contract in _contracts().values():
        for module in contract.get("forbidden_modules", []):
            if not re.search(rf"\b{re.escape(_DOC_NAMES.get(module, module))}\b", layers):
                missing.append(f"{module} (contract {contract['id']})")
    assert missing == []
