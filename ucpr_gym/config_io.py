"""YAML loading shared by every config reader: safe_load only, errors name the file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

__all__ = ["CONFIG_DIR", "ConfigError", "config_path", "load_yaml"]


class ConfigError(ValueError):
    """A configuration file or value is invalid; the message names the file, key and value."""


def _find_config_dir() -> Path:
    here = Path(__file__).resolve().parent
    # Source checkout / editable install: <repo>/configs next to the package.
    repo = here.parent / "configs"
    if (repo / "robot" / "paper.yaml").is_file():
        return repo
    # Regular install: the configs are packaged as ucpr_gym/configs.
    return here / "configs"


CONFIG_DIR = _find_config_dir()


def config_path(relative: str) -> Path:
    """Path of a shipped config file, e.g. ``config_path("robot/paper.yaml")``."""
    return CONFIG_DIR / relative


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file with ``yaml.safe_load``; missing or broken files raise ConfigError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{path}: invalid YAML{where}: {problem}") from None
