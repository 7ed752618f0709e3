"""The leaderboard files (one row per policy, one protocol per task) and the page rendered from
them, incl. the check that the committed page is up to date with its data (CI)."""

from __future__ import annotations

import csv
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ucpr_gym.config_io import CONFIG_DIR
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.intervals import iqm_ci, mean_ci
from ucpr_gym.evaluation.leaderboard import (
    COLUMNS,
    PROTOCOLS,
    board_rows,
    check_request,
    read_board,
    update_board,
)
from ucpr_gym.evaluation.leaderboard_page import (
    PAGE,
    REGENERATE,
    board_path,
    load_boards,
    render,
    stale,
)
from ucpr_gym.evaluation.loop import EpisodeMetrics, EvaluationResult
from ucpr_gym.evaluation.reporting import PolicyRuns

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / "docs" / "results"
V0 = PROTOCOLS["UCPR-v0"]


def _episode(seed: int, rms: float) -> EpisodeMetrics:
    return EpisodeMetrics(
        seed=seed,
        steps=500,
        episode_return=-rms * 1e5,
        rms_error_m=rms,
        max_error_m=3 * rms,
        rms_path_error_m=0.015,
        max_path_error_m=0.03,
        min_tension_n=8.0,
        max_tension_n=22.0,
        slack_events=0,
        tension_ripple_n_s=15.0,
        min_clearance_m=float("inf"),
        collisions=0,
        mast_travel=0.0,
        success=True,
        terminated=False,
    )


def _result(name: str, rms: list[float]) -> EvaluationResult:
    return EvaluationResult(name, tuple(_episode(10_000 + k, r) for k, r in enumerate(rms)))


def _meta(seeds=None, command="ucpr evaluate --env UCPR-v0 ..."):
    return {
        "env_id": "UCPR-v0",
        "seeds": V0.seeds if seeds is None else seeds,
        "split": None,
        "backend": "pybullet",
        "command": command,
    }


def _learned(label="ppo", n=5) -> tuple[PolicyRuns, tuple[dict, ...]]:
    results = tuple(_result(label, [1e-4 * (k + 1), 1e-4 * (k + 2)]) for k in range(n))
    configs = tuple(
        {"algo": "ppo", "seed": k, "n_timesteps_trained": 1_007_616, "wall_time_s": 100.0 + k}
        for k in range(n)
    )
    runs = tuple(f"runs/ppo/UCPR-v0_{k}" for k in range(n))
    return PolicyRuns(label, False, runs, results, tuple(range(n))), configs


def _scripted(name: str, rms: list[float]) -> PolicyRuns:
    return PolicyRuns(name, True, (name,), (_result(name, rms),))


def test_a_learned_row_is_the_iqm_across_seeds_and_a_scripted_row_the_mean_over_episodes():
    learned, configs = _learned()
    scripted = _scripted("zero", [1e-3, 2e-3, 4e-3])
    rows = board_rows([learned, scripted], [configs, ()], _meta())
    assert [list(r) for r in rows] == [list(COLUMNS)] * 2
    per_seed = [np.mean([1e-4 * (k + 1), 1e-4 * (k + 2)]) for k in range(5)]
    assert [float(rows[0][c]) for c in ("rms_error_m", "rms_error_m_lo", "rms_error_m_hi")] == (
        pytest.approx(list(iqm_ci(np.array(per_seed))))
    )
    assert [float(rows[1][c]) for c in ("rms_error_m", "rms_error_m_lo", "rms_error_m_hi")] == (
        pytest.approx(list(mean_ci(np.array([1e-3, 2e-3, 4e-3]))))
    )
    assert (rows[0]["seeds"], rows[0]["n_seeds"], rows[0]["steps"]) == ("0-4", "5", "1007616")
    assert (rows[0]["algo"], rows[0]["framework"], rows[0]["wall_time_s_per_seed"]) == (
        "ppo",
        "sb3",
        "102.0",
    )
    assert (rows[1]["kind"], rows[1]["seeds"], rows[1]["steps"], rows[1]["algo"]) == (
        "scripted",
        "",
        "",
        "",
    )
    assert rows[1]["eval_seeds"] == "10000-10099" and rows[1]["success"] == "1.0"


def test_a_fitted_policy_row_names_its_method_and_its_seeds_in_order():
    learned, configs = _learned()
    configs = tuple({**c, "method": "bc+dagger"} for c in configs)  # ucpr imitate's runs
    shuffled = PolicyRuns(
        learned.label, False, learned.runs, learned.results, (0, 2, 1, 4, 3)
    )  # run folders numbered in the order the seeds finished
    configs = tuple(
        {**c, "config": str(CONFIG_DIR / "agents" / "ppo_masts_v1.yaml")} for c in configs
    )
    (row,) = board_rows([shuffled], [configs], _meta())
    assert (row["algo"], row["seeds"]) == ("bc+dagger", "0-4")
    # the shipped default config imitate records by its absolute path: from the project's root
    assert row["train_config"] == "configs/agents/ppo_masts_v1.yaml"


def test_wall_time_is_empty_where_a_run_did_not_record_it():
    learned, configs = _learned()
    configs = (*configs[:4], {k: v for k, v in configs[4].items() if k != "wall_time_s"})
    (row,) = board_rows([learned], [configs], _meta())
    assert row["wall_time_s_per_seed"] == ""


def test_update_replaces_a_row_in_place_and_keeps_every_other_byte(tmp_path):
    path = tmp_path / "leaderboard_UCPR-v0.csv"
    first = board_rows(
        [_scripted("zero", [1e-3]), _scripted("integral", [3e-4])], [(), ()], _meta(), None
    )
    update_board(path, "UCPR-v0", first)
    before = path.read_text().splitlines(keepends=True)
    again = board_rows([_scripted("zero", [2e-3])], [()], _meta(command="second"))
    update_board(path, "UCPR-v0", again)
    after = path.read_text().splitlines(keepends=True)
    assert after[0] == before[0] and after[2] == before[2]  # header, integral: untouched
    assert after[1] != before[1] and after[1].startswith("UCPR-v0,zero,") and "second" in after[1]
    update_board(path, "UCPR-v0", board_rows([_scripted("cascade", [2e-4])], [()], _meta()))
    assert path.read_text().splitlines(keepends=True)[:3] == after
    assert [name for name, _ in read_board(path, "UCPR-v0")] == ["zero", "integral", "cascade"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".ucpr-partial")]


def test_policy_name_names_the_row():
    (row,) = board_rows([_scripted("calibrating_cascade", [1e-4])], [()], _meta(), "mine")
    assert row["policy"] == "mine"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("policy,algo\nppo,ppo\n", "not a leaderboard file"),
        ("", "not a leaderboard file"),
    ],
)
def test_a_foreign_file_is_refused_and_left_alone(tmp_path, text, message):
    path = tmp_path / "board.csv"
    path.write_text(text)
    rows = board_rows([_scripted("zero", [1e-3])], [()], _meta())
    with pytest.raises(CliError, match=message):
        update_board(path, "UCPR-v0", rows)
    assert path.read_text() == text


def test_a_board_of_another_env_is_refused(tmp_path):
    path = tmp_path / "board.csv"
    update_board(path, "UCPR-v0", board_rows([_scripted("zero", [1e-3])], [()], _meta()))
    with pytest.raises(CliError, match="row of UCPR-v0, not UCPR-Masts-v1"):
        read_board(path, "UCPR-Masts-v1")


def _check(tmp_path, **kw):
    args = {
        "path": tmp_path / "b.csv",
        "env_id": "UCPR-v0",
        "env_kwargs": {},
        "seeds": V0.seeds,
        "split": None,
        "training_seeds": [],
        "n_scripted": 1,
        "policy_name": None,
    }
    check_request(**{**args, **kw})


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"seeds": list(range(10_000, 10_020))}, "this evaluation is 20 episodes on seeds"),
        ({"seeds": list(range(5000, 5100))}, "seeds 5000-5099"),
        ({"env_kwargs": {"speed": 4}}, "env kwargs {'speed': 4}"),
        ({"training_seeds": [(0, 1, 2, 3)]}, "needs >= 5 training seeds .* got 4"),
        ({"training_seeds": [(0, 1, 2, 3, 3)]}, "distinct training seeds"),
        ({"policy_name": "x", "n_scripted": 2}, "--policy-name names one policy"),
        ({"env_id": "UCPR-Masts-v0"}, "UCPR-Masts-v0 has no leaderboard"),
        ({"env_id": "UCPR-Masts-v1", "seeds": list(range(10_000, 10_200))}, "split test"),
    ],
)
def test_an_off_protocol_request_is_one_line(tmp_path, kw, message):
    with pytest.raises(CliError, match=message) as err:
        _check(tmp_path, **kw)
    assert "\n" not in str(err.value)


def test_an_on_protocol_request_passes(tmp_path):
    _check(tmp_path, training_seeds=[(0, 1, 2, 3, 4)], n_scripted=0, policy_name="ppo")
    masts = PROTOCOLS["UCPR-Masts-v1"]
    _check(tmp_path, env_id=masts.env_id, seeds=masts.seeds, split="test", env_kwargs={})


def test_the_page_ranks_by_the_primary_metric_and_states_the_protocol_once(tmp_path):
    rows = board_rows(
        [_scripted("zero", [1e-3]), _scripted("oracle", [1e-4]), _scripted("cascade", [2e-4])],
        [(), (), ()],
        _meta(),
    )
    update_board(board_path(tmp_path, "UCPR-v0"), "UCPR-v0", rows)
    page = render(load_boards(tmp_path))
    order = [page.index(f"| {name} |") for name in ("oracle", "cascade", "zero")]
    assert order == sorted(order)
    assert page.count("## Protocol") == 1 and "10000–10099 | 100 |" in page
    assert "| 1 | oracle |" in page and "| 3 | zero |" in page
    assert "No policy on this board yet." in page  # UCPR-Masts-v1 has no file here


def test_masts_rank_higher_success_first(tmp_path):
    p = PROTOCOLS["UCPR-Masts-v1"]
    meta = {**_meta(p.seeds), "env_id": p.env_id, "split": "test"}
    bad = _result("fixed_masts", [1e-3])
    bad = replace(bad, episodes=tuple(replace(e, success=False) for e in bad.episodes))
    rows = board_rows(
        [PolicyRuns("fixed_masts", True, ("f",), (bad,)), _scripted("mast_route", [1e-3])],
        [(), ()],
        meta,
    )
    update_board(board_path(tmp_path, p.env_id), p.env_id, rows)
    page = render(load_boards(tmp_path))
    assert page.index("| 1 | mast_route |") < page.index("| 2 | fixed_masts |")


def test_stale_names_the_command_that_regenerates_the_page(tmp_path):
    update_board(
        board_path(tmp_path, "UCPR-v0"),
        "UCPR-v0",
        board_rows([_scripted("zero", [1e-3])], [()], _meta()),
    )
    assert REGENERATE in stale(tmp_path) and "is missing" in stale(tmp_path)
    (tmp_path / PAGE).write_text(render(load_boards(tmp_path)))
    assert stale(tmp_path) is None
    update_board(
        board_path(tmp_path, "UCPR-v0"),
        "UCPR-v0",
        board_rows([_scripted("integral", [3e-4])], [()], _meta()),
    )
    assert "out of date with its data" in stale(tmp_path)


def test_the_committed_leaderboard_page_is_up_to_date_with_its_data():
    """The CI check: regenerate with the command in the message and commit the page."""
    reason = stale(RESULTS)
    assert reason is None, reason


def test_the_committed_boards_follow_their_protocols():
    for env_id, p in PROTOCOLS.items():
        with open(board_path(RESULTS, env_id), newline="") as fh:
            rows = list(csv.DictReader(fh))
        assert rows, env_id
        for r in rows:
            assert r["eval_seeds"] == f"{p.seeds[0]}-{p.seeds[-1]}"
            assert int(r["episodes"]) == p.episodes and r["split"] == (p.split or "")
            assert r["kind"] == "scripted" or int(r["n_seeds"]) >= 5


def test_the_script_checks_and_writes_the_page(tmp_path):
    update_board(
        board_path(tmp_path, "UCPR-v0"),
        "UCPR-v0",
        board_rows([_scripted("zero", [1e-3])], [()], _meta()),
    )
    script = [sys.executable, str(REPO / "scripts" / "leaderboard.py"), "--folder", str(tmp_path)]
    env = {"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"}
    check = subprocess.run([*script, "--check"], capture_output=True, text=True, env=env)
    assert check.returncode == 1 and REGENERATE in check.stderr
    assert subprocess.run(script, capture_output=True, text=True, env=env).returncode == 0
    assert subprocess.run([*script, "--check"], env=env).returncode == 0
    assert (tmp_path / PAGE).read_text() == render(load_boards(tmp_path))
