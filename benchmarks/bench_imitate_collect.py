"""Wall time of ``ucpr imitate``'s expert collection on both backends, side by side.

Usage: ``.venv/bin/python benchmarks/bench_imitate_collect.py [--env UCPR-Masts-v1]
[--expert mast_route] [--episodes 40] [--num-envs 16 ...] [--layouts FIRST-LAST]``.

Collects the same ``--episodes`` expert episodes (seeds 0, 1, …; with ``--layouts`` the
layouts ``ucpr imitate --layouts`` replays) with
:func:`~ucpr_gym.training.imitation.rollouts.collect` on the PyBullet env and on the id's
batched backend with each ``--num-envs``, the expert built on each env as ``ucpr imitate``
builds it (plans of revisited layouts cached). Before the timed runs, one episode (seed
9,999) runs on each backend, so that compilation and the planners' obstacle-free caches are
warm for both. Prints the wall time, episodes/s and the speed-up of each, and the largest
difference of the batched observations and expert actions from the PyBullet ones.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401 - registers the ids
from ucpr_gym.baselines import scripted_baselines
from ucpr_gym.cli.imitate import layout_range
from ucpr_gym.training.imitation.backends import make_batched
from ucpr_gym.training.imitation.distil import EXPERT_PLAN_CACHE, layout_options
from ucpr_gym.training.imitation.rollouts import collect


def _expert(env, name: str):
    expert = next(b for b in scripted_baselines(env) if b.name == name)
    if hasattr(expert, "cache_plans"):
        expert.cache_plans = EXPERT_PLAN_CACHE
    return expert


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="UCPR-Masts-v1")
    parser.add_argument("--expert", default="mast_route")
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--num-envs", type=int, nargs="+", default=[16])
    parser.add_argument("--layouts", type=layout_range, default=None)
    args = parser.parse_args()
    seeds = list(range(args.episodes))
    single = gym.make(args.env, max_episode_steps=-1)
    options = layout_options(single, args.layouts, seeds)
    warm = layout_options(single, args.layouts, [9_999])
    envs = {"pybullet": single}
    envs.update({f"batched N={n}": make_batched(args.env, {}, n) for n in args.num_envs})
    for env in envs.values():  # warm-up, not timed
        collect(env, _expert(env, args.expert), [9_999], options=warm)
    print(f"{args.env}, expert {args.expert}: {args.episodes} episodes", flush=True)
    reference, base_s = None, None
    for name, env in envs.items():
        expert = _expert(env, args.expert)
        t0 = time.perf_counter()
        data = collect(env, expert, seeds, options=options)
        wall_s = time.perf_counter() - t0
        base_s = base_s or wall_s
        line = (
            f"{name:>14}: {wall_s:7.2f} s  {args.episodes / wall_s:7.2f} episodes/s  "
            f"{base_s / wall_s:5.1f}x  ({len(data.obs)} decisions, "
            f"success {np.mean(data.successes):.2f})"
        )
        if reference is None:
            reference = data
        else:
            d_obs = float(np.abs(data.obs - reference.obs).max())
            d_act = float(np.abs(data.expert_action - reference.expert_action).max())
            line += f"  max |Δobs| {d_obs:.1e}, |Δaction| {d_act:.1e}"
        print(line, flush=True)
    for env in envs.values():
        env.close()


if __name__ == "__main__":
    main()
