"""Every shipped agents config and search space is valid for the algorithm its file name names
(``<algo>_<task>[_variant].yaml``) and the env its section names: a typo in a key, an argument
the algorithm does not take or a space whose base does not load fails here, not in the middle of
a sweep or a leaderboard run."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from ucpr_gym.config_io import CONFIG_DIR, load_yaml
from ucpr_gym.training.sb3.factory import ALGOS, load_hyperparams
from ucpr_gym.training.tune.space import load_space

try:  # SBX's TensorFlow-Probability import warns of a jax deprecation (not ours)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import sbx  # noqa: F401
except ImportError:  # the jax extra is not installed: SBX configs are skipped
    sbx = None

AGENTS = sorted((CONFIG_DIR / "agents").rglob("*.yaml"))
SPACES = sorted((CONFIG_DIR / "tune").rglob("*.yaml"))


def _algo(path: Path) -> str:
    """The longest algorithm name the file name starts with (``recurrent_ppo`` before ``ppo``)."""
    names = [a for a in ALGOS if path.stem == a or path.stem.startswith(a + "_")]
    assert names, f"{path.name}: the file name names no algorithm of {ALGOS}"
    return max(names, key=len)


def _skip_without_sbx(config: Path) -> None:
    if sbx is None and any(s.get("framework") == "sbx" for s in load_yaml(config).values()):
        pytest.skip("SBX (the jax extra) is not installed")


def _ids(paths: list[Path]) -> list[str]:
    return [p.relative_to(CONFIG_DIR).as_posix() for p in paths]


def test_the_leaderboard_configs_are_among_those_checked():
    names = set(_ids(AGENTS)) | set(_ids(SPACES))
    for algo in ("ppo", "sac", "tqc"):
        assert f"tune/leaderboard/{algo}_ucpr.yaml" in names
        assert f"tune/leaderboard/{algo}_masts_v1.yaml" in names


@pytest.mark.parametrize("path", AGENTS, ids=_ids(AGENTS))
def test_each_agents_config_loads_for_its_algorithm(path):
    algo = _algo(path)
    _skip_without_sbx(path)
    for env_id in load_yaml(path):
        _, hyper = load_hyperparams(path, algo, env_id)
        assert int(hyper["n_timesteps"]) > 0


@pytest.mark.parametrize("path", SPACES, ids=_ids(SPACES))
def test_each_search_space_loads_with_its_base(path):
    base = path.parent / load_yaml(path)["base"]
    _skip_without_sbx(base)
    (env_id,) = load_yaml(base)
    space = load_space(path, env_id, _algo(path))
    assert space.params, path
    assert max(space.validation_seeds) < 10_000
