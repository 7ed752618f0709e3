"""Pretrained agents: ``pretrained:<name>`` resolution, listing, model cards, package data,
and the shipped agents evaluated end to end."""

from __future__ import annotations

import fnmatch
import tomllib
from pathlib import Path

import numpy as np
import pytest

from ucpr_gym.cli import main as ucpr_main
from ucpr_gym.cli.command import CliError
from ucpr_gym.evaluation import pretrained as pt
from ucpr_gym.evaluation.card_front_matter import (
    front_matter,
    split_front_matter,
    with_front_matter,
)
from ucpr_gym.evaluation.model_card import bootstrap_ci, metrics_table

REPO = Path(__file__).resolve().parents[2]
SHIPPED = pt.list_pretrained()
CARD = """# {name}: a test agent, 0.3 mm RMS

## Metrics

| metric | value | 95 % CI |
|---|---|---|
| RMS err [mm] | 0.3 | [0.25, 0.35] |
| success rate | 1 | [1, 1] |

## How to reproduce
"""


def _agent(root: Path, name: str, card: str | None = CARD) -> Path:
    d = root / name
    d.mkdir(parents=True)
    for f in pt.MODEL_FILES[:3]:  # the actor file and model.zip: listing only checks they exist
        (d / f).write_bytes(b"x")
    (d / "config.yml").write_text("algo: ppo\n")
    if card is not None:
        (d / "MODEL_CARD.md").write_text(card.format(name=name))
    return d


def test_list_and_resolve_in_a_folder(tmp_path):
    a = _agent(tmp_path, "UCPR-v0")
    _agent(tmp_path, "UCPR-v0-demo")
    _agent(tmp_path, "UCPR-v0-nocard", card=None)  # not a complete agent: not listed
    (tmp_path / "stray.txt").write_text("x")
    assert pt.list_pretrained(tmp_path) == ["UCPR-v0", "UCPR-v0-demo"]
    assert pt.resolve_model_path("pretrained:UCPR-v0", tmp_path) == a
    assert pt.resolve_model_path("runs/ppo/UCPR-v0_1", tmp_path) == Path("runs/ppo/UCPR-v0_1")
    assert pt.resolve_model_path(Path("pretrained:UCPR-v0"), tmp_path) == a  # argparse's Path
    assert pt.list_pretrained(tmp_path / "missing") == []
    listing = pt.pretrained_listing(tmp_path).splitlines()
    assert listing[0].split() == ["pretrained:UCPR-v0", "a", "test", "agent,", "0.3", "mm", "RMS"]
    assert listing[1].startswith("pretrained:UCPR-v0-demo  a test agent")


def test_unknown_name_lists_the_available_ones(tmp_path):
    _agent(tmp_path, "UCPR-v0")
    _agent(tmp_path, "UCPR-Masts-v1")
    with pytest.raises(CliError) as exc:
        pt.resolve_model_path("pretrained:UCPR-v9", tmp_path)
    msg = str(exc.value)
    assert "\n" not in msg and "pretrained:UCPR-v9" in msg
    assert msg.endswith("available: pretrained:UCPR-Masts-v1, pretrained:UCPR-v0")
    with pytest.raises(CliError, match="available: none shipped"):
        pt.pretrained_dir("UCPR-v0", tmp_path / "empty")


def test_card_headline_and_metrics():
    card = CARD.format(name="UCPR-v0")
    assert pt.card_headline(card) == "a test agent, 0.3 mm RMS"
    assert pt.card_metrics(card) == {
        "RMS err [mm]": (0.3, 0.25, 0.35),
        "success rate": (1.0, 1.0, 1.0),
    }


@pytest.mark.parametrize(
    ("bad", "match"),
    [
        ("## Metrics", "no '## Metrics' section"),
        ("| metric | value | 95 % CI |", "header"),
        ("| RMS err [mm] | 0.3 | [0.25, 0.35] |", "is not"),
        ("| 0.3 | [0.25, 0.35] |", "is not"),
        ("[0.25, 0.35]", "outside its CI"),
    ],
)
def test_card_metrics_refuses_bad_tables(bad, match):
    replacement = {
        "## Metrics": "## Results",
        "| metric | value | 95 % CI |": "| metric | mean | CI |",
        "| RMS err [mm] | 0.3 | [0.25, 0.35] |": "| RMS err [mm] | 0.3 ± 0.05 |",
        "| 0.3 | [0.25, 0.35] |": "| 0.3 | 0.25–0.35 |",
        "[0.25, 0.35]": "[0.31, 0.35]",
    }[bad]
    with pytest.raises(ValueError, match=match):
        pt.card_metrics(CARD.format(name="X").replace(bad, replacement))


def test_bootstrap_ci_of_the_mean():
    x = np.random.default_rng(1).normal(2.0, 1.0, 400)
    low, high = bootstrap_ci(x)
    half = 1.96 * x.std(ddof=1) / np.sqrt(len(x))  # the normal-theory interval
    assert low < x.mean() < high
    assert abs((high - low) / 2 - half) < 0.1 * half
    assert bootstrap_ci(np.full(7, 3.0)) == (3.0, 3.0)


def test_metrics_table_reads_back(tmp_path):
    csv = tmp_path / "episodes.csv"
    rows = ["policy,rms_error_m,success", "a,0.0003,True", "a,0.0005,False", "b,0.001,True"]
    csv.write_text("\n".join(rows) + "\n")
    spec = (("rms_error_m", "RMS err [mm]", 1e3), ("success", "success rate", 1.0))
    card = "# a: x\n\n## Metrics\n\n" + metrics_table(csv, "a", spec)
    got = pt.card_metrics(card)
    assert got["RMS err [mm]"][0] == pytest.approx(0.4)
    assert got["success rate"][0] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="no episodes of policy 'c'"):
        metrics_table(csv, "c", spec)


def test_metrics_table_reports_the_metrics_of_the_episodes_env(tmp_path):
    """Every env's episodes.csv has the same columns; mast episodes have a finite clearance."""
    from ucpr_gym.evaluation.model_card import CARD_METRICS, MASTS_CARD_METRICS

    columns = sorted({c for c, _, _ in CARD_METRICS + MASTS_CARD_METRICS})
    for clearance, expected in (("0.02", MASTS_CARD_METRICS), ("inf", CARD_METRICS)):
        path = tmp_path / f"episodes_{clearance}.csv"
        values = [clearance if c == "min_clearance_m" else "1" for c in columns]
        path.write_text(",".join(["policy", *columns]) + "\n" + ",".join(["a", *values]) + "\n")
        got = pt.card_metrics("## Metrics\n\n" + metrics_table(path, "a"))
        assert set(got) == {label for _, label, _ in expected}
        if expected is MASTS_CARD_METRICS:
            assert got["min clearance [mm]"][0] == pytest.approx(20.0)


def test_pyproject_ships_every_pretrained_file():
    data = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    patterns = data["package-data"]["ucpr_gym"]
    pkg = REPO / "ucpr_gym"
    files = [
        p.relative_to(pkg).as_posix()
        for p in (pkg / "pretrained").rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    ]
    assert files, "no pretrained agent shipped"
    for f in files:
        assert any(fnmatch.fnmatch(f, pat) for pat in patterns), f"{f} not in package-data"


@pytest.mark.skipif(not SHIPPED, reason="no pretrained agent shipped")
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_agent_folder(name):
    import yaml

    folder = pt.pretrained_dir(name)
    size = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())
    # the largest, UCPR-Masts-v1 (256 × 256), is 1.06 MB: model.zip 0.70 MB (weights and the
    # Adam state fine-tuning resumes from) and the actor file's copy of the actor 0.35 MB
    assert size < 1_200_000, f"{name}: {size} bytes"
    cfg = yaml.safe_load((folder / "config.yml").read_text())
    assert name == cfg["env"] or name.startswith(cfg["env"] + "-")
    if cfg["hyperparams"].get("normalize"):
        assert (folder / "vecnormalize.npz").is_file()
    assert not (folder / "vecnormalize.pkl").exists()  # loading never needs the pickle
    card = pt.model_card(name)
    header, body = split_front_matter(card)
    assert body.startswith(f"# {name}: ") and header["library_name"] == "stable-baselines3"
    assert card == pt.card_with_front_matter(name)  # the header is the card's own table
    metrics = pt.card_metrics(card)
    headline = "whole loops" if cfg["env"].startswith("UCPR-Masts") else "RMS err [mm]"
    assert {headline, "success rate"} <= set(metrics)
    for section in ("## Training", "## How to reproduce"):
        assert section in card


def test_ucpr_pretrained_lists_and_prints_cards(capsys):
    assert ucpr_main(["pretrained"]) == 0
    out = capsys.readouterr().out
    assert [line.split()[0] for line in out.splitlines()] == [f"pretrained:{n}" for n in SHIPPED]
    if SHIPPED:
        assert ucpr_main(["pretrained", "--card", f"pretrained:{SHIPPED[0]}"]) == 0
        assert capsys.readouterr().out == pt.model_card(SHIPPED[0])
        assert ucpr_main(["pretrained", "--card", SHIPPED[0]]) == 0
        assert capsys.readouterr().out == pt.model_card(SHIPPED[0])
    assert ucpr_main(["pretrained", "--card", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "unknown pretrained agent pretrained:nope; available:" in err


def test_evaluate_unknown_pretrained_exits_2(tmp_path, capsys):
    from ucpr_gym.cli.evaluate import main

    out = tmp_path / "eval"
    code = main(["--env", "UCPR-v0", "--model", "pretrained:UCPR-v9", "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "available: " in err
    assert not out.exists()


@pytest.mark.skipif("UCPR-v0" not in SHIPPED, reason="pretrained:UCPR-v0 not shipped")
def test_evaluate_pretrained_one_episode(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from ucpr_gym.cli.evaluate import main

    argv = ["--env", "UCPR-v0", "--model", "pretrained:UCPR-v0", "--baselines", "none"]
    assert main([*argv, "--episodes", "1", "--out", str(tmp_path)]) == 0
    table = (tmp_path / "results.md").read_text()
    assert "| pretrained:UCPR-v0 | 1 |" in table


@pytest.mark.skipif("UCPR-v0" not in SHIPPED, reason="pretrained:UCPR-v0 not shipped")
def test_resume_pretrained(tmp_path, capsys):
    """A shipped agent resumes with its config; without it (a residual on a controller, 16
    frames, resumed as a plain policy) the command refuses in one line and names the config."""
    pytest.importorskip("stable_baselines3")
    import yaml

    from ucpr_gym.cli.train import main

    cfg = yaml.safe_load((pt.pretrained_dir("UCPR-v0") / "config.yml").read_text())
    argv = ["--env", "UCPR-v0", "--algo", "ppo", "--resume", "pretrained:UCPR-v0", "-n", "64"]
    argv += ["--n-envs", "1", "--eval-freq", "0", "--no-progress", "-f", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and f"pass the run's config (--config {cfg['config']})" in err
    assert not (tmp_path / "ppo").exists()
    assert main([*argv, "--config", str(REPO / cfg["config"])]) == 0
    run = tmp_path / "ppo" / "UCPR-v0_1"
    assert (run / "model.zip").is_file()
    assert "pretrained/UCPR-v0/model.zip" in (run / "config.yml").read_text()
    assert main([*argv[:5], "pretrained:nope", *argv[6:]]) == 2
    assert "available:" in capsys.readouterr().err
    assert not (tmp_path / "ppo" / "UCPR-v0_2").exists()


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_card_row_reproduces(name, tmp_path, capsys):
    """The card's held-out metrics come back from the command the card gives."""
    pytest.importorskip("stable_baselines3")
    import yaml

    from ucpr_gym.cli.evaluate import main

    env = yaml.safe_load((pt.pretrained_dir(name) / "config.yml").read_text())["env"]
    masts = env.startswith("UCPR-Masts")
    argv = ["--env", env, "--model", f"pretrained:{name}", "--baselines", "none"]
    episodes = "200" if masts else "20"  # the test split's 200 layouts; 20 held-out seeds
    assert main([*argv, "--episodes", episodes, "--out", str(tmp_path)]) == 0
    card = pt.card_metrics(pt.model_card(name))
    got = pt.card_metrics("## Metrics\n\n" + metrics_table(tmp_path / "episodes.csv", argv[3]))
    if masts:  # rates over 200 episodes: within one episode either way
        for metric in ("collision-free", "whole loops", "success rate"):
            assert got[metric][0] == pytest.approx(card[metric][0], abs=0.006), metric
        assert got["min clearance [mm]"][0] == pytest.approx(
            card["min clearance [mm]"][0], rel=0.02
        )
        return
    for metric in ("RMS err [mm]", "max err [mm]", "return", "success rate"):
        assert got[metric][0] == pytest.approx(card[metric][0], rel=0.01, abs=1e-3), metric


def test_front_matter_carries_every_metric_with_its_interval():
    metrics = {"RMS err [mm]": (0.3, 0.2, 0.4), "success rate": (1.0, 1.0, 1.0)}
    header = front_matter(metrics, "UCPR-v0", "ppo")
    assert header["tags"][0] == "UCPR-v0" and header["model-index"][0]["name"] == "PPO-UCPR-v0"
    (result,) = header["model-index"][0]["results"]
    assert result["dataset"] == {"name": "UCPR-v0", "type": "UCPR-v0"}
    got = {
        m["name"]: (m["value"], m["args"]["ci95_low"], m["args"]["ci95_high"])
        for m in result["metrics"]
    }
    assert got == metrics
    assert [m["type"] for m in result["metrics"]] == ["rms_err_mm", "success_rate"]
    card = "# UCPR-v0-x: a test agent, 0.3 mm RMS\n\nbody\n"
    once = with_front_matter(card, header)
    assert once.startswith("---\n") and split_front_matter(once) == (header, card)
    assert with_front_matter(once, header) == once  # replaced, not stacked
    assert pt.card_headline(once) == "a test agent, 0.3 mm RMS"


@pytest.mark.parametrize(
    ("card", "match"),
    [("---\nlibrary_name: x\n# no end\n", "never closed"), ("---\n- a list\n---\n", "mapping")],
)
def test_bad_front_matter_is_refused(card, match):
    with pytest.raises(ValueError, match=match):
        split_front_matter(card)
