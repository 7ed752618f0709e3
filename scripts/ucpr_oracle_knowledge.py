"""What the UCPR-v0 oracle's knowledge is worth, group by group, and what knowing only the mast
calibration gives a feedback controller.

    python scripts/ucpr_oracle_knowledge.py [--seeds 5000-5019]

The ``oracle`` is pure feedforward planned for the episode's true draw
(:mod:`ucpr_gym.baselines.oracle`). Each row below makes it forget one group of that draw
(:data:`~ucpr_gym.baselines.oracle.KNOWLEDGE`: the robot's payload, its cable stiffness and
damping, its winch lag, or all three; the mast angle offsets; the mast height offsets; the
winch vibration), planning it at its nominal value instead, and reports the RMS tracking error
and the tension ripple on PyBullet. Feedback rows follow: the ``cascade`` (knows nothing) and
the cascade with a *calibration feedforward* (:class:`CalibratedCascade`) — the oracle's
correction planned for the nominal robot with the true mast offsets, δ_cal,k, added to the
cascade's target: either its change along the path, δ_cal,k − δ_cal,0, with the cascade's warm
start taking the first error, or δ_cal,k itself from the first step with a smaller integrator
on the noisy motion capture (:data:`FEEDBACK_ROWS`), the same with the angle offsets known only
after a delay, and with the heights only. These rows are privileged too: what a policy that
identified the mast offsets exactly (at once or after the delay), and kept feedback for the
rest, would score.

Mean and 95 % bootstrap interval over the episodes; validation seeds only (never the
held-out 10000+).
"""

from __future__ import annotations

import argparse
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401  (registers the ids)
from ucpr_gym.baselines.oracle import OracleFeedforward, forget, oracle_corrections
from ucpr_gym.baselines.tracking import CascadeController
from ucpr_gym.evaluation.intervals import mean_ci
from ucpr_gym.evaluation.loop import evaluate
from ucpr_gym.seeds import seed_range_below_held_out

#: (row label, groups the oracle forgets).
ORACLE_ROWS = (
    ("oracle (knows everything)", ()),
    ("oracle without the winch vibration", ("vibration",)),
    ("oracle without the mast angle offsets", ("mast_angle",)),
    ("oracle without the payload", ("payload",)),
    ("oracle without the cable stiffness and damping", ("cable",)),
    ("oracle without the winch lag", ("winch_lag",)),
    ("oracle without the robot (payload, cable, lag)", ("robot",)),
    ("oracle with only the mast calibration", ("robot", "vibration")),
    ("oracle without the mast height offsets", ("mast_height",)),
)

#: The calibrated cascades' arguments (privileged rows: upper bounds, not policies). The gains
#: were picked on the default ``--seeds``: exact calibration from the first step scored 0.1318,
#: 0.1321, 0.1371, 0.1450 mm at k_i = 0.1, 0.3, 1, 2 (0.3 kept, within 0.0003 mm of the best);
#: heights only, k_i = 0.3 and 1 were tried (both rows below).
FEEDBACK_ROWS = (
    {"name": "cascade + exact calibration feedforward (warm start)"},
    {
        "name": "cascade + exact calibration from the first step, k_i = 0.3",
        "absolute": True,
        "ki": 0.3,
    },
    *(
        {
            "name": f"the same with the angles known from step {k} on ({k / 50:g} s at 50 Hz)",
            "absolute": True,
            "ki": 0.3,
            "angles_from_step": k,
        }
        for k in (25, 50, 100, 250)
    ),
    {
        "name": "the same with the mast heights only (angles unknown), k_i = 0.3",
        "absolute": True,
        "ki": 0.3,
        "unknown": ("robot", "vibration", "mast_angle"),
    },
    {
        "name": "the same with the mast heights only, k_i = 1",
        "absolute": True,
        "ki": 1.0,
        "unknown": ("robot", "vibration", "mast_angle"),
    },
)


def _seeds(text: str, flag: str = "--seeds") -> list[int]:
    return seed_range_below_held_out(text, flag)


class CalibratedCascade(CascadeController):
    """The cascade plus a calibration feedforward (module docstring); privileged: it reads the
    episode's mast offsets from the env it is bound to.

    ``absolute=False``: δ_cal,k − δ_cal,0 on top of the cascade with its warm start (which
    takes the first, noisy error); ``absolute=True``: δ_cal,k itself from the first step, so
    the start's offset comes from the calibration and the integral starts cold
    (:attr:`starts_warm`). ``unknown``: the groups of the draw the feedforward is planned
    without (default the robot and the vibration: the calibration only; add ``"mast_angle"``
    for the heights only).
    """

    def __init__(
        self,
        *args: Any,
        absolute: bool = False,
        unknown: tuple[str, ...] = ("robot", "vibration"),
        angles_from_step: int = 0,
        **kwargs: Any,
    ):
        kwargs.setdefault("name", "cascade + calibration feedforward")
        self.absolute, self.unknown = bool(absolute), tuple(unknown)
        super().__init__(*args, **kwargs)
        self.angles_from_step = int(angles_from_step)
        self._ff: np.ndarray | None = None
        self._k = 0

    @property
    def starts_warm(self) -> bool:
        """The cascade's warm start, unless the absolute feedforward supplies the start's
        offset."""
        return not self.absolute

    def reset(self, mask: np.ndarray | None = None) -> None:
        super().reset(mask)
        if self.env is not None and mask is None:
            env = self.env
            delta = oracle_corrections(env, forget(env.domain, env.nominal, self.unknown))
            if self.angles_from_step > 0:  # the heights only until the angles are "identified"
                groups = (*self.unknown, "mast_angle")
                heights = oracle_corrections(env, forget(env.domain, env.nominal, groups))
                early = np.arange(len(delta))[:, None] < self.angles_from_step
                delta = np.where(early, heights, delta)
            self._ff, self._k = (delta if self.absolute else delta - delta[0]), 0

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
    ]
    policies.append(CascadeController.for_env)
    policies += [partial(CalibratedCascade.for_env, **kw) for kw in FEEDBACK_ROWS]
    for policy_of in policies:
        env = gym.make("UCPR-v0")  # the privileged policies are bound to theirs
        policy = policy_of(env)
        print(_row(policy.name, evaluate(lambda env=env: env, policy, seeds)), flush=True)


if __name__ == "__main__":
    main()
