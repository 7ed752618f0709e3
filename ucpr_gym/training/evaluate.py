"""Evaluate trained models and every scripted baseline on the same held-out seeds.

    ucpr evaluate --env UCPR-v0 [--model RUN_DIR_OR_ZIP ...] [--baselines all]
        [--episodes 20] [--seed 10000] --out DIR [--env-kwargs key=value ...] [--video]
        [--backend {pybullet,batched}]

(``python -m agents.evaluate ...`` in a repository checkout.)
Writes ``DIR/results.csv`` (one row per policy: mean and std of every metric),
``DIR/episodes.csv`` (one row per episode), ``DIR/results.md`` (mean ± std table) and PNG plots:
learning curves, tracking error over time, cable tensions and lengths vs the reference, and the
3-D path vs the reference (first seed). ``--video`` writes an mp4 of the first episode of each
policy. Seeds ``seed … seed+episodes−1`` (default from 10,000) are disjoint from the training
seeds of ``ucpr train``. ``--backend batched`` runs the models on the env id's batched backend
(its ``vector_entry_point``, one robot) instead of the PyBullet env; scripted baselines need
the PyBullet env.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ucpr_gym.baselines import canonical_baseline_name, scripted_baselines
from ucpr_gym.cli.command import CliError, ErrorParser, run_guarded
from ucpr_gym.evaluation import METRICS, results_markdown
from ucpr_gym.training.factory import (
    check_env_id,
    make_env_fn,
    parse_env_kwargs,
    require_extra,
)
from ucpr_gym.training.model_policy import SB3Policy, _run_files, load_model_policy
from ucpr_gym.training.native_vec import has_native_backend
from ucpr_gym.training.policy_evaluation import BATCHED, evaluate_policies, write_results
from ucpr_gym.training.pretrained import PREFIX, resolve_model_path

__all__ = ["SB3Policy", "evaluate_policies", "load_model_policy", "main"]

DEFAULT_EVAL_SEED = 10_000
DEFAULT_EPISODES = 20
#: Names of the scripted baselines of each env (``scripted_baselines(env)``, default kwargs).
BASELINE_NAMES = {
    "UCPR-v0": ("zero", "integral", "cascade"),
    "UCPR-Masts-v0": ("fixed_masts", "mast_planner"),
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
    loaded = [_run_files(p) for p in args.model]
    model_kwargs = [cfg.get("env_kwargs", {}) for _, _, cfg in loaded]
    if args.env_kwargs is None and model_kwargs and any(k != model_kwargs[0] for k in model_kwargs):
        raise CliError(
            "the models were trained with different env_kwargs; pass --env-kwargs "
            "to evaluate them on one environment"
        )
    env_kwargs = cli_kwargs if args.env_kwargs is not None else (model_kwargs or [{}])[0]
    probe = make_env_fn(env_id, env_kwargs)
    try:
        models = [load_model_policy(p, probe)[0] for p in args.model]
        seen: dict[str, int] = {}
        for m in models:  # one row per model: same-named run folders get a suffix
            seen[m.name] = seen.get(m.name, 0) + 1
            if seen[m.name] > 1:
                m.name = f"{m.name}#{seen[m.name]}"
        available = [b.name for b in scripted_baselines(probe)]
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
    policies: list[Callable[[Any], Any]] = [lambda env, m=m: m for m in models]
    policies += [
        lambda env, w=w: next(b for b in scripted_baselines(env) if b.name == w) for w in wanted
    ]
    if not policies:
        raise CliError("nothing to evaluate: give --model and/or --baselines")
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seed, args.seed + args.episodes))
    results, traces = evaluate_policies(
        env_id,
        policies,
        seeds,
        env_kwargs,
        video_dir=args.out if args.video else None,
        backend=args.backend,
    )
    write_results(args.out, results)
    from ucpr_gym.figures.evaluation import plot_evaluation

    plot_evaluation(args.out, traces, [resolve_model_path(p) for p in args.model])
    print(results_markdown(results, [m for m in METRICS if m != "steps"]))
    print(f"results: {args.out / 'results.md'}")
    return 0


def build_parser(prog: str = "ucpr evaluate") -> ErrorParser:
    """The command-line options of ``ucpr evaluate``."""
    names = "; ".join(f"{env}: {', '.join(b)}" for env, b in BASELINE_NAMES.items())
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True, help="environment id: UCPR-v0 or UCPR-Masts-v0")
    parser.add_argument(
        "--model",
        type=Path,
        action="append",
        default=[],
        help=f"a run folder, model.zip or {PREFIX}<name> (a shipped agent: `ucpr pretrained` "
        "lists them) (repeatable; default: no model, baselines only)",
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
        "--backend",
        choices=("pybullet", BATCHED),
        default="pybullet",
        help="pybullet: the single PyBullet env; batched: the env id's batched backend (its "
        "vector_entry_point), one robot",
    )
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "ucpr evaluate") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    if args.baselines is None:
        args.baselines = "none" if args.backend == BATCHED else "all"
    return run_guarded(lambda: run(args), parser.prog)


if __name__ == "__main__":
    sys.exit(main())
