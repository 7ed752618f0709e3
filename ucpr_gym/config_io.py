"""YAML loading shared by every config reader: a hardened safe loader, errors name the file.

Config files (robot, path and agent YAML) are read with a ``yaml.SafeLoader`` subclass that
refuses what a config never needs and an attacker could use:

- files larger than :data:`MAX_CONFIG_BYTES` (also guards against ``/dev/zero``-like inputs);
- aliases (``*name``): no alias bomb ("billion laughs") can expand, and nothing is shared;
- nesting deeper than :data:`MAX_DEPTH` collections (no ``RecursionError``);
- duplicate mapping keys (the error names the key and both lines);
- numbers whose magnitude is outside :data:`NUMBER_MAGNITUDE` (0 is always allowed;
  ``.inf``/``.nan`` are passed on for the readers to reject by key), integers with more than
  :data:`MAX_INT_DIGITS` digits.

Exponent-only floats such as ``1e7`` or ``-2E-3`` (YAML 1.2) are numbers, not strings as in
PyYAML's YAML 1.1 default. Error messages show values through :func:`short_repr` and never
exceed :data:`MAX_MESSAGE_CHARS` characters.
"""

from __future__ import annotations

import math
import re
import reprlib
from pathlib import Path
from typing import Any

import yaml
from yaml.composer import ComposerError
from yaml.constructor import ConstructorError
from yaml.events import AliasEvent

__all__ = [
    "CONFIG_DIR",
    "MAX_CONFIG_BYTES",
    "MAX_DEPTH",
    "MAX_INT_DIGITS",
    "MAX_MESSAGE_CHARS",
    "NUMBER_MAGNITUDE",
    "ConfigError",
    "check_magnitude",
    "config_path",
    "dump_yaml",
    "load_yaml",
    "parse_yaml",
    "short_repr",
    "truncate",
]

MAX_CONFIG_BYTES = 256 * 1024  # the shipped configs are ~2 kB; PyYAML parses ~50 kB/s at worst
MAX_DEPTH = 32  # nested mappings/sequences; the shipped configs use 3
MAX_INT_DIGITS = 18
NUMBER_MAGNITUDE = (1e-12, 1e12)  # |x| of every non-zero number in a config file
MAX_MESSAGE_CHARS = 300
_REPR_CHARS = 80

_repr = reprlib.Repr()
_repr.maxlevel = 3
_repr.maxlist = _repr.maxtuple = _repr.maxset = _repr.maxdict = 6
_repr.maxstring = _repr.maxother = _REPR_CHARS
_repr.maxlong = 40


def truncate(text: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """``text`` cut to at most ``limit`` characters, ending in "…" if it was cut."""
    return text if len(text) <= limit else text[: limit - 1] + "…"


def short_repr(value: Any, limit: int = _REPR_CHARS) -> str:
    """A bounded ``repr`` for error messages: nested and long values are elided with "…".

    Cost is bounded too (``reprlib``): a list of a million items is not formatted in full.
    """
    try:
        text = _repr.repr(value)
    except Exception:  # e.g. an int too long to convert to str
        text = f"<{type(value).__name__} too large to show>"
    return truncate(text, limit)


class ConfigError(ValueError):
    """A configuration file or value is invalid; the message names the file, key and value.

    The message is cut to :data:`MAX_MESSAGE_CHARS` characters.
    """

    def __init__(self, message: object = "") -> None:
        super().__init__(truncate(str(message)))


def _magnitude_problem(value: float) -> str | None:
    lo, hi = NUMBER_MAGNITUDE
    if math.isfinite(value) and value != 0 and not lo <= abs(value) <= hi:
        return f"{value:g} is outside the supported magnitude range [{lo:g}, {hi:g}] (or 0)"
    return None


def check_magnitude(value: float, where: str) -> float:
    """``value`` if it is 0, non-finite, or of magnitude in NUMBER_MAGNITUDE; else ConfigError.

    Non-finite values pass so that the caller's own check can name the key.
    """
    problem = _magnitude_problem(value)
    if problem:
        raise ConfigError(f"{where}: {problem}")
    return value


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


# YAML 1.2 floats with an exponent but no dot ("1e7", "-2E-3"), strings in YAML 1.1.
_EXP_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class _ConfigLoader(yaml.SafeLoader):
    """SafeLoader without aliases, deep nesting, duplicate keys or out-of-range numbers."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):  # type: ignore[no-untyped-def]
        if self.check_event(AliasEvent):
            event = self.peek_event()
            raise ComposerError(
                None,
                None,
                f"aliases are not allowed in config files (found *{truncate(event.anchor, 40)})",
                event.start_mark,
            )
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise ComposerError(
                    None,
                    None,
                    f"nested deeper than {MAX_DEPTH} levels",
                    self.peek_event().start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):  # type: ignore[no-untyped-def]
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
            seen: dict[Any, int] = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    continue  # unhashable: the base class reports it
                if key in seen:
                    raise ConstructorError(
                        None,
                        None,
                        f"duplicate key {short_repr(key, 40)} (first at line {seen[key] + 1})",
                        key_node.start_mark,
                    )
                seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node):  # type: ignore[no-untyped-def]
        digits = sum(c.isdigit() for c in str(node.value))
        if digits > MAX_INT_DIGITS:
            raise ConstructorError(
                None, None, f"integer with {digits} digits is too large", node.start_mark
            )
        value = super().construct_yaml_int(node)
        self._check_number(value, node)
        return value

    def construct_yaml_float(self, node):  # type: ignore[no-untyped-def]
        value = super().construct_yaml_float(node)
        self._check_number(value, node)
        return value

    @staticmethod
    def _check_number(value: float, node: yaml.Node) -> None:
        problem = _magnitude_problem(float(value))
        if problem:
            raise ConstructorError(None, None, problem, node.start_mark)


_ConfigLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXP_FLOAT, list("-+0123456789."))
_ConfigLoader.add_constructor("tag:yaml.org,2002:int", _ConfigLoader.construct_yaml_int)
_ConfigLoader.add_constructor("tag:yaml.org,2002:float", _ConfigLoader.construct_yaml_float)


def _read_text(path: Path) -> str:
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_CONFIG_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_CONFIG_BYTES} bytes; not a config file")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None


def parse_yaml(text: str, where: str) -> Any:
    """Parse YAML ``text`` with the hardened safe loader (module docstring).

    Raises:
        ConfigError: invalid YAML; the message starts with ``where`` and gives the line and
            column.
    """
    try:
        return yaml.load(text, Loader=_ConfigLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{where}: invalid YAML{at}: {problem}") from None
    except RecursionError:  # defensive: compose_node bounds the depth
        raise ConfigError(f"{where}: invalid YAML: nested too deeply") from None


def load_yaml(path: str | Path) -> Any:
    """Read a config YAML file with the hardened safe loader (module docstring).

    Raises:
        ConfigError: missing, unreadable, oversized or invalid file; the message names the file
            and, for YAML errors, the line and column.
    """
    path = Path(path)
    return parse_yaml(_read_text(path), str(path))


class _NoAliasDumper(yaml.SafeDumper):
    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump_yaml(data: Any, sort_keys: bool = False, **options: Any) -> str:
    """``yaml.safe_dump`` without anchors or aliases (a value used twice is written twice), so
    that :func:`load_yaml`, which refuses aliases, reads back every file the package writes.
    ``options`` are ``yaml.dump``'s (e.g. ``default_flow_style``, ``allow_unicode``,
    ``width``)."""
    return yaml.dump(data, Dumper=_NoAliasDumper, sort_keys=sort_keys, **options)
