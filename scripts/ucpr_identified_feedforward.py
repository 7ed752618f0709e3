"""Where in a UCPR-v0 episode the tracking error is made, and what identifying the episode's
draw online is worth: ``identified_feedforward`` and its ablations beside the privileged oracle.

    python scripts/ucpr_identified_feedforward.py [--seeds 5000-5019]

``identified_feedforward`` (:mod:`ucpr_gym.baselines.identification`) plans the ``oracle``'s
feedforward every step for the draw it has identified so far (mast offsets and stretch share
by recursive least squares, the winch lag and each winch's vibration from the encoders). Rows:
``calibrating_cascade``, the ``oracle`` (privileged), the oracle without the vibration
(privileged), ``identified_feedforward``, and the same without identifying the vibration (the
ablation). Columns: the RMS tracking error over the episode, over its first second and over
the rest, the tension ripple, and for the identified rows the identified lag's error at the
end of the episode. Mean and 95 % bootstrap interval over the episodes; validation seeds
only (never the held-out 10000+). ~3 min for the 20 default seeds on an idle core.
"""

from __future__ import annotations

import argparse
from typing import Any

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.baselines.calibration import CalibratingCascade
from ucpr_gym.baselines.identification import IdentifiedFeedforward
from ucpr_gym.baselines.oracle import OracleFeedforward
from ucpr_gym.evaluation.intervals import mean_ci
from ucpr_gym.evaluation.loop import run_episode
from ucpr_gym.seeds import seed_range_below_held_out

#: The first second of an episode (50 control steps at the default 50 Hz).
FIRST_S = 1.0
#: What each episode adds to a row: the RMS errors over the episode, its first second and the
#: rest, the ripple, and the identified lag's error.
COLUMNS = ("rms", "first", "rest", "ripple", "lag")


def _policies(env: gym.Env) -> list[Any]:
    return [
        CalibratingCascade.for_env(env),
        OracleFeedforward(env, "oracle (privileged)"),
        OracleFeedforward(env, "oracle without the vibration (privileged)", ("vibration",)),
        IdentifiedFeedforward(env),
        IdentifiedFeedforward(env, "identified_feedforward without the vibration", False),
    ]


def _ci(values: list[float], digits: int) -> str:
    m, lo, hi = mean_ci(np.asarray(values, float))
    return f"{m:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def _lag_error_ms(policy: Any, env: gym.Env) -> float:
    """The identified lag's error at the episode's end (ms; NaN for the other policies): read
    from the draw here, for the report only."""
    if not isinstance(policy, IdentifiedFeedforward):
        return float("nan")
    return abs(policy.lag.lag_s - env.unwrapped.domain.robot.winch.lag_s) * 1e3


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="5000-5019", help="validation seeds, e.g. 5000-5019")
    args = parser.parse_args(argv)
    seeds = seed_range_below_held_out(args.seeds)
    env = gym.make("UCPR-v0")
    first = int(round(FIRST_S / env.unwrapped.dt))
    print(f"UCPR-v0 defaults, PyBullet, seeds {seeds[0]}-{seeds[-1]} ({len(seeds)} episodes)")
    print(
        "| policy | RMS err [mm] | first second [mm] | after it [mm] | ripple RMS dT/dt [N/s] "
        "| lag error at the end [ms] |"
    )
    print("|---|---|---|---|---|---|")
    try:
        for policy in _policies(env):
            rows: dict[str, list[float]] = {k: [] for k in COLUMNS}
            for seed in seeds:
                trace: list[dict[str, Any]] = []
                metrics = run_episode(env, policy, seed, trace=trace)
                err = np.array([t["tracking_error_m"] for t in trace]) * 1e3
                rows["rms"].append(metrics.rms_error_m * 1e3)
                rows["first"].append(float(np.sqrt(np.mean(err[:first] ** 2))))
                rows["rest"].append(float(np.sqrt(np.mean(err[first:] ** 2))))
                rows["ripple"].append(metrics.tension_ripple_n_s)
                rows["lag"].append(_lag_error_ms(policy, env))
            lag = _ci(rows["lag"], 2) if np.all(np.isfinite(rows["lag"])) else "–"
            cells = [_ci(rows[k], 4) for k in ("rms", "first", "rest")] + [_ci(rows["ripple"], 1)]
            print(f"| {policy.name} | {' | '.join(cells)} | {lag} |", flush=True)
    finally:
        env.close()


if __name__ == "__main__":
    main()
