"""``UCPR-Masts-v1`` as a native Gymnasium ``VectorEnv``: N robots, one decision per step.

The physics of all sub-envs is one :class:`~ucpr_gym.batched.physics.BatchedUcpr`; a
``step`` runs the decision's control steps (``control_hz / decision_hz``) on the whole batch
with the targets held, as :class:`~ucpr_gym.envs.masts.v1.UcprMastsV1Env` does for one robot:
the winch feedforward with moving masts batched
(:class:`~ucpr_gym.envs.masts.feedforward.BatchedMastFeedforward`), the cable-obstacle
clearance of every robot in its own scene in one call, deferred where a bound shows that no
cable can touch (:mod:`ucpr_gym.masts.batch_clearance`), the reward terms, the episode end
and the observation from the single env's task functions (:mod:`ucpr_gym.envs.masts.task_v1`).
Per sub-env stay: its Generator (the bank draw, the domain, a decision's sensor noise drawn
at once, as the single env draws them) and the decision features' clearance search (its own
obstacles).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from ucpr_gym.envs import episode
from ucpr_gym.envs.masts.feedforward import BatchedMastFeedforward
from ucpr_gym.envs.masts.task_v1 import OBS_CLEARANCE_CAP_M
from ucpr_gym.envs.masts.v1 import UcprMastsV1Env
from ucpr_gym.envs.masts.vector_v0 import UcprMastsVectorEnv
from ucpr_gym.envs.tracking.vector import check_actions
from ucpr_gym.masts.batch_clearance import BatchedDecisionClearance, ObstacleRows
from ucpr_gym.masts.scenario_bank import MAX_OBSTACLES
from ucpr_gym.model.kinematics import attachment_offsets

__all__ = ["UcprMastsV1VectorEnv"]


class UcprMastsV1VectorEnv(UcprMastsVectorEnv):
    """``UCPR-Masts-v1`` for N robots at once, equal to N ``gymnasium.make("UCPR-Masts-v1")``.

    Spaces, ``autoreset_mode`` (default ``NEXT_STEP``), seeding, bad input and the keywords
    as :class:`~ucpr_gym.envs.masts.vector_v0.UcprMastsVectorEnv`, with every keyword of
    :class:`~ucpr_gym.envs.masts.v1.UcprMastsV1Env` and its checks; ``max_episode_steps``
    counts decisions (``step`` calls), as ``gymnasium.make``'s ``TimeLimit`` does.
    ``reset(options=...)`` takes the single env's ``obstacles``, ``bank_index`` and
    ``randomization`` (applied to every sub-env) and ``reset_mask``; ``info`` is the single
    env's (the decision's entries, ``bank_index`` at reset). Rendering is not supported.
    """

    metadata = {"render_modes": [], "render_fps": 2, "autoreset_mode": AutoresetMode.NEXT_STEP}
    env_id = "UCPR-Masts-v1"
    single_env_cls = UcprMastsV1Env

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ):
        super().__init__(num_envs, max_episode_steps, autoreset_mode, **kwargs)
        env, n = self.env, self.num_envs
        self.metadata = {**self.metadata, "render_fps": env.decision_hz}
        self.steps_per_decision, self.decision_steps = env.steps_per_decision, env.decision_steps
        self.horizon = env._horizon
        self.rows = ObstacleRows(n, MAX_OBSTACLES)
        self.lazy = BatchedDecisionClearance(n, env.safe_clearance_m)
        self.attach = np.zeros((n, 3, 3))  # attachment offsets of each sub-env's robot
        self.decisions = np.zeros(n, dtype=np.int64)
        self.bank_index = np.full(n, -1, dtype=np.int64)
        self.target_clearance, self.target_margin = np.zeros((n, 3)), np.zeros((n, 3))

    # --- reset -------------------------------------------------------------------------------

    def _make_feedforward(self, n: int) -> BatchedMastFeedforward:
        return BatchedMastFeedforward(self.env._feedforward, n)

    def _reset_feedforward(self, mask: np.ndarray) -> None:
        self._feedforward.reset(mask)

    def _checked_options(self, options: dict[str, Any]) -> dict[str, Any]:
        options = super()._checked_options(options)
        if "bank_index" in options:  # checked now, so that a bad one changes nothing
            self.env._episode_obstacles(options, None)
        return options

    def _episode_obstacles(self, i: int, options: dict[str, Any], rng: np.random.Generator):
        obstacles = self.env._episode_obstacles(options, rng)
        self.bank_index[i] = self.env._bank_index
        self.rows.set_row(i, obstacles)
        return obstacles

    def _reset_envs(self, mask: np.ndarray, options: dict[str, Any]) -> dict[str, Any]:
        info = super()._reset_envs(mask, options)
        self.decisions[mask] = 0
        self.target[mask] = 0.0  # the set-points start on their (nominal) targets
        self._update_features(mask)
        info["bank_index"] = self.bank_index.copy()
        return info

    def _read(self, state, mask: np.ndarray, first: bool) -> None:
        super()._read(state, mask, first)
        if first:  # a reset: the clearance just computed is the reference of the bounds
            for i in np.flatnonzero(mask):
                self.attach[i] = attachment_offsets(self.physics.robots[i])
            self.lazy.reset(mask)
            self.lazy.computed(mask, state.p_m, state.pulley_m, self.clearance)

    # --- step: one decision ------------------------------------------------------------------

    def step(self, actions):
        """One decision of every sub-env; those that end are reset as ``autoreset_mode`` says."""
        self._check_open()
        if not self._started:
            raise RuntimeError("call reset() before step()")
        a = check_actions(actions, self.action_space.shape)
        task, n, spd = self.task, self.num_envs, self.steps_per_decision
        restart = self.autoreset.begin()
        live = ~restart
        self.k[restart] = 0  # stepped from step 0 (their draws are not made), then reset
        self.target = target = task.targets(a)
        self.physics.set_mast_targets(task.sim_targets(target, self.offset))
        z = np.zeros((n, spd, 4, 3))
        drawn = {}
        for i in np.flatnonzero(live):  # a decision's sensor noise at once, per Generator
            drawn[i] = self._rngs[i].bit_generator.state
            z[i] = self._rngs[i].standard_normal((spd, 4, 3))
        noise = self.sigma[:, None, :, None] * z
        run = _Decision(n, spd)
        active = live.copy()
        for j in range(spd):
            self._control_step(j, a, target, noise[:, j], active, run)
            active &= ~(run.terminated[j] | run.truncated[j])
            if not active.any():
                break
        for i, state in drawn.items():  # an episode that ended: draw only what was read
            used = run.steps[i]
            if used < spd:
                self._rngs[i].bit_generator.state = state
                self._rngs[i].standard_normal((used, 4, 3))
        return self._finish(a, target, restart, run)

    def _control_step(self, j, a, target, noise, active, run) -> None:
        """Control step ``j`` of the decision for the ``active`` sub-envs (the others are
        stepped too, their results left unread)."""
        task, ph = self.task, self.physics
        self.k[active] += 1
        k = self.k
        cmd = self._feedforward.command(k, target if j == 0 else None, self.masts)
        amp, freq, phase = self.vib
        cmd = cmd + amp * np.sin(2 * np.pi * freq * (k * self.dt)[:, None] + phase)
        events = ph.step(cmd, self.n_substeps, interpolate=True)
        if not (events.finite | ~active).all():
            bad = int(np.flatnonzero(~(events.finite | ~active))[0])
            raise RuntimeError(f"the simulation of sub-env {bad} diverged at step {k[bad]}")
        state = ph.state(efforts=False)
        rows = active
        true = np.concatenate([state.mast_angle_rad, state.mast_height_m], axis=1)
        reading = true + np.concatenate([noise[:, 2], noise[:, 3]], axis=1)
        self.meas_t[rows] = (state.tension_n + noise[:, 0])[rows]
        self.meas_p[rows] = (state.p_m + noise[:, 1])[rows]
        self.prev_masts[rows] = self.masts[rows]
        self.masts[rows] = task.measured_masts(reading, self.offset)[rows]
        self.motion[rows] = (true - self.true_masts)[rows]
        self.true_masts[rows] = true[rows]
        # clearance: computed where a cable may touch and on the decision's last step
        b = state.p_m[:, None, :] + self.attach
        bound = self.lazy.bound(state.p_m, state.pulley_m)
        last = j == self.steps_per_decision - 1
        err = episode.tracking_error(state.p_m, self.ff.p_m[k])
        n_slack = episode.slack_count(events.slack)
        slack_run = episode.next_slack_run(self.slack_run, n_slack)
        # a step's end without its collision (a collision needs a computed clearance)
        ends = task.terminated(events.overload, slack_run, err, 0) | task.truncated(k, False)
        exact = rows & (last | (bound.min(axis=1) <= 0.0) | ends)
        value = bound.copy()
        if exact.any():
            idx = np.repeat(np.flatnonzero(exact), 3)
            cable = np.tile(np.arange(3), int(exact.sum()))
            dist = self.rows.distances(idx, b[idx, cable], state.pulley_m[idx, cable])
            value[exact] = dist.reshape(-1, 3)
            self.clearance[exact] = value[exact]
            self.lazy.computed(exact, state.p_m, state.pulley_m, value)
        n_coll = np.where(exact, np.count_nonzero(value <= 0.0, axis=1), 0)
        self.slack_run[rows] = slack_run[rows]
        self.slack_steps[rows] += (n_slack > 0)[rows]
        self.collided[rows] |= (n_coll > 0)[rows]
        terminated = task.terminated(events.overload, self.slack_run, err, n_coll) & rows
        truncated = task.truncated(k, terminated) & rows
        rate = episode.tension_rate(state.tension_n, self.prev_tension, self.dt)
        self.prev_tension[rows] = state.tension_n[rows]
        self.prev_action[rows] = a[rows]
        run.record(j, rows, state, events, b, value, exact, n_coll, err, rate, n_slack, self.motion)
        run.terminated[j], run.truncated[j] = terminated, truncated

    def _finish(self, a, target, restart, run):
        """The decision's return (autoreset as the mode says) from its control steps."""
        task, n = self.task, self.num_envs
        ran = run.ran
        exact = np.repeat(run.exact[..., None], 3, axis=2)
        clear, low = self.lazy.resolve(run.value, exact, ran, (run.b, run.pulley), self.rows)
        terms = task.reward_terms(clear, run.n_coll, run.err, run.tension_min, run.motion)
        terminated_t = run.terminated
        rewards, terms = task.reward(terms, terminated_t)
        total = np.zeros(n)
        for j in range(run.used):
            total += np.where(ran[j], rewards[j], 0.0)
        last = np.maximum(run.steps - 1, 0)
        rows = np.arange(n)
        terminated = terminated_t[last, rows] & ~restart
        own_truncated = run.truncated[last, rows] & ~restart
        self.decisions += 1
        truncated = own_truncated
        if self.max_episode_steps is not None:
            truncated = own_truncated | (self.decisions >= self.max_episode_steps)
        steps = np.maximum(run.steps, 1)
        k = self.k
        info = {
            "tracking_error_m": np.sqrt(run.sq_err / steps),
            "path_error_m": episode.tracking_error(run.p[last, rows], self.env._given[k]),
            "tensions_n": run.tension[last, rows],
            "tension_rate_n_s": np.sqrt(run.sq_rate / steps[:, None]),
            "n_slack": run.n_slack_sum,
            "overload": run.overload[last, rows],
            "reward_terms": {
                name: np.asarray(v[last, rows], dtype=np.float64) for name, v in terms.items()
            },
            "t_s": k * self.dt,
            "p_m": run.p[last, rows],
            "p_ref_m": self.ff.p_m[k],
            "min_clearance_m": low,
            "n_collisions": run.n_coll_sum,
            "cable_clearance_m": self.clearance.copy(),
            "mast_motion": run.abs_motion,
            "tension_margin_n": run.tension_min[last, rows].min(axis=1)
            - self.env.nominal.cable.tension_min_n,
            "k": k.copy(),
            "mast_measured": self.masts.copy(),
            "mast_target": target,
            "max_tracking_error_m": run.max_err,
            "decision_slack_steps": run.slack_steps,
            "control_steps": run.steps.copy(),
        }
        self._update_features(~restart)
        obs = self._observation()

        def success() -> dict[str, np.ndarray]:
            return {"is_success": task.is_success(own_truncated, self.collided, self.slack_steps)}

        step = (obs, total, terminated, truncated, info)
        ended = (terminated | own_truncated, self._reset_envs, self._observation)
        return self.autoreset.end(step, restart, (success, ended[0]), *ended[1:])

    # --- observation -------------------------------------------------------------------------

    def _update_features(self, mask: np.ndarray) -> None:
        """The decision features of the sub-envs of ``mask`` (their targets, the reference
        over the next decision): the single env's task functions."""
        env, task = self.env, self.task
        slices = task.layout.slices
        idx = np.minimum(self.k[:, None] + self.horizon, self.episode_steps)
        if "target_clearance" in slices:
            for i in np.flatnonzero(mask):
                self.target_clearance[i] = task.target_clearance(
                    env.nominal,
                    self.obstacles[i],
                    self.ff.p_m[idx[i]],
                    self.target[i],
                    OBS_CLEARANCE_CAP_M,
                )
        if "target_tension_margin" in slices and mask.any():
            self.target_margin[mask] = task.target_tension_margin(
                env.nominal, self.ff.p_m[idx[mask]], env._acc[idx[mask]], self.target[mask]
            )

    def _observation(self) -> np.ndarray:
        slices = self.task.layout.slices
        return self.task.observation_v1(
            super()._observation(),
            self.target_clearance if "target_clearance" in slices else None,
            self.target_margin if "target_tension_margin" in slices else None,
        )


class _Decision:
    """What the control steps of one decision recorded, per step (T, N, ...) and sums (N, ...)."""

    def __init__(self, n: int, spd: int):
        z = np.zeros
        self.used = 0
        self.ran = z((spd, n), dtype=bool)
        self.terminated, self.truncated = z((spd, n), dtype=bool), z((spd, n), dtype=bool)
        self.steps = z(n, dtype=np.int64)
        self.value, self.exact = z((spd, n, 3)), z((spd, n), dtype=bool)
        self.b, self.pulley = z((spd, n, 3, 3)), z((spd, n, 3, 3))
        self.p, self.tension, self.tension_min = z((spd, n, 3)), z((spd, n, 3)), z((spd, n, 3))
        self.overload = z((spd, n), dtype=bool)
        self.n_coll, self.err, self.motion = (
            z((spd, n), dtype=np.int64),
            z((spd, n)),
            z((spd, n, 6)),
        )
        self.sq_err, self.max_err, self.sq_rate = z(n), z(n), z((n, 3))
        self.n_slack_sum, self.n_coll_sum = z(n, dtype=np.int64), z(n, dtype=np.int64)
        self.slack_steps, self.abs_motion = z(n, dtype=np.int64), z((n, 6))

    def record(self, j, rows, state, events, b, value, exact, n_coll, err, rate, n_slack, motion):
        self.used = j + 1
        self.ran[j] = rows
        self.steps += rows
        self.value[j], self.exact[j], self.b[j], self.pulley[j] = value, exact, b, state.pulley_m
        self.p[j], self.tension[j], self.tension_min[j] = (
            state.p_m,
            state.tension_n,
            events.tension_min_n,
        )
        self.overload[j] = np.any(events.overload, axis=1)
        self.n_coll[j], self.err[j], self.motion[j] = n_coll, err, motion
        r = rows
        self.sq_err[r] += err[r] ** 2
        self.max_err[r] = np.maximum(self.max_err[r], err[r])
        self.sq_rate[r] += np.square(rate[r])
        self.n_slack_sum[r] += n_slack[r]
        self.n_coll_sum[r] += n_coll[r]
        self.slack_steps[r] += n_slack[r] > 0
        self.abs_motion[r] += np.abs(motion[r])
