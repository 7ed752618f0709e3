"""Where the cascade's UCPR-v0 tracking error comes from: one randomised factor at a time.

    python scripts/ucpr_error_budget.py [--seeds 100-109]

For the default randomisation, for none, and with only one factor of
:class:`ucpr_gym.envs.randomization.Randomization` randomised (every other at its nominal
value, sensors ideal unless the factor is the sensor noise), prints the cascade's RMS tracking
error over the whole episode and after the first 2 s (the settled start's offset removed), on
PyBullet, on tuning seeds (never the held-out 10000+). The last line is a lower bound on the
RMS error that the start's offset alone costs any policy of the env: each axis of the
correction moves at most ``max_correction_rate_m_s``, so an initial error e₀ (the true one at
the first step) decays no faster than linearly, |e₀ᵢ| − v·t, which adds Σᵢ|e₀ᵢ|³/(3v) to the
episode's integral of e².
"""

from __future__ import annotations

import argparse
from dataclasses import fields

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.baselines.tracking import CascadeController
from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.evaluation.loop import run_episode
from ucpr_gym.seeds import seed_range_below_held_out

SETTLE_S = 2.0


def _seeds(text: str, flag: str = "--seeds") -> list[int]:
    return seed_range_below_held_out(text, flag)


def _cases() -> dict[str, dict]:
    """Randomisation dicts: default, none, and each factor alone."""
    none = Randomization.none()
    names = [f.name for f in fields(Randomization)]
    nominal = {n: getattr(none, n) for n in names}
    cases: dict[str, dict] = {"default": {}, "none": nominal}
    for name in names:
        if name == "vibration_freq_hz":  # only matters with an amplitude
            continue
        only = dict(nominal, **{name: getattr(Randomization(), name)})
        if name == "vibration_amplitude_m":
            only["vibration_freq_hz"] = Randomization().vibration_freq_hz
        cases[f"only {name}"] = only
    return cases


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="100-109", help="tuning seeds, e.g. 100-109")
    args = parser.parse_args(argv)
    seeds = _seeds(args.seeds)
    print(f"cascade, seeds {seeds[0]}-{seeds[-1]}")
    print(f"{'randomisation':34s} RMS [mm]  after {SETTLE_S:g} s [mm]")
    bound = []
    for name, randomization in _cases().items():
        env = gym.make("UCPR-v0", randomization=randomization)
        ctrl = CascadeController.for_env(env)
        settle = round(SETTLE_S / env.unwrapped.dt)
        total, late = [], []
        for seed in seeds:
            trace: list[dict] = []
            metrics = run_episode(env, ctrl, seed, trace=trace)
            err = np.array([step["tracking_error_m"] for step in trace])
            total.append(metrics.rms_error_m)
            late.append(np.sqrt(np.mean(err[settle:] ** 2)))
            if name == "default":
                e0 = np.abs(trace[0]["p_m"] - trace[0]["p_ref_m"])
                base = env.unwrapped
                duration_s = base.episode_steps * base.dt
                bound.append(np.sum(e0**3) / (3 * base.max_correction_rate_m_s) / duration_s)
        env.close()
        rms = np.sqrt(np.mean(np.square(total))) * 1e3
        print(f"{name:34s} {rms:8.3f}  {np.sqrt(np.mean(np.square(late))) * 1e3:8.3f}")
    print(
        "lower bound from the start's offset alone (rate limit), default randomisation: "
        f"{np.sqrt(np.mean(bound)) * 1e3:.3f} mm"
    )


if __name__ == "__main__":
    main()
