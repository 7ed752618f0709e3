"""What the UCPR-v0 oracle's knowledge is worth, group by group, and what knowing only the mast
calibration gives a feedback controller.

    python scripts/ucpr_oracle_knowledge.py [--seeds 5000-5019]

The ``oracle`` is pure feedforward planned for the episode's true draw
(:mod:`ucpr_gym.baselines.oracle`). Each row below makes it forget one group of that draw
(:data:`~ucpr_gym.baselines.oracle.KNOWLEDGE`: the robot's payload, cable stiffness and
damping and winch lag; the mast angle offsets; the mast height offsets; the winch vibration),
planning it at its nominal value instead, and reports the RMS tracking error and the tension
ripple on PyBullet. Two feedback rows follow: the ``cascade`` (knows nothing) and the
cascade with the *calibration feedforward* — the change along the path of the oracle's
correction planned for the nominal robot with the true mast offsets, δ_cal,k − δ_cal,0,
added to the cascade's target (its warm start already takes the first error). That row is
privileged too: it is what a policy that identified the six mast offsets exactly, and kept
the cascade's feedback for the rest, would score.

Mean and 95 % bootstrap interval over the episodes; validation seeds only (never the
held-out 10000+).
"""

from __future__ import annotations

import argparse
from typing import Any

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.baselines.oracle import OracleFeedforward, forget, oracle_corrections
from ucpr_gym.baselines.tracking import CascadeController
from ucpr_gym.evaluation import evaluate
from ucpr_gym.training.intervals import mean_ci

#: (row label, groups the oracle forgets).
ORACLE_ROWS = (
    ("oracle (knows everything)", ()),
    ("oracle without the winch vibration", ("vibration",)),
    ("oracle without the mast angle offsets", ("mast_angle",)),
    ("oracle without the robot (payload, cable, lag)", ("robot",)),
    ("oracle with only the mast calibration", ("robot", "vibration")),
    ("oracle without the mast height offsets", ("mast_height",)),
)


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    seeds = list(range(int(lo), int(hi or lo) + 1))
    if not seeds or seeds[-1] >= 10_000:
        raise SystemExit(f"--seeds must be a range of validation seeds below 10000, got {text!r}")
    return seeds


class CalibratedCascade(CascadeController):
    """The cascade plus the calibration feedforward δ_cal,k − δ_cal,0 (module docstring);
    privileged: it reads the episode's mast offsets from the env it is bound to."""

    def __init__(self, *args: Any, **kwargs: Any):
        kwargs.setdefault("name", "cascade + calibration feedforward")
        super().__init__(*args, **kwargs)
        self._ff: np.ndarray | None = None
        self._k = 0

    def reset(self, mask: np.ndarray | None = None) -> None:
        super().reset(mask)
        if self.env is not None and mask is None:
            env = self.env
            delta = oracle_corrections(env, forget(env.domain, env.nominal, ("robot", "vibration")))
            self._ff, self._k = delta - delta[0], 0

    def act_batch(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        if self._ff is None:
            raise RuntimeError("bind the controller with for_env and reset it after env.reset")
        self._k = min(self._k + 1, len(self._ff) - 1)  # the step this action is for
        return super().act_batch(obs, info)

    def _actions_towards(self, target_m: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return super()._actions_towards(target_m + self._ff[self._k], info)


def _row(label: str, result: Any) -> str:
    rms = mean_ci(result.values("rms_error_m") * 1e3)
    ripple = mean_ci(result.values("tension_ripple_n_s"))
    slack = int(result.values("slack_events").sum())
    return (
        f"| {label} | {rms[0]:.4f} [{rms[1]:.4f}, {rms[2]:.4f}] | "
        f"{ripple[0]:.1f} [{ripple[1]:.1f}, {ripple[2]:.1f}] | {slack} |"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="5000-5019", help="validation seeds, e.g. 5000-5019")
    args = parser.parse_args(argv)
    seeds = _seeds(args.seeds)
    print(f"UCPR-v0 defaults, PyBullet, seeds {seeds[0]}-{seeds[-1]} ({len(seeds)} episodes)")
    print("| policy | RMS err [mm] | ripple RMS dT/dt [N/s] | slack |")
    print("|---|---|---|---|")
    policies = [
        lambda env, label=label, groups=groups: OracleFeedforward(env, label, forget=groups)
        for label, groups in ORACLE_ROWS
    ] + [CascadeController.for_env, CalibratedCascade.for_env]
    for policy_of in policies:
        env = gym.make("UCPR-v0")  # the privileged policies are bound to theirs
        policy = policy_of(env)
        print(_row(policy.name, evaluate(lambda env=env: env, policy, seeds)), flush=True)


if __name__ == "__main__":
    main()
