"""Evaluate trained models and every scripted baseline on the same held-out seeds
(:func:`evaluate`; the command is ``ucpr evaluate``, :mod:`ucpr_gym.cli.evaluate`, whose
docstring describes the outputs)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ucpr_gym.baselines import canonical_baseline_name, scripted_baselines
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.leaderboard import board_rows, check_request, update_board
from ucpr_gym.evaluation.reporting import TRACKING_METRICS, results_table, write_reports
from ucpr_gym.seeds import HELD_OUT_SEED
from ucpr_gym.training.evaluate.masts import (
    bank_episodes,
    evaluation_split,
    is_masts,
    write_masts,
)
from ucpr_gym.training.evaluate.outputs import check_out, staged_output
from ucpr_gym.training.evaluate.policies import BATCHED, evaluate_policies
from ucpr_gym.training.evaluate.specs import (
    group_results,
    load_policies,
    parse_model_args,
    read_model_runs,
)
from ucpr_gym.training.sb3.environments import make_env_fn
from ucpr_gym.training.sb3.factory import check_env_id, require_extra
from ucpr_gym.training.sb3.model_policy import SB3Policy, load_model_policy
from ucpr_gym.training.sb3.native_vec import has_native_backend

__all__ = ["BASELINE_NAMES", "SB3Policy", "evaluate", "evaluate_policies", "load_model_policy"]

DEFAULT_EVAL_SEED = HELD_OUT_SEED
DEFAULT_EPISODES = 20
#: Names of the scripted baselines of each env (``scripted_baselines(env)``, default kwargs).
BASELINE_NAMES = {
    "UCPR-v0": (
        "oracle",
        "zero",
        "integral",
        "cascade",
        "calibrating_cascade",
        "identified_feedforward",
    ),
    "UCPR-Masts-v0": ("fixed_masts", "mast_planner"),
    "UCPR-Masts-v1": ("fixed_masts", "mast_planner", "mast_route"),
}


def evaluate(
    env_id: str,
    out: Path,
    models: Sequence[Sequence[str]] = (),
    baselines: str = "all",
    episodes: int = DEFAULT_EPISODES,
    seed: int = DEFAULT_EVAL_SEED,
    env_kwargs: dict[str, Any] | None = None,
    video: bool = False,
    split: str | None = None,
    backend: str = "pybullet",
    command: str = "",
    leaderboard: Path | None = None,
    policy_name: str | None = None,
    progress: bool = False,
) -> str:
    """Evaluate ``models`` (one list of ``[LABEL=]RUN`` values per policy) and the
    ``baselines`` (``all``, ``none`` or a comma list) into ``out``; returns the summary table.

    ``env_kwargs`` None: the models' env_kwargs from their config.yml (they must agree), else
    the env's defaults. Bad input raises CliError/ValueError before anything is written.
    Every output is written into a staging folder and published as ``out`` only once all of
    them are written (:mod:`ucpr_gym.training.evaluate.outputs`): a failure leaves ``out`` as
    it was.

    ``leaderboard`` (a CSV file): also add or replace each policy's row there
    (:mod:`ucpr_gym.evaluation.leaderboard`; ``policy_name`` names the row of the only
    policy), once ``out`` is published; the request is checked against the task's protocol
    before any episode runs. ``progress``: a progress bar per policy on stderr.
    """
    env_id = check_env_id(env_id)
    if backend == BATCHED and baselines not in (None, "none"):
        raise CliError("--backend batched evaluates --model only; scripted baselines need pybullet")
    if backend == BATCHED and not has_native_backend(env_id):
        raise CliError(
            f"--backend batched: {env_id} has no batched backend (no vector_entry_point)"
        )
    require_extra(("matplotlib",), "pip install 'ucpr_gym[plot]' (or the train extra)")
    if models:
        require_extra(("stable_baselines3", "torch"))
    if episodes <= 0:
        raise CliError(f"--episodes must be > 0, got {episodes}")
    for parent in (out, *out.parents):
        if parent.exists() and not parent.is_dir():
            raise CliError(f"--out {out}: {parent} is not a directory")
    check_out(out)  # before any work: the folder is replaced whole at the end
    cli_kwargs = {} if env_kwargs is None else env_kwargs
    specs = read_model_runs(parse_model_args(models))
    model_kwargs = [cfg.get("env_kwargs", {}) for mr in specs for cfg in mr.configs]
    if env_kwargs is None and model_kwargs and any(k != model_kwargs[0] for k in model_kwargs):
        raise CliError(
            "the models were trained with different env_kwargs; pass --env-kwargs "
            "to evaluate them on one environment"
        )
    env_kwargs = cli_kwargs if env_kwargs is not None else (model_kwargs or [{}])[0]
    env_kwargs = evaluation_split(env_id, split, cli_kwargs, env_kwargs)
    probe = make_env_fn(env_id, env_kwargs)
    try:
        models = load_policies(specs, probe)
        available = [b.name for b in scripted_baselines(probe)]
        split = getattr(probe.unwrapped, "split", None)
        layouts = bank_episodes(probe, episodes)  # None: no scenario bank
        masts = is_masts(probe)
    finally:
        probe.close()
    wanted = (
        available
        if (baselines or "all") == "all"
        else []
        if baselines == "none"
        else [canonical_baseline_name(w) for w in baselines.split(",")]
    )
    missing = [w for w in wanted if w not in available]
    if missing:
        raise CliError(
            f"--baselines: unknown {missing}; available: {', '.join(available)}, all, none"
        )
    policies: list[Callable[[Any], Any]] = [lambda env, m=m: m for _, ms in models for m in ms]
    record = [k == 0 for _, ms in models for k in range(len(ms))]
    policies += [
        lambda env, w=w: next(b for b in scripted_baselines(env) if b.name == w) for w in wanted
    ]
    record += [True] * len(wanted)
    if not policies:
        raise CliError("nothing to evaluate: give --model and/or --baselines")
    seeds = list(range(seed, seed + (len(layouts) if layouts else episodes)))
    if leaderboard is not None:
        check_request(
            leaderboard,
            env_id,
            env_kwargs,
            seeds,
            split,
            [mr.training_seeds for mr in specs],
            len(wanted),
            policy_name,
        )
    with staged_output(out) as stage:  # published as out only once everything is written
        results, traces = evaluate_policies(
            env_id,
            policies,
            seeds,
            env_kwargs,
            video_dir=stage if video else None,
            backend=backend,
            episode_options=layouts,
            record=record,
            progress=progress,
        )
        grouped = group_results(models, specs, results)
        meta = {
            "env_id": env_id,
            "env_kwargs": env_kwargs,
            "seeds": seeds,
            "split": split,
            "layouts": None if layouts is None else [o["bank_index"] for o in layouts],
            "backend": backend,
            "metrics": None if masts else TRACKING_METRICS,
            "command": command,
        }
        write_reports(stage, grouped, meta)
        from ucpr_gym.figures.evaluation import plot_evaluation  # optional: matplotlib

        plot_evaluation(stage, traces, grouped, meta)
        table = (
            write_masts(stage, grouped, traces, env_id, env_kwargs, seeds[0], layouts)
            if masts
            else results_table(grouped, TRACKING_METRICS)
        )
    if leaderboard is not None:
        configs = [mr.configs for mr in specs] + [()] * len(wanted)
        update_board(leaderboard, env_id, board_rows(grouped, configs, meta, policy_name))
    return table
