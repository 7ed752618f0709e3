"""Robot YAML loading and validation."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
import yaml

from ucpr_gym.config_io import ConfigError, config_path
from ucpr_gym.params import load_robot, robot_from_dict


@pytest.fixture
def raw() -> dict:
    return yaml.safe_load(config_path("robot/paper.yaml").read_text())


def test_paper_values(robot):
    # Paper §5: masts evenly spaced, H = 660 mm, m_e = 3 kg, m_c = 20 kg.
    assert robot.mast_angles_rad == pytest.approx((0, 2 * math.pi / 3, 4 * math.pi / 3))
    assert robot.mast_heights_m == (0.66, 0.66, 0.66)
    assert robot.end_effector_mass_kg == 3.0
    assert robot.mast_mass_kg == 20.0
    assert robot.mast_inertia_kg_m2 == pytest.approx(20.0 * 0.5**2)


def test_frozen(robot):
    with pytest.raises(AttributeError):
        robot.base_radius_m = 1.0  # type: ignore[misc]


def _write(tmp_path: Path, data) -> Path:
    p = tmp_path / "robot.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d["geometry"].update(extra=1), r"unknown key\(s\) \['extra'\]"),
        (lambda d: d.update(bogus={}), r"unknown key\(s\) \['bogus'\]"),
        (lambda d: d["mass"].pop("mast_mass_kg"), r"missing key\(s\) \['mast_mass_kg'\]"),
        (
            lambda d: d["mass"].update(end_effector_mass_kg=-3.0),
            r"mass.end_effector_mass_kg: must be > 0",
        ),
        (
            lambda d: d["mass"].update(end_effector_mass_kg="3"),
            r"mass.end_effector_mass_kg: expected a number, got '3'",
        ),
        (
            lambda d: d["mass"].update(mast_mass_kg=True),
            r"mass.mast_mass_kg: expected a number, got True",
        ),
        (
            lambda d: d["geometry"].update(base_radius_m=0),
            r"geometry.base_radius_m: must be > 0, got 0.0",
        ),
        (lambda d: d["geometry"].update(mast_heights_m=[0.66, 0.66]), r"list of 3 numbers"),
        (lambda d: d["geometry"].update(mast_heights_m=[0.66, -1, 0.66]), r"mast_heights_m\[1\]"),
        (lambda d: d["cable"].update(tension_min_n=300.0), r"tension_min_n \(300.0\) must be <"),
        (lambda d: d["cable"].update(tension_min_n=-1.0), r"tension_min_n must be >= 0"),
        (lambda d: d["cable"].update(tension_max_n=float("nan")), r"finite number, got nan"),
        (lambda d: d["geometry"].update(mast_angles_rad=[0.0, 0.0, 2.0]), r"masts 1 and 2 coin"),
        (
            lambda d: d["geometry"].update(
                mast_angles_rad=[0.0, math.pi, 0.0 + 2 * math.pi + 1e-9]
            ),
            r"coincide|colinear",
        ),
        (lambda d: d["geometry"].update(mast_angles_rad=[0.0, math.pi / 2, math.pi]), None),
        (
            lambda d: d["geometry"].update(mast_angles_rad=[0.0, math.pi, 2 * math.pi / 2 + 1e-4]),
            r"coincide|colinear",
        ),
        (lambda d: d["geometry"].update(platform_radius_m=0.6), r"platform_radius_m must be in"),
        (lambda d: d["mast"].update(height_travel_m=[0.1, 0.2]), r"min <= 0 <= max"),
        (lambda d: d["mast"].update(height_travel_m=[-0.7, 0.2]), r"at or below the base"),
        (lambda d: d["winch"].update(lag_s=-0.1), r"winch.lag_s must be >= 0"),
    ],
)
def test_bad_values_name_file_key_value(tmp_path, raw, edit, match):
    data = copy.deepcopy(raw)
    edit(data)
    path = _write(tmp_path, data)
    if match is None:  # a valid variation: loads
        load_robot(path)
        return
    with pytest.raises(ConfigError, match=match) as err:
        load_robot(path)
    assert str(path) in str(err.value)


def test_colinear_anchors_rejected(raw):
    data = copy.deepcopy(raw)
    # Masts at 0, 180 deg and 180 deg + tiny: two coincide; 0, 90, 180 deg is a valid triangle.
    data["geometry"]["mast_angles_rad"] = [0.0, math.pi, math.pi]
    with pytest.raises(ConfigError, match="coincide"):
        robot_from_dict(data)


def test_broken_and_missing_yaml(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("geometry: [unclosed\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: invalid YAML \(line"):
        load_robot(bad)
    with pytest.raises(ConfigError, match="no such file"):
        load_robot(tmp_path / "missing.yaml")
    unsafe = tmp_path / "unsafe.yaml"
    unsafe.write_text("!!python/object/apply:os.system ['echo hi']\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        load_robot(unsafe)


def test_replace_validates(robot):
    assert robot.replace(end_effector_mass_kg=3.6).end_effector_mass_kg == 3.6
    with pytest.raises(ConfigError, match="end_effector_mass_kg: must be > 0"):
        robot.replace(end_effector_mass_kg=0.0)
