"""The report of a ``ucpr tune`` study: the best trial as an ``agents.train --config`` YAML,
a CSV of every trial and Optuna's own figures (matplotlib backend).

``<run folder>/report/``: ``best_config.yaml`` (not for a ``--seeds`` study, which trains one
configuration), ``trials.csv``, ``history.png`` (optimisation history) and ``importances.png``
(parameter importances, Optuna's default evaluator PED-ANOVA; they need at least two finished
trials whose parameters differ: with fewer the figure is skipped and the report says why).
"""

from __future__ import annotations

import csv
import math
import os
import warnings
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import optuna  # noqa: E402
from optuna.trial import TrialState  # noqa: E402
from optuna.visualization import matplotlib as ovm  # noqa: E402

from ucpr_gym.config_io import dump_yaml  # noqa: E402
from ucpr_gym.training.tune.space import SearchSpace  # noqa: E402

__all__ = ["write_report"]

_COLUMNS = ("number", "state", "value", "datetime_start", "duration_s")


def _replace(path: Path, write: Any) -> None:
    """Write via a temporary file renamed over ``path`` (workers may report at once)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _trials_csv(study: Any, path: Path) -> None:
    trials = study.get_trials(deepcopy=False)
    params = sorted({k for t in trials for k in t.params})
    attrs = sorted({k for t in trials for k in t.user_attrs})
    header = [*_COLUMNS, *(f"params_{p}" for p in params), *attrs]

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            for t in trials:
                duration = None if t.duration is None else t.duration.total_seconds()
                start = None if t.datetime_start is None else t.datetime_start.isoformat()
                writer.writerow(
                    [t.number, t.state.name, t.value, start, duration]
                    + [t.params.get(p) for p in params]
                    + [t.user_attrs.get(a) for a in attrs]
                )

    _replace(path, write)


def best_config(study: Any, space: SearchSpace, n_timesteps: int) -> str:
    """The best trial's configuration as ``agents.train --config`` YAML text (with a header)."""
    best = study.best_trial
    values = {
        p.name: p.value_of(best.params[p.name]) for p in space.params if p.name in best.params
    }
    section = space.config_section(values)
    head = (
        f"# Best trial {best.number} of study {study.study_name!r} (ucpr tune): validation "
        f"{space.objective} = {best.value:.6g} after {n_timesteps} steps per trial.\n"
        f"# Base config: {space.base_path.name}; search space: {space.path.name}.\n"
        f"# Train it: ucpr train --env {space.env_id} --algo {space.algo} --config THIS_FILE\n"
    )
    return head + dump_yaml({space.env_id: section})


def _figure(path: Path, plot: Any) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Optuna marks its matplotlib plots experimental
        ax = plot()
    fig = ax.figure
    fig.set_size_inches(7, 4.5)
    fig.tight_layout()
    _replace(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def _importances(study: Any, complete: list[Any], out: Path, lines: list[str]) -> None:
    varied = [p for p in complete[0].params if len({repr(t.params.get(p)) for t in complete}) > 1]
    if len(complete) < 2 or not varied:
        why = f"{len(complete)} completed trial(s)" if len(complete) < 2 else "no parameter varied"
        lines.append(
            f"parameter importances: not computed ({why}; they need at least 2 completed "
            "trials whose parameters differ)"
        )
        return
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        imp = optuna.importance.get_param_importances(study, params=varied)
    equal = any("equal" in str(w.message) for w in caught)
    ranked = ", ".join(f"{k} {v:.2f}" for k, v in imp.items())
    note = " (too few trials to tell them apart: all equal)" if equal else ""
    lines.append(f"parameter importances (PED-ANOVA, {len(complete)} trials): {ranked}{note}")
    _figure(out / "importances.png", lambda: ovm.plot_param_importances(study, params=varied))
    lines.append(f"parameter importances: {out / 'importances.png'}")


def write_report(study: Any, space: SearchSpace, out: Path, n_timesteps: int, seeds: Any) -> str:
    """Write the report files into ``out``; returns the summary lines to print."""
    out.mkdir(parents=True, exist_ok=True)
    trials = study.get_trials(deepcopy=False)
    states = {s.name: sum(t.state == s for t in trials) for s in TrialState}
    lines = [
        f"study {study.study_name!r}: {len(trials)} trials ("
        + ", ".join(f"{n.lower()} {k}" for n, k in states.items() if k)
        + ")"
    ]
    _trials_csv(study, out / "trials.csv")
    lines.append(f"trials: {out / 'trials.csv'}")
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    if not complete:
        lines.append("no completed trial yet: no best configuration, no figures")
        return "\n".join(lines)
    _figure(
        out / "history.png",
        lambda: optuna.visualization.matplotlib.plot_optimization_history(
            study, target_name=f"validation {space.objective}"
        ),
    )
    lines.append(f"optimisation history: {out / 'history.png'}")
    if seeds is not None:
        values = [t.value for t in complete]
        mean = sum(values) / len(values)
        std = math.sqrt(sum((v - mean) ** 2 for v in values) / len(values))
        per_seed = ", ".join(f"{t.params['seed']}: {t.value:.4g}" for t in complete)
        lines.append(
            f"validation {space.objective} over {len(values)} seeds: {mean:.4g} ± {std:.2g} "
            f"(mean ± std; per seed {per_seed})"
        )
        return "\n".join(lines)
    best = study.best_trial
    text = best_config(study, space, n_timesteps)
    _replace(out / "best_config.yaml", lambda tmp: tmp.write_text(text))
    lines.append(
        f"best trial {best.number}: validation {space.objective} {best.value:.4g}; "
        f"config: {out / 'best_config.yaml'}"
    )
    _importances(study, complete, out, lines)
    return "\n".join(lines)
