"""Action grids: the snap law, the mast_route expert's actions on its grid, run folders."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from agents import imitate as im
from agents.common import make_env_fn
from ucpr_gym.baselines import scripted_baselines
from ucpr_gym.cli.command import CliError
from ucpr_gym.config_io import ConfigError
from ucpr_gym.training.sb3.action_grid import ActionGrid, action_grid_of, expert_action_grid
from ucpr_gym.training.sb3.model_policy import load_model_policy

ROUTE_GRID = (19, 19, 19, 21, 21, 21)


def test_snap_is_the_nearest_grid_point_in_every_dimension():
    grid = ActionGrid((3, 5))  # points -1, 0, 1 and -1, -0.5, 0, 0.5, 1
    a = np.array([[0.49, 0.26], [-0.51, -0.74], [1.7, -3.0], [0.0, 0.5]])
    want = np.array([[0.0, 0.5], [-1.0, -0.5], [1.0, -1.0], [0.0, 0.5]])
    np.testing.assert_allclose([grid.snap(row) for row in a], want, atol=1e-7)
    rng = np.random.default_rng(0)
    x = rng.uniform(-1.2, 1.2, size=(1000, 2)).astype(np.float32)
    points = [np.linspace(-1, 1, n) for n in grid.points]
    brute = np.stack([p[np.argmin(np.abs(x[:, [i]] - p), axis=1)] for i, p in enumerate(points)], 1)
    snapped = np.array([grid.snap(row) for row in x])
    np.testing.assert_allclose(snapped, brute, atol=1e-6)
    np.testing.assert_array_equal([grid.snap(row) for row in snapped], snapped)  # idempotent
    assert grid.snap(x[0]).dtype == np.float32
    # A grid point is the float32 of the float64 point, as the env scales the expert's targets.
    route = ActionGrid(ROUTE_GRID)
    exact = np.array([-1 + 2 * 7 / 18] * 3 + [-1 + 2 * 13 / 20] * 3, dtype=np.float32)
    np.testing.assert_array_equal(route.snap(exact + np.float32(0.01)), exact)
    # Non-finite entries pass through, so the env still names them (not clipped to the edge).
    bad = route.snap(np.array([np.nan, 0.03, np.inf, -np.inf, 0.0, 0.5], dtype=np.float32))
    assert np.isnan(bad[0]) and bad[2] == np.inf and bad[3] == -np.inf and bad[1] == 0.0
    env = make_env_fn("UCPR-Masts-v1", {})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(bad)
    env.close()
    with pytest.raises(ValueError, match="an action of 6 numbers, got shape \\(2, 6\\)"):
        route.snap(np.zeros((2, 6)))


@pytest.mark.parametrize("points", [(), (1, 5), (True, 3), (2.5, 3), (3, 20_000)])
def test_bad_grids_are_refused(points):
    with pytest.raises(ValueError, match="action_grid: a list of integers"):
        ActionGrid(points)


def test_action_grid_of_a_config_names_the_file_and_the_value():
    assert action_grid_of({}, 6, "c.yml") is None
    assert action_grid_of({"action_grid": list(ROUTE_GRID)}, 6, "c.yml").points == ROUTE_GRID
    for value, match in (
        ("19", "must be a list, got '19'"),
        ([19, 19], "has 2 entries, the env's action has 6"),
        ([19, 0, 19, 21, 21, 21], "got \\[19, 0"),
    ):
        with pytest.raises(ConfigError, match=f"c.yml: .*{match}"):
            action_grid_of({"action_grid": value}, 6, "c.yml")


def test_the_mast_route_experts_actions_lie_on_its_grid():
    env = make_env_fn("UCPR-Masts-v1", {"split": "test"})  # bank layouts 0-2 are test layouts
    by_name = {b.name: b for b in scripted_baselines(env)}
    route = by_name["mast_route"]
    grid = expert_action_grid(route)
    assert grid is not None and grid.points == ROUTE_GRID
    assert expert_action_grid(by_name["fixed_masts"]) is None
    moved = 0
    for layout in (0, 1, 2):
        obs, info = env.reset(seed=10_000 + layout, options={"bank_index": layout})
        route.reset()
        done = False
        while not done:
            action = route.act(obs, info)
            np.testing.assert_allclose(grid.snap(action), action, atol=1e-6)
            moved += int(np.abs(action).max() > 0)
            obs, _, term, trunc, info = env.step(action)
            done = term or trunc
    env.close()
    assert moved > 10  # the planner moved the masts: the check saw grid points other than 0


def test_imitate_with_the_expert_grid_records_it_and_the_policy_snaps(tmp_path):
    run = im.imitate(
        "UCPR-Masts-v1",
        None,
        None,
        episodes=1,
        dagger_rounds=1,
        dagger_episodes=1,
        epochs=1,
        log_folder=tmp_path / "runs",
        verbose=0,
        action_grid="expert",
    )
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["action_grid"] == list(ROUTE_GRID) and cfg["expert"] == "mast_route"
    env = make_env_fn("UCPR-Masts-v1", {})
    policy, _ = load_model_policy(run, env)
    grid = ActionGrid(ROUTE_GRID)
    obs, info = env.reset(seed=10_000)
    raw = policy.actor(policy.normalize(obs))
    action = policy.act(obs, info)
    np.testing.assert_array_equal(action, grid.snap(raw))
    # A config without the grid gives the continuous action back.
    cfg.pop("action_grid")
    (run / "config.yml").write_text(yaml.safe_dump(cfg))
    plain, _ = load_model_policy(run, env)
    np.testing.assert_allclose(plain.act(obs, info), raw, atol=1e-7)
    cfg["action_grid"] = [19, 19]
    (run / "config.yml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(CliError, match="config.yml: action_grid has 2 entries"):
        load_model_policy(run, env)
    env.close()


def test_imitate_refuses_a_grid_the_expert_does_not_have(tmp_path, capsys):
    code = im.main(
        ["--env", "UCPR-v0", "--action-grid", "expert", "--epochs", "1", "-f", str(tmp_path)]
    )
    err = capsys.readouterr().err.strip()
    assert "expert 'calibrating_cascade' lie on no grid" in err, err
    assert code == 2 and "\n" not in err, err
    assert not (tmp_path / "bc").exists() or not any((tmp_path / "bc").iterdir())


def test_the_shipped_masts_clone_snaps_to_the_route_grid():
    from ucpr_gym.evaluation.pretrained import list_pretrained

    if "UCPR-Masts-v1" not in list_pretrained():
        pytest.skip("pretrained:UCPR-Masts-v1 not shipped")
    env = make_env_fn("UCPR-Masts-v1", {})
    policy, _ = load_model_policy("pretrained:UCPR-Masts-v1", env)
    assert policy.action_grid == ActionGrid(ROUTE_GRID)
    obs, info = env.reset(seed=10_000)
    action = policy.act(obs, info)
    np.testing.assert_array_equal(policy.action_grid.snap(action), action)
    env.close()
