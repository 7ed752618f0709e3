"""Hostile config YAML: alias bombs, deep nesting, duplicate keys, absurd numbers, huge files.

Each fails fast with one bounded ConfigError line (and, through `ucpr plan`, exit 2 and no
output); ordinary files load exactly as before."""

from __future__ import annotations

import time

import numpy as np
import pytest
import yaml

from ucpr_gym.cli import main
from ucpr_gym.config_io import (
    CONFIG_DIR,
    MAX_CONFIG_BYTES,
    MAX_DEPTH,
    MAX_MESSAGE_CHARS,
    ConfigError,
    load_yaml,
    short_repr,
)
from ucpr_gym.params import default_robot, load_robot, robot_from_dict
from ucpr_gym.planning.paths.segments import load_path

BOMB = "\n".join(
    [
        "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]",
        *(f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 9)}]" for k in range(1, 9)),
    ]
)
PATH = """name: {name}
start_m: {start}
segments: {segments}
"""
GOOD_SEGMENTS = "[{type: line, to_m: [0.1, 0.0, 0.3], duration_s: 10.0}]"


def _path_yaml(tmp_path, name="t", start="[0.0, 0.0, 0.3]", segments=GOOD_SEGMENTS, extra=""):
    f = tmp_path / "path.yaml"
    f.write_text(extra + PATH.format(name=name, start=start, segments=segments))
    return f


def _refused(path, match: str, loader=load_path) -> str:
    t0 = time.process_time()
    with pytest.raises(ConfigError, match=match) as exc:
        loader(path)
    assert time.process_time() - t0 < 2.0  # fails fast
    msg = str(exc.value)
    assert "\n" not in msg and len(msg) <= MAX_MESSAGE_CHARS
    assert str(path) in msg
    return msg


@pytest.mark.parametrize("where", ["segments", "name", "start"])
def test_alias_bomb_is_refused_fast_under_any_key(tmp_path, where):
    f = _path_yaml(tmp_path, **{where: "*a8"}, extra=BOMB + "\n")
    # the anchors sit in unknown top-level keys: the alias is refused before the keys are seen
    _refused(f, "aliases are not allowed")


def test_any_alias_is_refused_with_its_line(tmp_path):
    f = tmp_path / "a.yaml"
    f.write_text("x: &p [0.0, 0.0, 0.3]\nstart_m: *p\n")
    assert "line 2" in _refused(f, "aliases are not allowed", load_yaml)


def test_deep_nesting_is_refused_without_recursion_error(tmp_path):
    f = _path_yaml(tmp_path, start="[" * 100_000 + "]" * 100_000)
    _refused(f, f"nested deeper than {MAX_DEPTH} levels")
    ok = tmp_path / "ok.yaml"
    ok.write_text("x: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1) + "\n")
    assert load_yaml(ok) is not None


def test_duplicate_keys_name_the_key_and_both_lines(tmp_path):
    f = tmp_path / "dup.yaml"
    f.write_text("name: a\nstart_m: [0, 0, 0.3]\nname: b\n")
    msg = _refused(f, "duplicate key 'name'", load_yaml)
    assert "line 3" in msg and "first at line 1" in msg
    nested = tmp_path / "nested.yaml"
    nested.write_text("mass:\n  mast_mass_kg: 20.0\n  mast_mass_kg: 21.0\n")
    assert "line 3" in _refused(nested, "duplicate key 'mast_mass_kg'", load_yaml)


@pytest.mark.parametrize(
    ("coordinate", "match"),
    [
        ("1" + "0" * 339, "integer with 340 digits is too large"),
        ("1.0e+300", "outside the supported magnitude range"),
        ("-1.0e-300", "outside the supported magnitude range"),
        ("1e13", "outside the supported magnitude range"),
    ],
)
def test_absurd_coordinates_are_one_line(tmp_path, coordinate, match):
    _refused(_path_yaml(tmp_path, start=f"[{coordinate}, 0.0, 0.3]"), match)


@pytest.mark.parametrize("duration", ["1.0e-300", "1.0e+300"])
def test_absurd_durations_are_one_line(tmp_path, duration):
    seg = f"[{{type: line, to_m: [0.1, 0.0, 0.3], duration_s: {duration}}}]"
    _refused(_path_yaml(tmp_path, segments=seg), "outside the supported magnitude range")


def test_huge_integer_mass_is_one_line(tmp_path):
    text = (CONFIG_DIR / "robot" / "paper.yaml").read_text()
    f = tmp_path / "robot.yaml"
    f.write_text(text.replace("end_effector_mass_kg: 3.0", "end_effector_mass_kg: " + "9" * 400))
    _refused(f, "integer with 400 digits", load_robot)
    raw = load_yaml(CONFIG_DIR / "robot" / "paper.yaml")
    raw["mass"]["end_effector_mass_kg"] = 10**400  # the same through a dict: no OverflowError
    with pytest.raises(ConfigError, match="mass.end_effector_mass_kg: .* is too large"):
        robot_from_dict(raw)
    with pytest.raises(ConfigError, match="geometry.base_radius_m: 1e-300 is outside"):
        default_robot().replace(base_radius_m=1e-300)


def test_exponent_floats_are_numbers(tmp_path):
    f = tmp_path / "n.yaml"
    f.write_text("a: 1e7\nb: -2E-3\nc: +5e+2\nd: 1.0e+6\ne: lin_1e-4\nf: 1e\ng: '1e7'\n")
    assert load_yaml(f) == {"a": 1e7, "b": -2e-3, "c": 500.0, "d": 1e6, "e": "lin_1e-4"} | {
        "f": "1e",
        "g": "1e7",
    }
    seg = "[{type: line, to_m: [1e-1, 0, 3e-1], duration_s: 1e1}]"
    path = load_path(_path_yaml(tmp_path, segments=seg))
    assert path.duration_s == 10.0 and path.segments[0].end_m == (0.1, 0.0, 0.3)


def test_shipped_configs_load_as_with_safe_load():
    files = sorted(CONFIG_DIR.rglob("*.yaml"))
    assert len(files) >= 3
    for f in files:
        assert load_yaml(f) == yaml.safe_load(f.read_text()), f


def test_oversized_and_binary_files_are_refused(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("x: '" + "a" * MAX_CONFIG_BYTES + "'\n")
    _refused(big, f"larger than {MAX_CONFIG_BYTES} bytes", load_yaml)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"name: \xff\xfe\n")
    _refused(binary, "not UTF-8", load_yaml)
    _refused("/dev/zero", "larger than", load_yaml)


def test_short_repr_is_bounded_in_size_and_time():
    huge = [list(range(1000))] * 1000
    t0 = time.process_time()
    text = short_repr(huge)
    assert time.process_time() - t0 < 0.05
    assert len(text) <= 80 and text.endswith(("]", "…"))
    assert len(short_repr("x" * 10**6)) <= 80
    assert short_repr(10**5000).startswith("<int") or len(short_repr(10**5000)) <= 80
    assert short_repr([1.5, "a"]) == "[1.5, 'a']"


def test_config_error_messages_are_capped():
    assert len(str(ConfigError("x" * 10**6))) == MAX_MESSAGE_CHARS


def test_long_values_in_errors_are_truncated(tmp_path):
    long_name = "[" + ", ".join(["1"] * 5_000) + "]"
    msg = _refused(_path_yaml(tmp_path, name=long_name), "name: expected a string")
    assert "…" in msg


@pytest.mark.parametrize(
    "case",
    ["bomb", "deep", "bigint", "tiny", "huge", "dup", "million_s"],
)
def test_plan_cli_one_line_exit_2_no_output(tmp_path, capsys, case):
    seg = "[{{type: line, to_m: [0.1, 0.0, 0.3], duration_s: {}}}]"
    kwargs = {
        "bomb": {"segments": "*a8", "extra": BOMB + "\n"},
        "deep": {"start": "[" * 100_000 + "]" * 100_000},
        "bigint": {"start": "[" + "1" * 340 + ", 0, 0.3]"},
        "tiny": {"segments": seg.format("1.0e-300")},
        "huge": {"segments": seg.format("1.0e+300")},
        "dup": {"extra": "name: x\n"},
        "million_s": {"segments": seg.format("1.0e+6")},  # 1e8 samples: the sample bound
    }[case]
    f = _path_yaml(tmp_path, **kwargs)
    out = tmp_path / "out.csv"
    t0 = time.process_time()
    code = main(["plan", "--method", "quintic", "--path", str(f), "--out", str(out)])
    assert time.process_time() - t0 < 5.0
    err = capsys.readouterr().err.strip()
    assert code == 2 and err and "\n" not in err and "Traceback" not in err, err
    assert len(err) <= MAX_MESSAGE_CHARS + 40
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["path.yaml"]
    if case == "million_s":
        assert "100,000,002 samples" in err and "dt >=" in err


def test_numbers_through_dicts_are_checked_like_files():
    raw = load_yaml(CONFIG_DIR / "robot" / "paper.yaml")
    raw["cable"]["tension_max_n"] = np.float64(1e300)
    with pytest.raises(ConfigError, match="cable.tension_max_n: 1e\\+300 is outside"):
        robot_from_dict(raw)
