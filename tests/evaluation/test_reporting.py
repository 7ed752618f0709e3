"""Per-policy statistics, results files and figure titles of ``ucpr evaluate``, on synthetic
episode results (no simulation), and the ``--model LABEL=RUN ...`` parsing."""

from __future__ import annotations

import csv

import numpy as np
import pytest
import yaml

from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.intervals import iqm_ci, mean_ci
from ucpr_gym.evaluation.loop import EpisodeMetrics, EvaluationResult
from ucpr_gym.evaluation.reporting import (
    ACROSS_SEEDS,
    HEADROOM,
    OVER_EPISODES,
    PolicyRuns,
    markdown,
    summary_rows,
    write_reports,
)
from ucpr_gym.figures import evaluation as figs
from ucpr_gym.training.evaluate.specs import ModelSpec, parse_model_args, read_model_runs

SEEDS = [10000, 10001, 10002, 10003]
META = {
    "env_id": "UCPR-v0",
    "env_kwargs": {"speed": 16},
    "seeds": SEEDS,
    "split": None,
    "backend": "pybullet",
    "command": "ucpr evaluate --env UCPR-v0 --model A=r1 r2 r3",
}


def _result(name, rms_mm, ret=-30.0, compute_s=1e-4):
    """Episodes with these RMS errors (mm), one per evaluation seed."""
    eps = tuple(
        EpisodeMetrics(
            seed=s, steps=250, episode_return=ret - k, rms_error_m=1e-3 * e,
            max_error_m=2e-3 * e, rms_path_error_m=0.015, max_path_error_m=0.03,
            min_tension_n=8.0, max_tension_n=22.0, slack_events=0, tension_ripple_n_s=20.0 + k,
            min_clearance_m=float("inf"), collisions=0, mast_travel=0.0, success=True,
            terminated=False, compute_per_decision_s=compute_s,
        )
        for k, (s, e) in enumerate(zip(SEEDS, rms_mm, strict=True))
    )  # fmt: skip
    return EvaluationResult(name, eps)


def _learned(label, per_seed_rms_mm, seeds=None):
    results = tuple(_result(label, [v - 0.01, v + 0.01, v, v]) for v in per_seed_rms_mm)
    runs = tuple(f"runs/ppo/UCPR-v0_{k + 1}" for k in range(len(results)))
    return PolicyRuns(label, False, runs, results, seeds or tuple(range(len(results))))


def _scripted(name, rms_mm, ret=-30.0):
    return PolicyRuns(name, True, (name,), (_result(name, rms_mm, ret),))


def test_across_seeds_is_the_iqm_of_the_per_seed_means():
    p = _learned("ppo", [0.30, 0.25, 0.28, 0.27, 0.50])
    assert p.interval_kind == ACROSS_SEEDS
    point, lo, hi = p.estimate("rms_error_m")
    assert point == pytest.approx(1e-3 * np.mean([0.27, 0.28, 0.30]))  # middle 3 of 5 seeds
    assert (point, lo, hi) == pytest.approx(iqm_ci(p.per_seed("rms_error_m")))
    assert lo < point < hi


def test_one_seed_and_scripted_rows_have_intervals_over_episodes():
    single, cascade = _learned("ppo", [0.3]), _scripted("cascade", [0.1, 0.3, 0.2, 0.2])
    for p in (single, cascade):
        assert p.interval_kind == OVER_EPISODES
        assert p.estimate("rms_error_m") == mean_ci(p.results[0].values("rms_error_m"))
    assert cascade.estimate("rms_error_m")[0] == pytest.approx(0.2e-3)


def test_headroom_with_an_oracle_row():
    rows = [
        _learned("ppo", [0.15, 0.15, 0.15, 0.15, 0.15]),
        _scripted("zero", [1.5] * 4),
        _scripted("cascade", [0.2] * 4),
        _scripted("oracle", [0.1] * 4),
    ]
    got = {r["policy"]: r for r in summary_rows(rows)}
    # (best scripted − policy) / (best scripted − oracle), best scripted = cascade (not oracle)
    assert got["ppo"][HEADROOM] == pytest.approx((0.2 - 0.15) / (0.2 - 0.1))
    assert got["cascade"][HEADROOM] == pytest.approx(0.0)
    assert got["oracle"][HEADROOM] == pytest.approx(1.0)
    assert got["zero"][HEADROOM] == pytest.approx((0.2 - 1.5) / 0.1)
    assert got["ppo"][f"{HEADROOM}_lo"] <= got["ppo"][HEADROOM] <= got["ppo"][f"{HEADROOM}_hi"]
    text = markdown(rows, META)
    assert "| headroom closed |" in text and "best scripted `cascade` (0.2 mm)" in text
    # no oracle → no headroom column
    assert HEADROOM not in summary_rows(rows[:3])[0]
    assert "headroom" not in markdown(rows[:3], META)


def test_results_files_and_metadata(tmp_path):
    rows = [_learned("ppo", [0.3, 0.25, 0.28]), _scripted("cascade", [0.2] * 4)]
    write_reports(tmp_path, rows, {**META, "split": "test"})
    text = (tmp_path / "results.md").read_text()
    for needle in (
        "env id: `UCPR-v0`",
        "env kwargs: `{'speed': 16}`",
        "evaluation seeds: 10000–10003 (4 episodes",
        "split: `test`",
        "backend: `pybullet`",
        f"command: `{META['command']}`",
        "| ppo | 4 | 3 | seeds |",
        "| cascade | 4 | 1 | episodes |",
        "stratified-bootstrap",
        "| ppo | runs/ppo/UCPR-v0_2 | 1 |",
    ):
        assert needle in text, needle
    assert "split: none" in markdown(rows, META)
    assert "layouts" not in text
    banked = markdown(rows, {**META, "split": "test", "layouts": [7, 3, 9, 1]})
    assert "layouts (scenario-bank index of episode 1, 2, …): [7, 3, 9, 1]" in banked
    # a table of chosen metrics (the UCPR-v0 columns) leaves the others out
    v0 = markdown(rows, {**META, "metrics": ("rms_error_m", "success")})
    assert "| RMS err [mm] | success |" in v0 and "ripple" not in v0

    def read(name):
        with open(tmp_path / name, newline="") as fh:
            return list(csv.DictReader(fh))

    results, seeds, episodes = read("results.csv"), read("seeds.csv"), read("episodes.csv")
    assert [r["policy"] for r in results] == ["ppo", "cascade"]
    assert [r["interval"] for r in results] == [ACROSS_SEEDS, OVER_EPISODES]
    assert {"rms_error_m", "rms_error_m_lo", "rms_error_m_hi"} <= set(results[0])
    assert [(r["policy"], r["training_seed"]) for r in seeds] == [
        ("ppo", "0"), ("ppo", "1"), ("ppo", "2"), ("cascade", ""),
    ]  # fmt: skip
    assert float(seeds[1]["rms_error_m"]) == pytest.approx(0.25e-3)
    assert len(episodes) == 4 * 4 and episodes[4]["run"] == "runs/ppo/UCPR-v0_2"
    assert episodes[4]["seed"] == "10000"


def _trace(offset=0.0, n=5):
    t = np.arange(n) * 0.1
    return [
        {
            "t_s": ti, "tracking_error_m": 1e-3 * (1 + offset), "p_m": np.full(3, ti),
            "p_ref_m": np.zeros(3), "cable_length_m": np.ones(3), "tensions_n": np.full(3, 9.0),
            "reference_cable_length_m": np.ones(3), "reference_tension_n": np.full(3, 9.0),
        }
        for ti in t
    ]  # fmt: skip


def test_every_figure_title_names_policies_env_and_episode(tmp_path):
    traces = {"ppo": _trace(), "cascade": _trace(0.5)}
    meta = {**META, "multi_seed": True}
    titles = {
        "tracking": figs.tracking_figure(traces, meta).axes[0].get_title(),
        "cables": figs.cables_figure(traces, meta).get_suptitle(),
        "path": figs.path_figure(traces, meta).axes[0].get_title(),
    }
    for name, title in titles.items():
        flat = title.replace("\n", " ")
        assert "ppo, cascade on UCPR-v0, episode seed 10000" in flat, name
        assert "first run folder" in flat, name
    rows = [_learned("ppo", [0.3, 0.25, 0.28]), _scripted("cascade", [0.2, 0.3, 0.1, 0.2])]
    fig = figs.interval_figure(rows, META)
    sup = fig.get_suptitle().replace("\n", " ")
    assert "UCPR-v0" in sup and "10000–10003" in sup and "IQM across training seeds" in sup
    panel_titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert "RMS err [mm]" in panel_titles and "min T [N]" not in panel_titles  # equal for all
    assert [t.get_text() for t in fig.axes[0].get_yticklabels()] == ["ppo", "cascade"]
    written = figs.plot_evaluation(tmp_path, traces, rows, META)
    names = sorted(p.name for p in written)
    assert names == ["cables.png", "intervals.png", "path_3d.png", "tracking_error.png"]


def test_learning_curve_labels_runs_and_draws_the_baselines(tmp_path):
    run = tmp_path / "runs" / "ppo" / "UCPR-v0_1"
    run.mkdir(parents=True)
    (run / "model.zip").write_bytes(b"")
    (run / "config.yml").write_text(yaml.safe_dump({"algo": "ppo", "env": "UCPR-v0"}))
    np.savez(run / "evaluations.npz", timesteps=[64, 128], results=[[-90.0], [-80.0]])
    learned = PolicyRuns("mine", False, (str(run),), (_result("mine", [0.3] * 4),), (0,))
    rows = [learned, _scripted("cascade", [0.2] * 4, ret=-25.0), _scripted("zero", [1.5] * 4)]
    ax = figs.learning_curve_figure(rows, META).axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [f"ppo: {run}"]
    flat = [ln.get_ydata() for ln in ax.get_lines()]
    expected = {-25.0 - 1.5, -30.0 - 1.5}  # the baselines' mean returns (ret − k, k = 0…3)
    assert expected <= {float(y[0]) for y in flat if len(y) == 2 and y[0] == y[1]}
    title = ax.get_title().replace("\n", " ")
    assert "UCPR-v0" in title and "scripted baselines" in title and "10000–10003" in title
    assert figs.learning_curve_figure(rows[1:], META) is None  # no learned run, no curve


def test_model_labels(tmp_path):
    odd = tmp_path / "a=b"
    odd.mkdir()
    specs = parse_model_args([["PPO=r1", "r2"], ["r3"], [str(odd)], [f"{tmp_path}/x=y"]])
    assert specs == [
        ModelSpec("PPO", ("r1", "r2")),
        ModelSpec(None, ("r3",)),
        ModelSpec(None, (str(odd),)),  # an existing path with '=' is a path
        ModelSpec(None, (f"{tmp_path}/x=y",)),  # a '/' before '=': a path
    ]
    assert parse_model_args([["best=pretrained:UCPR-v0"]]) == [
        ModelSpec("best", ("pretrained:UCPR-v0",))
    ]


@pytest.mark.parametrize(
    ("values", "match"),
    [
        (["=r1"], "empty label"),
        (["A="], "no run folder after the label"),
        (["A=r1", "B=r2"], "label goes on the first run folder"),
        (["r1", "r1"], "given twice"),
    ],
)
def test_bad_model_labels(values, match):
    with pytest.raises(CliError, match=match):
        parse_model_args([values])


def _fake_run(path, **cfg):
    path.mkdir(parents=True)
    (path / "model.zip").write_bytes(b"")
    (path / "config.yml").write_text(yaml.safe_dump(cfg))
    return str(path)


def test_one_policy_of_mixed_env_ids_or_algos_is_refused(tmp_path):
    a = _fake_run(tmp_path / "a", env="UCPR-v0", algo="ppo", seed=0)
    b = _fake_run(tmp_path / "b", env="UCPR-Masts-v0", algo="ppo", seed=1)
    c = _fake_run(tmp_path / "c", env="UCPR-v0", algo="sac", seed=2)
    with pytest.raises(CliError, match="different env ids"):
        read_model_runs(parse_model_args([[a, b]]))
    with pytest.raises(CliError, match="different algorithms"):
        read_model_runs(parse_model_args([[a, c]]))
    ok = read_model_runs(parse_model_args([[a], [b]]))  # two policies may differ
    assert [m.training_seeds for m in ok] == [(0,), (1,)]


def test_wall_clock_timings_stay_out_of_the_reproducible_files(tmp_path):
    files = {}
    for compute_s in (1e-4, 3e-4):  # the same episodes timed twice
        rows = [
            PolicyRuns(
                "planner", True, ("planner",), (_result("planner", [0.2] * 4, compute_s=compute_s),)
            )
        ]
        out = tmp_path / str(compute_s)
        out.mkdir()
        write_reports(out, rows, META)
        files[compute_s] = {
            f: (out / f).read_text() for f in ("results.csv", "seeds.csv", "episodes.csv")
        }
        with open(out / "compute.csv", newline="") as fh:
            compute = list(csv.DictReader(fh))
        assert [float(r["compute_per_decision_s"]) for r in compute] == [compute_s] * 4
        assert [r["seed"] for r in compute] == [str(s) for s in SEEDS]
    assert files[1e-4] == files[3e-4]
    assert "compute_per_decision_s" not in files[1e-4]["episodes.csv"]
    assert _result("a", [1.0] * 4, compute_s=1.0) == _result("a", [1.0] * 4, compute_s=2.0)
