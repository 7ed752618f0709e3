"""Evaluate trained models and every scripted baseline on the same held-out seeds.

    ucpr evaluate --env UCPR-v0 [--model [LABEL=]RUN [RUN ...] ...] [--baselines all]
        [--episodes 20] [--seed 10000] --out DIR [--env-kwargs key=value ...] [--video]
        [--backend {pybullet,batched}] [--split {train,test}]

(``python -m agents.evaluate ...`` in a repository checkout.) Each ``--model`` is one policy
with one run folder per training seed (``model.zip`` files and ``pretrained:<name>`` work too);
``LABEL=`` on its first value names the row. Per policy and metric: the IQM across training
seeds of each seed's mean over the episodes, with a 95 % stratified-bootstrap CI across seeds
(:mod:`ucpr_gym.evaluation.intervals`); a scripted baseline or a single run folder gets the mean
with a bootstrap CI over episodes instead, and the tables say which. Writes ``DIR/results.csv``
(per policy), ``DIR/seeds.csv`` (per run), ``DIR/episodes.csv`` (per episode), ``DIR/results.md``
(env id, env kwargs, seeds, split, episodes, backend, command, the tables; with an ``oracle``
baseline the share of headroom closed) and PNG figures (:mod:`ucpr_gym.figures.evaluation`).
``--video`` writes an mp4 of the first episode of each policy. Seeds ``seed … seed+episodes−1``
(default from 10,000) are disjoint from the training seeds of ``ucpr train``. ``--backend
batched`` runs the models on the env id's batched backend (its ``vector_entry_point``, one
robot) instead of the PyBullet env; scripted baselines need the PyBullet env.

On ``UCPR-Masts-v1`` the episodes run on the ``--split`` layouts (default ``test``), one
layout per episode (:mod:`ucpr_gym.training.evaluate.masts`); ``episodes.csv`` records each
episode's ``layout`` (bank index). Masts envs also get ``masts.md`` (collision-free, whole
loops, success, min clearance, slack steps, ripple, mast travel, compute per decision, with the
same intervals) and the masts figures (clearance, mast angles and heights over time, cables and
obstacles in 3-D).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ucpr_gym.baselines import canonical_baseline_name, scripted_baselines
from ucpr_gym.cli.command import CliError, ErrorParser, run_guarded
from ucpr_gym.evaluation.reporting import TRACKING_METRICS, results_table, write_reports
from ucpr_gym.seeds import HELD_OUT_SEED
from ucpr_gym.training.evaluate.masts import (
    SPLITS,
    bank_episodes,
    evaluation_split,
    is_masts,
    write_masts,
)
from ucpr_gym.training.evaluate.policies import BATCHED, evaluate_policies
from ucpr_gym.training.evaluate.specs import (
    group_results,
    load_policies,
    parse_model_args,
    read_model_runs,
)
from ucpr_gym.training.sb3.factory import (
    check_env_id,
    make_env_fn,
    parse_env_kwargs,
    require_extra,
)
from ucpr_gym.training.sb3.model_policy import SB3Policy, load_model_policy
from ucpr_gym.training.sb3.native_vec import has_native_backend

__all__ = ["SB3Policy", "evaluate_policies", "load_model_policy", "main"]

DEFAULT_EVAL_SEED = HELD_OUT_SEED
DEFAULT_EPISODES = 20
#: Names of the scripted baselines of each env (``scripted_baselines(env)``, default kwargs).
BASELINE_NAMES = {
    "UCPR-v0": ("oracle", "zero", "integral", "cascade", "calibrating_cascade"),
    "UCPR-Masts-v0": ("fixed_masts", "mast_planner"),
    "UCPR-Masts-v1": ("fixed_masts", "mast_planner", "mast_route"),
}


def run(args: argparse.Namespace) -> int:
    env_id = check_env_id(args.env)
    if args.backend == BATCHED and args.baselines not in (None, "none"):
        raise CliError("--backend batched evaluates --model only; scripted baselines need pybullet")
    if args.backend == BATCHED and not has_native_backend(env_id):
        raise CliError(
            f"--backend batched: {env_id} has no batched backend (no vector_entry_point)"
        )
    require_extra(("matplotlib",), "pip install 'ucpr_gym[plot]' (or the train extra)")
    if args.model:
        require_extra(("stable_baselines3", "torch"))
    if args.episodes <= 0:
        raise CliError(f"--episodes must be > 0, got {args.episodes}")
    for parent in (args.out, *args.out.parents):
        if parent.exists() and not parent.is_dir():
            raise CliError(f"--out {args.out}: {parent} is not a directory")
    cli_kwargs = parse_env_kwargs(args.env_kwargs)
    specs = read_model_runs(parse_model_args(args.model))
    model_kwargs = [cfg.get("env_kwargs", {}) for mr in specs for cfg in mr.configs]
    if args.env_kwargs is None and model_kwargs and any(k != model_kwargs[0] for k in model_kwargs):
        raise CliError(
            "the models were trained with different env_kwargs; pass --env-kwargs "
            "to evaluate them on one environment"
        )
    env_kwargs = cli_kwargs if args.env_kwargs is not None else (model_kwargs or [{}])[0]
    env_kwargs = evaluation_split(env_id, args.split, cli_kwargs, env_kwargs)
    probe = make_env_fn(env_id, env_kwargs)
    try:
        models = load_policies(specs, probe)
        available = [b.name for b in scripted_baselines(probe)]
        split = getattr(probe.unwrapped, "split", None)
        layouts = bank_episodes(probe, args.episodes)  # None: no scenario bank
        masts = is_masts(probe)
    finally:
        probe.close()
    wanted = (
        available
        if (args.baselines or "all") == "all"
        else []
        if args.baselines == "none"
        else [canonical_baseline_name(w) for w in args.baselines.split(",")]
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
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seed, args.seed + (len(layouts) if layouts else args.episodes)))
    results, traces = evaluate_policies(
        env_id,
        policies,
        seeds,
        env_kwargs,
        video_dir=args.out if args.video else None,
        backend=args.backend,
        episode_options=layouts,
        record=record,
    )
    grouped = group_results(models, specs, results)
    meta = {
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "seeds": seeds,
        "split": split,
        "layouts": None if layouts is None else [o["bank_index"] for o in layouts],
        "backend": args.backend,
        "metrics": None if masts else TRACKING_METRICS,
        "command": getattr(args, "command", ""),
    }
    write_reports(args.out, grouped, meta)
    from ucpr_gym.figures.evaluation import plot_evaluation

    plot_evaluation(args.out, traces, grouped, meta)
    if masts:
        print(write_masts(args.out, grouped, traces, env_id, env_kwargs, seeds[0], layouts))
    else:
        print(results_table(grouped, TRACKING_METRICS))
    print(f"results: {args.out / 'results.md'}")
    return 0


def build_parser(prog: str = "ucpr evaluate") -> ErrorParser:
    """The command-line options of ``ucpr evaluate``."""
    names = "; ".join(f"{env}: {', '.join(b)}" for env, b in BASELINE_NAMES.items())
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument(
        "--env", required=True, help="environment id: UCPR-v0, UCPR-Masts-v0 or UCPR-Masts-v1"
    )
    parser.add_argument(
        "--model",
        nargs="+",
        action="append",
        default=[],
        metavar="[LABEL=]RUN",
        help="one policy: its run folders, one per training seed (or model.zip files, or "
        "pretrained:<name>), reported as the IQM with a 95 %% CI across them; LABEL= on the "
        "first names the row (repeatable: one policy each; default: no model, baselines only; "
        "`ucpr pretrained` lists the shipped agents)",
    )
    parser.add_argument(
        "--baselines",
        default=None,
        help=f"'all', 'none' or a comma-separated list of scripted baselines ({names}; "
        "default: all, none with --backend batched)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=DEFAULT_EPISODES,
        help="episodes per policy, on seeds seed … seed+episodes−1",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=DEFAULT_EVAL_SEED,
        help="first evaluation seed (held out: training uses seeds below it)",
    )
    parser.add_argument(
        "--out", type=Path, required=True, help="output folder (results.csv, .md, plots)"
    )
    parser.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="environment arguments, values parsed as YAML; a bare --env-kwargs evaluates "
        "every model on the env's defaults (default: the models' env_kwargs from config.yml, "
        "else the env's defaults)",
    )
    parser.add_argument(
        "--video",
        action="store_true",
        help="also write an mp4 of each policy's first episode (needs the video extra)",
    )
    parser.add_argument(
        "--split",
        choices=SPLITS,
        default=None,
        help="scenario-bank split of the layouts (UCPR-Masts-v1 only; default: test, one "
        "layout per episode)",
    )
    parser.add_argument(
        "--backend",
        choices=("pybullet", BATCHED),
        default="pybullet",
        help="pybullet: the single PyBullet env; batched: the env id's batched backend (its "
        "vector_entry_point), one robot",
    )
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "ucpr evaluate") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    args.command = shlex.join([*prog.split(), *argv])
    if args.baselines is None:
        args.baselines = "none" if args.backend == BATCHED else "all"
    return run_guarded(lambda: run(args), parser.prog)


if __name__ == "__main__":
    sys.exit(main())
