"""Pretrained agents shipped with the package: ``pretrained:<name>`` wherever a run folder goes.

Each agent is a folder ``ucpr_gym/pretrained/<name>/`` (package data) holding its actor file
(``actor.json`` + ``actor.npz``: weights, activation, observation normalisation and spaces,
no code; :mod:`~ucpr_gym.training.sb3.numpy_actor`), which ``ucpr evaluate`` runs in numpy, and
what a run folder of ``ucpr train`` holds to train on — ``model.zip`` (loaded without
unpickling, for ``ucpr train --resume``), ``vecnormalize.npz`` (when the run normalised
observations) and ``config.yml`` — plus ``MODEL_CARD.md``: the training command, seeds, wall
time and metrics with confidence intervals. ``scripts/export_actors.py`` rewrites the actor
files from the model.zip. ``<name>`` is an env id, optionally with
a suffix (``UCPR-v0``, ``UCPR-v0-demo``); ``pretrained:<env id>`` is the best agent for that env.

    ucpr pretrained                      # list them with their card's headline
    ucpr evaluate --env UCPR-v0 --model pretrained:UCPR-v0 --baselines all --out runs/eval

A card starts with its Hugging Face front matter
(:mod:`~ucpr_gym.evaluation.card_front_matter`), then the line ``# <name>: <headline>``. Its
metrics table (section ``## Metrics``)
has the columns ``| metric | value | 95 % CI |``, each value a number and each CI
``[low, high]`` around it (see :func:`card_metrics`).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from ucpr_gym.config_io import ConfigError, load_yaml
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.card_front_matter import (
    front_matter,
    split_front_matter,
    with_front_matter,
)

__all__ = [
    "MODEL_FILES",
    "PREFIX",
    "PRETRAINED_DIR",
    "card_headline",
    "card_with_front_matter",
    "card_metrics",
    "is_pretrained",
    "list_pretrained",
    "model_card",
    "pretrained_dir",
    "pretrained_listing",
    "resolve_model_path",
    "run_files",
]

PREFIX = "pretrained:"
#: The package-data folder holding one sub-folder per shipped agent.
PRETRAINED_DIR = Path(__file__).resolve().parents[1] / "pretrained"
#: Files every shipped agent has (``vecnormalize.npz`` too when its config normalises).
MODEL_FILES = ("actor.json", "actor.npz", "model.zip", "config.yml", "MODEL_CARD.md")
CARD = "MODEL_CARD.md"
_NUMBER = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"
_METRIC_ROW = re.compile(
    rf"^\|\s*(?P<metric>[^|]+?)\s*\|\s*(?P<value>{_NUMBER})\s*"
    rf"\|\s*\[\s*(?P<low>{_NUMBER})\s*,\s*(?P<high>{_NUMBER})\s*\]\s*\|\s*$"
)


def list_pretrained(root: Path | None = None) -> list[str]:
    """Names of the shipped agents (folders with every one of :data:`MODEL_FILES`), sorted."""
    root = PRETRAINED_DIR if root is None else Path(root)
    if not root.is_dir():
        return []
    return sorted(
        d.name for d in root.iterdir() if d.is_dir() and all((d / f).is_file() for f in MODEL_FILES)
    )


def is_pretrained(spec: str | Path) -> bool:
    """Whether ``spec`` (a ``--model``/``--resume`` argument) names a shipped agent."""
    return str(spec).startswith(PREFIX)


def pretrained_dir(name: str, root: Path | None = None) -> Path:
    """The folder of the shipped agent ``name`` (without the ``pretrained:`` prefix).

    Raises:
        CliError: no such agent; the message lists the available names.
    """
    names = list_pretrained(root)
    if name not in names:
        available = ", ".join(f"{PREFIX}{n}" for n in names) or "none shipped"
        raise CliError(f"unknown pretrained agent {PREFIX}{name!s}; available: {available}")
    return (PRETRAINED_DIR if root is None else Path(root)) / name


def resolve_model_path(spec: str | Path, root: Path | None = None) -> Path:
    """``pretrained:<name>`` → that agent's folder; any other path is returned unchanged."""
    if is_pretrained(spec):
        return pretrained_dir(str(spec)[len(PREFIX) :], root)
    return Path(spec)


def model_card(name: str, root: Path | None = None) -> str:
    """The text of the agent's ``MODEL_CARD.md``."""
    return (pretrained_dir(name, root) / CARD).read_text(encoding="utf-8")


def card_with_front_matter(name: str, root: Path | None = None) -> str:
    """The card of ``name`` with the front matter of its own metrics table and ``config.yml``
    (``env``, ``algo``): what the shipped card must be."""
    config = load_yaml(pretrained_dir(name, root) / "config.yml")
    card = model_card(name, root)
    header = front_matter(card_metrics(card), config["env"], config["algo"])
    return with_front_matter(card, header)


def card_headline(card: str) -> str:
    """The headline of a card: the first line ``# <name>: <headline>`` of its body (after the
    front matter) without the name."""
    body = split_front_matter(card)[1]
    first = body.strip().splitlines()[0] if body.strip() else ""
    title = first.lstrip("#").strip()
    return title.split(":", 1)[1].strip() if ":" in title else title


def card_metrics(card: str) -> dict[str, tuple[float, float, float]]:
    """The ``## Metrics`` table of a card: metric → (value, CI low, CI high).

    Raises:
        ValueError: no such section, a row that is not ``| metric | value | [low, high] |``,
            or a CI that does not contain its value.
    """
    lines = card.splitlines()
    try:
        start = next(k for k, line in enumerate(lines) if line.strip() == "## Metrics")
    except StopIteration:
        raise ValueError("model card: no '## Metrics' section") from None
    rows = []
    for line in lines[start + 1 :]:
        if line.startswith("## "):
            break
        if line.startswith("|"):
            rows.append(line)
    header = [c.strip() for c in rows[0].strip("|").split("|")] if rows else []
    if len(rows) < 3 or header != ["metric", "value", "95 % CI"]:
        raise ValueError("model card: the metrics table needs the header metric, value, 95 % CI")
    metrics = {}
    for line in rows[2:]:
        match = _METRIC_ROW.match(line.strip())
        if match is None:
            raise ValueError(f"model card: metrics row {line.strip()!r} is not 'm | x | [lo, hi]'")
        value, low, high = (float(match[k]) for k in ("value", "low", "high"))
        if not low <= value <= high:
            name = match["metric"]
            raise ValueError(f"model card: {name}: {value} outside its CI [{low}, {high}]")
        metrics[match["metric"]] = (value, low, high)
    return metrics


def pretrained_listing(root: Path | None = None) -> str:
    """One line per shipped agent: ``pretrained:<name>  <headline>``."""
    names = list_pretrained(root)
    if not names:
        return "no pretrained agents shipped"
    width = max(len(PREFIX + n) for n in names)
    return "\n".join(f"{PREFIX + n:<{width}}  {card_headline(model_card(n, root))}" for n in names)


def run_files(path: Path) -> tuple[Path, Path, dict[str, Any]]:
    """The model.zip, its folder (normalisation statistics) and its config.yml.

    ``path``: a run folder, a model.zip or ``pretrained:<name>`` (a shipped agent's folder).
    """
    path = resolve_model_path(path)
    model = path / "model.zip" if path.is_dir() else path
    if not model.is_file():
        raise CliError(f"--model: no model at {model}")
    cfg_file = model.parent / "config.yml"
    try:
        cfg = read_run_config(cfg_file)
    except ConfigError as err:
        raise CliError(f"--model: not a run's config.yml: {err}") from None
    return model, model.parent, cfg


def read_run_config(cfg_file: Path) -> dict[str, Any]:
    """A run folder's ``config.yml``, read with the hardened loader
    (:func:`ucpr_gym.config_io.load_yaml`: no aliases, bounded size and depth); ``{}`` when
    the file is absent or holds no mapping.

    Raises:
        ConfigError: the file is unreadable, oversized or not such YAML (names the file).
    """
    if not Path(cfg_file).is_file():
        return {}
    cfg = load_yaml(cfg_file)
    return cfg if isinstance(cfg, dict) else {}
