"""The evaluation callback of ``ucpr train``: SB3's EvalCallback that also logs the task metrics
of its evaluation episodes.

:class:`TaskMetricsEvalCallback` sums each evaluation episode's step infos with the evaluation
loop's :class:`~ucpr_gym.evaluation.loop.InfoAccumulator` (the same definitions as
``ucpr evaluate``) and records the mean over the episodes of one evaluation through SB3's
``logger.record`` as ``eval/<metric>`` (:data:`LOGGED`: RMS tracking error, slack events,
tension ripple; on the masts envs also collisions, the minimum cable–obstacle clearance and
the slack steps), next to SB3's own ``eval/mean_reward`` and ``eval/success_rate`` (the
envs' ``is_success``). They reach every output of the run's logger: TensorBoard (``tb/``)
and, with ``-v 1``, stdout.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import EvalCallback

from ucpr_gym.evaluation.loop import InfoAccumulator

__all__ = ["LOGGED", "MASTS_LOGGED", "TaskMetricsEvalCallback"]
#: The metrics logged for every env (each env's step info carries them).
LOGGED = ("rms_error_m", "slack_events", "tension_ripple_n_s")
#: Logged too when the step infos carry the obstacle keys (the masts envs).
MASTS_LOGGED = ("collisions", "min_clearance_m", "slack_steps")


class TaskMetricsEvalCallback(EvalCallback):
    """:class:`~stable_baselines3.common.callbacks.EvalCallback` that also records the task
    metrics of its evaluation episodes (module docstring); same arguments."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._running: dict[int, InfoAccumulator] = {}
        self._episodes: list[dict[str, Any]] = []
        self._masts = False

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        """Called by ``evaluate_policy`` for every env and step: SB3's success count, then
        this step's info into its episode; at an episode's end, record the running means."""
        super()._log_success_callback(locals_, globals_)
        info, i = locals_["info"], int(locals_["i"])
        if "tracking_error_m" not in info:
            return
        self._masts = self._masts or "n_collisions" in info
        self._running.setdefault(i, InfoAccumulator()).add(info)
        if not locals_["done"]:
            return
        self._episodes.append(self._running.pop(i).metrics())
        keys = LOGGED + (MASTS_LOGGED if self._masts else ())
        for key in keys:
            self.logger.record(f"eval/{key}", float(np.mean([e[key] for e in self._episodes])))

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self._running, self._episodes = {}, []  # a new evaluation starts
        return super()._on_step()
