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
import csv
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ucpr_gym.baselines import scripted_baselines
from ucpr_gym.cli.command import CliError, ErrorParser, run_guarded
from ucpr_gym.evaluation import METRICS, EvaluationResult, results_markdown, run_episode
from ucpr_gym.training.factory import (
    ALGOS,
    algo_class,
    check_env_id,
    make_controller,
    make_env_fn,
    parse_env_kwargs,
    require_extra,
)
from ucpr_gym.training.native_vec import BatchedEnvView, has_native_backend

__all__ = ["SB3Policy", "evaluate_policies", "load_model_policy", "main"]

DEFAULT_EVAL_SEED = 10_000
DEFAULT_EPISODES = 20
#: Names of the scripted baselines of each env (``scripted_baselines(env)``, default kwargs).
BASELINE_NAMES = {
    "UCPR-v0": ("zero", "pid", "cascade"),
    "UCPR-Masts-v0": ("fixed_masts", "mast_planner"),
}
BATCHED = "batched"


class SB3Policy:
    """A saved SB3 model (with its VecNormalize statistics) behind the baseline interface.

    ``base``: the scripted controller the model was trained as a residual on (its action is
    added, as in :class:`ucpr_gym.envs.wrappers.ResidualOnController`).
    """

    def __init__(
        self,
        name: str,
        model: Any,
        obs_rms: Any = None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        base: Any = None,
    ):
        self.name, self.model, self.base = name, model, base
        self._rms, self._clip, self._eps = obs_rms, clip_obs, epsilon

    def reset(self) -> None:
        """MLP policies are stateless; a base controller is reset."""
        if self.base is not None:
            self.base.reset()

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self._rms is None:
            return obs
        z = (obs - self._rms.mean) / np.sqrt(self._rms.var + self._eps)
        return np.clip(z, -self._clip, self._clip).astype(np.float32)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        action, _ = self.model.predict(self.normalize(obs), deterministic=True)
        if self.base is not None:
            action = np.clip(self.base.act(obs, info) + action, -1.0, 1.0)
        return np.asarray(action, dtype=np.float32)


def _run_files(path: Path) -> tuple[Path, Path | None, dict[str, Any]]:
    path = Path(path)
    model = path / "model.zip" if path.is_dir() else path
    if not model.is_file():
        raise CliError(f"--model: no model at {model}")
    cfg_file = model.parent / "config.yml"
    cfg = yaml.safe_load(cfg_file.read_text()) if cfg_file.is_file() else {}
    norm = model.parent / "vecnormalize.pkl"
    return model, norm if norm.is_file() else None, cfg or {}


def load_model_policy(path: Path, env: Any, name: str | None = None) -> tuple[SB3Policy, dict]:
    """Load a run folder or model.zip; checks its spaces against ``env``."""
    import pickle

    model_file, norm_file, cfg = _run_files(path)
    algos = [cfg["algo"]] if cfg.get("algo") in ALGOS else list(ALGOS)
    model = None
    for algo in algos:
        try:
            model = algo_class(algo).load(str(model_file), device="cpu")
            break
        except (CliError, ValueError, KeyError, RuntimeError):
            continue
    if model is None:
        raise CliError(f"--model: {model_file} is not a model of {', '.join(algos)}")
    base = env.unwrapped
    if model.observation_space != base.observation_space or model.action_space != base.action_space:
        raise CliError(
            f"--model {model_file}: trained on spaces {model.observation_space} / "
            f"{model.action_space}, but the env has {base.observation_space} / "
            f"{base.action_space}"
        )
    rms, clip = None, 10.0
    if norm_file is not None:
        with open(norm_file, "rb") as fh:
            vecnorm = pickle.load(fh)
        if vecnorm.norm_obs:
            rms, clip = vecnorm.obs_rms, vecnorm.clip_obs
    base_name = cfg.get("residual_on")
    base = make_controller(base_name, env) if base_name else None
    algo_label = (
        "bc" if str(cfg.get("method", "")).startswith("bc") else cfg.get("algo", "model")
    ) + (f"+{base_name}" if base_name else "")
    stem = "" if Path(model_file).name == "model.zip" else f"/{Path(model_file).stem}"
    label = name or f"{algo_label}:{Path(model_file).parent.name}{stem}"
    return SB3Policy(label, model, rms, clip, base=base), cfg


def evaluate_policies(
    env_id: str,
    policies: list[Callable[[Any], Any]],
    seeds: Sequence[int],
    env_kwargs: dict[str, Any],
    video_dir: Path | None = None,
    backend: str = "pybullet",
) -> tuple[list[EvaluationResult], dict[str, list[dict]]]:
    """Every policy on the same seeds; the first seed's step infos per policy for plots.

    ``policies`` are factories ``env -> policy``: a scripted baseline may bind to the env it
    runs in (the mast planner reads the scene from it), so each is built on a fresh env.
    With ``video_dir`` the first episode of each policy is also written as an mp4.
    ``backend="batched"`` runs them on the env id's batched backend (one robot).
    """
    results, traces = [], {}
    kwargs = {**env_kwargs, "render_mode": "rgb_array"} if video_dir is not None else env_kwargs
    for factory in policies:
        env = BatchedEnvView(env_id, kwargs) if backend == BATCHED else make_env_fn(env_id, kwargs)
        try:
            policy = factory(env)
            episodes = []
            for k, seed in enumerate(seeds):
                trace = [] if k == 0 else None
                frames = [] if k == 0 and video_dir is not None else None
                episodes.append(run_episode(env, policy, seed, trace=trace, frames=frames))
                if trace is not None:
                    traces[policy.name] = trace
                if frames:
                    _write_video(
                        video_dir / f"{_safe(policy.name)}.mp4",
                        frames,
                        int(round(1 / env.unwrapped.dt)),
                    )
        finally:
            env.close()
        results.append(EvaluationResult(policy.name, tuple(episodes)))
    return results, traces


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _write_video(path: Path, frames: list[np.ndarray], fps: int) -> None:
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise CliError(
            "--video needs imageio and imageio-ffmpeg (pip install 'ucpr_gym[video]')"
        ) from None
    imageio.mimsave(path, frames, fps=fps, macro_block_size=1)


def write_results(out: Path, results: list[EvaluationResult]) -> None:
    """results.csv (per policy), episodes.csv (per episode), results.md (mean ± std)."""
    rows = [r.summary() for r in results]
    with open(out / "results.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    eps = [row for r in results for row in r.as_rows()]
    with open(out / "episodes.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(eps[0]))
        writer.writeheader()
        writer.writerows(eps)
    (out / "results.md").write_text(results_markdown(results))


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
        else args.baselines.split(",")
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

    plot_evaluation(args.out, traces, [p for p in args.model])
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
        help="a run folder or model.zip (repeatable; default: no model, baselines only)",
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
