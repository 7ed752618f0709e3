"""The leaderboard's sweeps page (``results/sweeps.md``), from the sweeps' data.

Each sweep is a space file under ``configs/tune/leaderboard/`` whose header names its study
(``--study-name NAME``, the command it was run with); the study's trials are the data file
``docs/results/sweeps/<NAME>.csv``, the ``trials.csv`` that ``ucpr tune --report`` writes. The
page has one summary row per sweep (its trials, their steps, the objective, the best, median and
worst validation value, trial wall times) and the best trial's parameters, rendered from those
files at every build, so the page cannot disagree with its data. A space whose study has no data
file yet is listed as not run.
"""

from __future__ import annotations

import csv
import re
import statistics
from dataclasses import dataclass
from pathlib import Path

import yaml

__all__ = ["PAGE", "Sweep", "sweep_page", "sweeps"]

ROOT = Path(__file__).resolve().parents[1]
SPACES = ROOT / "configs" / "tune" / "leaderboard"
DATA = ROOT / "docs" / "results" / "sweeps"
PAGE = "results/sweeps.md"
_STUDY = re.compile(r"--study-name (\S+)")
_TASKS = ("UCPR-v0", "UCPR-Masts-v1")
#: How a trial state other than COMPLETE reads on the page (RUNNING: its worker was stopped).
_STATES = {"FAIL": "failed", "PRUNED": "pruned", "RUNNING": "stopped unfinished"}
_ORDER = ("ppo", "sac", "tqc", "recurrent_ppo", "crossq")


@dataclass(frozen=True)
class Sweep:
    """One sweep: its space file, env id, algorithm, objective and trials (None: not run)."""

    space: Path
    study: str
    env_id: str
    algo: str
    objective: str
    validation: dict
    trials: tuple[dict, ...] | None

    def values(self) -> list[float]:
        """The validation values of the complete trials."""
        return [float(t["value"]) for t in self.trials or () if t["state"] == "COMPLETE"]

    def best(self) -> dict:
        """The best complete trial (lowest value, highest for a maximised objective)."""
        done = [t for t in self.trials or () if t["state"] == "COMPLETE"]
        sign = -1.0 if self.objective in ("success", "episode_return") else 1.0
        return min(done, key=lambda t: sign * float(t["value"]))


def _algo(space: Path, env_file: dict) -> str:
    section = next(iter(env_file.values()))
    return space.stem.rsplit("_", 2 if space.stem.endswith("masts_v1") else 1)[0] + (
        " (SBX)" if section.get("framework") == "sbx" else ""
    )


def sweeps(spaces: Path = SPACES, data: Path = DATA) -> list[Sweep]:
    """Every leaderboard sweep, in file order."""
    out = []
    known = set()
    for space in sorted(spaces.glob("*.yaml")):
        text = space.read_text()
        study = _STUDY.search(text)
        if study is None:
            raise ValueError(f"{space}: its header names no --study-name")
        raw = yaml.safe_load(text)
        base = yaml.safe_load((space.parent / raw["base"]).read_text())
        known.add(f"{study.group(1)}.csv")
        csv_path = data / f"{study.group(1)}.csv"
        trials = None
        if csv_path.is_file():
            with csv_path.open(newline="") as f:
                trials = tuple(csv.DictReader(f))
        out.append(
            Sweep(
                space=space,
                study=study.group(1),
                env_id=next(iter(base)),
                algo=_algo(space, base),
                objective=raw["objective"],
                validation=raw.get("validation", {}),
                trials=trials,
            )
        )
    orphans = sorted(p.name for p in data.glob("*.csv") if p.name not in known)
    if orphans:
        raise ValueError(f"{data}: {', '.join(orphans)} name(s) no study of {spaces}")
    return sorted(out, key=lambda s: (_TASKS.index(s.env_id), _ORDER.index(s.algo.split()[0])))


def _fmt(value: float, objective: str) -> str:
    if objective.endswith("_m"):
        return f"{value * 1e3:.3g} mm"
    return f"{value:.3g}"


def _summary_row(s: Sweep) -> str:
    space = f"`{s.space.name}`"
    n = s.validation.get("episodes", 5)
    if s.env_id == "UCPR-Masts-v1":
        val = f"{n} layouts of the validation split"
    else:
        val = f"seeds {s.validation.get('seed', 5000)}–{s.validation.get('seed', 5000) + n - 1}"
    if s.trials is None:
        return f"| {s.env_id} | {s.algo} | {space} | `{s.study}` | not run | | | {val} | | | | |"
    states = [t["state"] for t in s.trials]
    done = s.values()
    steps = sorted({int(t["n_timesteps_trained"]) for t in s.trials if t["n_timesteps_trained"]})
    durations = [float(t["duration_s"]) for t in s.trials if t["state"] == "COMPLETE"]
    workers = len({t["worker"] for t in s.trials})
    best = s.best()
    counts = f"{states.count('COMPLETE')} complete" + "".join(
        f", {states.count(k)} {_STATES.get(k, k.lower())}"
        for k in sorted(set(states) - {"COMPLETE"})
    )
    return (
        f"| {s.env_id} | {s.algo} | {space} | `{s.study}` | {counts} | "
        f"{steps[0]:,}–{steps[-1]:,} | {s.objective} | {val} | "
        f"{_fmt(float(best['value']), s.objective)} (#{best['number']}) | "
        f"{_fmt(statistics.median(done), s.objective)} | "
        f"{_fmt(min(done) if s.objective.endswith('_m') else max(done), s.objective)}"
        f"–{_fmt(max(done) if s.objective.endswith('_m') else min(done), s.objective)} | "
        f"{statistics.median(durations):.0f} s × {len(durations)} on {workers} workers |"
    )


def _best_params(s: Sweep) -> list[str]:
    best = s.best()
    params = {k[len("params_") :]: v for k, v in best.items() if k.startswith("params_") and v}
    lines = [f"### {s.env_id}, {s.algo}: trial {best['number']} of `{s.study}`", ""]
    lines += ["| parameter | value |", "|---|---|"]
    for name, value in params.items():
        try:
            shown = f"{float(value):.4g}"
        except ValueError:
            shown = value
        lines.append(f"| `{name}` | {shown} |")
    return lines + [""]


def sweep_page(all_sweeps: list[Sweep] | None = None) -> str:
    """The Markdown of the sweeps page."""
    all_sweeps = sweeps() if all_sweeps is None else all_sweeps
    lines = [
        "# Sweeps of the leaderboard's learners",
        "",
        "Generated at build time from the space files (`configs/tune/leaderboard/`) and the",
        "trials of each study (`docs/results/sweeps/<study>.csv`, the `trials.csv` of",
        "`ucpr tune --report`). Every trial trains on training seeds below 5000 (UCPR-Masts-v1:",
        "the train split) and is scored on validation seeds 5000+ (UCPR-Masts-v1: the validation",
        "split); the leaderboard's held-out seeds and test layouts are never seen. How the winners",
        "were then trained and evaluated: [Standard learners](learners.md).",
        "",
        "| task | learner | space | study | trials | steps per trial | objective | validation "
        "episodes | best (trial) | median | range | trial wall time (median) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [_summary_row(s) for s in all_sweeps] + ["", "## The winners' parameters", ""]
    for s in all_sweeps:
        if s.trials is not None:
            lines += _best_params(s)
    return "\n".join(lines).rstrip() + "\n"
