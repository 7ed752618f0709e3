"""``UCPR-Masts-v1``: the mast task with a scenario bank, its splits and decisions."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import gymnasium as gym
import numpy as np

from ucpr_gym.envs.masts.arguments_v1 import (
    DIFFICULTY,
    MastsV1Arguments,
    bank_index_option,
    load_bank_for,
)
from ucpr_gym.envs.masts.task_v1 import OBS_CLEARANCE_CAP_M, MastsV1Task
from ucpr_gym.envs.masts.v0 import DEFAULT_MAST_SPEED, UcprMastsEnv
from ucpr_gym.masts.decision_clearance import DecisionClearance
from ucpr_gym.masts.scenario_bank import MAX_OBSTACLES
from ucpr_gym.model.kinematics import attachment_offsets
from ucpr_gym.sim.sensors import SensorReading, read_sensors, sensor_noise

__all__ = ["DIFFICULTY", "UcprMastsV1Env"]

_UNBOUNDED = [-np.inf] * 3


class UcprMastsV1Env(UcprMastsEnv):
    """Reconfigure the masts so that no cable touches an obstacle (``UCPR-Masts-v1``).

    ## Description
    The task of ``UCPR-Masts-v0`` (its docstring gives the dynamics, the action scaling, the
    reward terms and the failure rules) with three changes:

    - **Scenario bank.** A reset draws a verified layout from the bank
      (:mod:`ucpr_gym.masts.scenario_bank`, generated once by ``scripts/make_scenario_bank.py``) in
      a few milliseconds instead of verifying a fresh one with a planner rollout (0.2–2 s).
      Three disjoint splits (other generator seeds): ``"train"`` (default) to learn on,
      ``"validation"`` to choose on (``ucpr tune`` scores trials there), ``"test"`` to report.
    - **Harder layouts.** ``difficulty``: ``"easy"`` (1 obstacle), ``"medium"`` (2),
      ``"hard"`` (3) or ``"mixed"`` (1–3, uniformly over the bank's layouts); the observation
      always has rows for 3 obstacles, so one policy can see every level.
    - **Decisions.** One ``step`` is one decision: the action (mast targets) is held for
      ``control_hz / decision_hz`` control steps (physics at 1 kHz, winch feedforward at
      ``control_hz``), the reward is the sum over them, and the episode stops within a
      decision on the first control step that terminates it. A decision computes what the
      per-control-step loop would, bit for bit, with less work: the targets are checked and
      sent once, the cable-obstacle clearance of the control steps before the last is
      deferred where a bound shows that no cable can touch
      (:mod:`ucpr_gym.masts.decision_clearance`), the reward terms are scored batched, the
      winch vibration and sensor noise of its control steps are drawn at once (the same
      draws; when the episode ends within the decision the Generator is left where the
      readings made leave it) and a control step reads only the state fields it uses.

    ## Action Space
    ``Box(-1, 1, (6,), float32)``: mast angle (3) and height (3) targets, as in v0.

    ## Observation Space
    ``Box(-10, 10, (71,), float32)`` with the default ``lookahead_s``, taken at the last
    control step of the decision: v0's groups (3 obstacle rows) *without* ``prev_action``,
    plus what a decision needs about the targets the masts hold
    (:mod:`ucpr_gym.envs.masts.task_v1`):

    | group | entries | meaning | scale |
    |---|---|---|---|
    | ``p``, ``err``, ``lookahead_<h>s`` | 3, 3, 3 each | as v0 (default 0.5, 1.5, 3 s) | v0 |
    | ``mast``, ``mast_rate`` | 6, 6 | measured mast state and rates | v0 |
    | ``obstacle_<j>`` | 10 each, j = 0, 1, 2 | as v0 (zero rows when missing) | v0 |
    | ``clearance`` | 3 | per-cable clearance now | / 0.1 m, ≤ 10 |
    | ``tension`` | 3 | measured tensions | / (m_e g) |
    | ``target_clearance`` | 3 | min clearance over the next decision ¹ | / 0.1 m, ≤ 10 |
    | ``target_tension_margin`` | 3 | min static tension − T_min, same ¹ | / (m_e g) |
    | ``phase`` | 2 | loop phase sin, cos | 1 |

    ¹ per cable, along the reference over the next ``1 / decision_hz`` with the masts at
    the current targets (3×3 solve with the reference's acceleration for the tension).
    ``env.unwrapped.observation_names`` names every entry.

    ## Rewards
    The sum over the decision's control steps of v0's per-step reward. ``info`` is that of
    the decision's last control step (positions, tensions, mast state, reward terms) with
    these entries over the whole decision instead, so that an evaluation loop over decisions
    measures what one over control steps would: ``min_clearance_m`` (min), ``n_slack`` and
    ``n_collisions`` (sums over the control steps), ``tracking_error_m`` and
    ``tension_rate_n_s`` (RMS), ``max_tracking_error_m``, ``mast_motion`` (sum of |Δ|), plus
    ``decision_slack_steps``, ``control_steps``, ``bank_index`` (reset) and, at the end,
    ``is_success``.

    ## Starting State
    As v0; the obstacles come from the bank (``split``, ``difficulty``; the layout index is
    drawn with the env's RNG) or from ``options["obstacles"]`` (any layout of up to 3
    obstacles, replayed as given; ``options["bank_index"]`` replays a bank layout of the
    env's split — another split's layout is refused, so that no test or validation layout
    reaches a ``split="train"`` env by accident, unless ``options["any_split"]`` is True).

    ## Episode End
    Truncated after the loop (``80 s / speed · decision_hz`` decisions: 40 by default, the
    ``env.spec.max_episode_steps`` it reports); terminated as in v0. ``metadata["render_fps"]``
    is ``decision_hz``: one frame per decision.

    ## Arguments
    Those of v0, plus ``split`` ("train", "validation" or "test"), ``difficulty`` (above),
    ``decision_hz`` (must divide ``control_hz``; default 2, the scripted planner's rate),
    ``bank`` (a bank file; default the packaged one) and ``previous_action`` (default False;
    True keeps v0's ``prev_action`` group, the last action, in the observation — 77 entries —
    for the ablation that measured dropping it), ``omit_observation`` (default none: a list
    of group names, e.g. ``["target_clearance", "target_tension_margin"]``, left out of the
    observation — the ablations that measured what each group gives a policy; the dynamics,
    rewards and ``info`` are unchanged). ``max_obstacles`` (v0's name; default None)
    draws from the levels 1 … ``max_obstacles`` instead of ``difficulty``; it must be a level
    of the bank (1, 2 or 3) and cannot be combined with a ``difficulty``. ``env.layout_pool``:
    the bank indices a reset draws from (bank order), what evaluation and imitation replay.

    ## Version History
    - v1: scenario bank with train/validation/test splits, 1–3 obstacles, decision interval.
    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 2}
    _option_keys = ("obstacles", "randomization", "bank_index", "any_split")

    def __init__(
        self,
        speed: float = DEFAULT_MAST_SPEED,
        control_hz: int = 50,
        decision_hz: float = 2.0,
        split: str = "train",
        difficulty: str = "easy",
        bank: str | None = None,
        previous_action: bool = False,
        omit_observation: Any = (),
        max_obstacles: int | None = None,
        lookahead_s: tuple[float, ...] = (0.5, 1.5, 3.0),
        reward_weights: dict[str, float] | None = None,
        safe_clearance_m: float = 0.03,
        tension_safe_n: float = 3.0,
        terminate_on_collision: bool = True,
        randomization: Any = True,
        robot: Any = None,
        path: str = "paper",
        planner: str = "quintic",
        max_error_m: float = 0.05,
        max_slack_s: float = 0.1,
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
    ):
        args = MastsV1Arguments.checked(
            split=split,
            previous_action=previous_action,
            omit_observation=omit_observation,
            difficulty=difficulty,
            max_obstacles=max_obstacles,
            control_hz=control_hz,
            decision_hz=decision_hz,
        )
        self.bank = load_bank_for(bank, path, planner, speed, control_hz)
        self.layout_pool = self.bank.indices(args.levels, split)
        shared = dict(
            speed=speed,
            control_hz=control_hz,
            lookahead_s=lookahead_s,
            reward_weights=reward_weights,
            safe_clearance_m=safe_clearance_m,
            tension_safe_n=tension_safe_n,
            terminate_on_collision=terminate_on_collision,
            randomization=randomization,
            robot=robot,
            path=path,
            planner=planner,
            max_error_m=max_error_m,
            max_slack_s=max_slack_s,
            render_mode=render_mode,
            width=width,
            height=height,
        )
        super().__init__(max_obstacles=MAX_OBSTACLES, **shared)
        # EzPickle: the v1 arguments (the parent stored v0's).
        self._ezpickle_args = ()
        self._ezpickle_kwargs = dict(
            shared,
            decision_hz=decision_hz,
            split=split,
            difficulty=difficulty,
            bank=bank,
            previous_action=previous_action,
            omit_observation=args.omit_observation,
            max_obstacles=max_obstacles,
        )
        self.split, self.difficulty, self.pool_name = split, difficulty, args.pool_name
        self.decision_hz = args.decision_hz
        self.steps_per_decision = args.steps_per_decision
        self.decision_steps = -(-self.episode_steps // self.steps_per_decision)
        self.metadata = {**type(self).metadata, "render_fps": self.decision_hz}  # a frame a step
        self.task = MastsV1Task(
            **{f.name: getattr(self.task, f.name) for f in fields(self.task)},
            previous_action=previous_action,
            omit=args.omit_observation,
        )
        clip = self.task.obs_clip
        self.observation_space = gym.spaces.Box(-clip, clip, (self.task.layout.size,), np.float32)
        n = self.steps_per_decision
        self._horizon = np.unique(np.round(np.arange(1, 5) * n / 4).astype(int))
        self._inner = False  # inside a decision, before its last control step
        self._low = _UNBOUNDED  # the per-cable bounds of this control step's clearance
        self._lazy = DecisionClearance(self.safe_clearance_m)
        self._sim_masts: tuple = (None, None)
        self._tables: tuple | None = None  # a decision's vibration and noise (step)

    @property
    def horizon_steps(self) -> int:
        """A ``step`` is a decision: ``decision_steps`` of them make the episode."""
        return self.decision_steps

    def _obstacle_limit(self) -> str:
        return f"at most {self.max_obstacles}"

    def _episode_obstacles(self, options: dict[str, Any], rng: np.random.Generator):
        """The episode's layout: ``options["obstacles"]``, the bank's layout
        ``options["bank_index"]`` or one drawn from the pool (``_bank_index``: its index, -1
        for given obstacles)."""
        if "obstacles" in options and "bank_index" in options:
            raise ValueError("give options['obstacles'] or options['bank_index'], not both")
        if "any_split" in options and "bank_index" not in options:
            raise ValueError("options['any_split'] goes with options['bank_index'] only")
        self._bank_index = -1
        if "obstacles" in options:
            return self.given_obstacles(options["obstacles"])
        if "bank_index" in options:
            index = bank_index_option(self.bank, options, self.split)
        else:
            index = int(self.layout_pool[rng.integers(len(self.layout_pool))])
        self._bank_index = index
        return self.bank.layout(index)

    def _start_episode(self, options: dict[str, Any], rng: np.random.Generator):
        state, info = super()._start_episode(options, rng)
        self._lazy.reset()
        self._target = np.zeros(6)  # the set-points start on their (nominal) targets
        info["bank_index"] = self._bank_index
        return state, info

    def _observation(self) -> np.ndarray:
        clear = margin = None
        slices = self.task.layout.slices
        if "target_clearance" in slices or "target_tension_margin" in slices:
            idx = np.minimum(self._k + self._horizon, self.episode_steps)
            clear, margin = self.task.decision_features(
                self.nominal,
                # no clearance search where the observation omits it (then +inf, unread)
                self.obstacles if "target_clearance" in slices else (),
                self._ff.p_m[idx],
                self._acc[idx],
                self._target,
                OBS_CLEARANCE_CAP_M,
            )
        return self.task.observation_v1(super()._observation(), clear, margin)

    # --- one decision: control steps with the targets held ----------------------------------

    def _commands(self, action: np.ndarray, k: int) -> tuple[np.ndarray, ...]:
        """Winch commands for step k towards the decision's targets; the simulator gets the
        mast set-points on the decision's first step only (sending the same ones again
        changes nothing), the feedforward's shadow set-points too."""
        masts, self._sim_masts = self._sim_masts, (None, None)
        cmd = self._feedforward.command(k, None if masts[0] is None else self._target, self._masts)
        return cmd, *masts

    def _update_clearance(self, state, first: bool) -> None:
        """The clearance now on a decision's last control step (and at reset); before it,
        deferred where :class:`~ucpr_gym.masts.decision_clearance.DecisionClearance`'s bound
        shows that no cable touches an obstacle (the episode goes on), computed otherwise."""
        inner = self._inner and not first
        self._low = self._lazy.bound_floats(state.p_m, state.pulley_m) if inner else _UNBOUNDED
        if min(self._low) > 0.0:
            self._min_clear, self._n_coll = None, 0
            return
        super()._update_clearance(state, first)
        self._lazy.computed(state.p_m, state.pulley_m, self._clear.min_distance_m)

    def _read_state(self):
        """The simulator's :meth:`~ucpr_gym.sim.simulator.UcprSim.control_state` (the task
        reads nothing else of a control step's state)."""
        return self._sim.control_state()

    def _vibration_m(self, k: int) -> np.ndarray:
        if self._tables is None:
            return super()._vibration_m(k)
        return self._tables[1][k - self._tables[0]]

    def _read_sensors(self, state) -> SensorReading:
        if self._tables is None:
            return super()._read_sensors(state)
        return read_sensors(
            state, self.domain.sensors, None, self._tables[2][self._k - self._tables[0]]
        )

    def _failure(self, events, error_m: float) -> bool:
        """:meth:`MastsTask.terminated <ucpr_gym.envs.masts.task_v0.MastsTask.terminated>` of
        one control step in plain Python (tested equal to it)."""
        return (
            bool(events.overload.any())
            or self._slack_run >= self.max_slack_steps
            or error_m > self.max_error_m
            or (self.terminate_on_collision and self._n_coll > 0)
        )

    def _decision_tables(self, n: int) -> tuple[int, np.ndarray, np.ndarray]:
        """What the next ``n`` control steps read from the domain: the first step's index,
        the winch vibration (n, 3) and the sensor noise (n, 4, 3), drawn at once (the same
        draws, in the same order, as ``n`` readings one by one)."""
        k1 = self._k + 1
        vib = self.domain.vibration_m((k1 + np.arange(n))[:, None] * self.dt)
        return k1, vib, sensor_noise(self.domain.sensors, self.np_random, n)

    def step(self, action: np.ndarray):
        a = self._checked_action(action)
        self._target = self.task.targets(a)
        sim_target = self.task.sim_targets(self._target, self._mast_offset)
        self._sim_masts = (sim_target[:3], sim_target[3:])
        rng = self.np_random
        drawn = rng.bit_generator.state
        k0 = self._k
        self._tables = self._decision_tables(self.steps_per_decision)
        try:
            return self._decision(a)
        finally:
            self._tables = None
            used = self._k - k0
            if used < self.steps_per_decision:  # the episode ended: draw only what was read
                rng.bit_generator.state = drawn
                if used:
                    sensor_noise(self.domain.sensors, rng, used)

    def _decision(self, a: np.ndarray):
        """The control steps of one decision with the checked action ``a`` (:meth:`step`)."""
        slack_steps, n_slack, n_coll, sq_err, max_err = 0, 0, 0, 0.0, 0.0
        steps, known, bounds, segments, colls, motions = [], [], [], [], [], []
        offsets = attachment_offsets(self._sim.robot)
        last = self.steps_per_decision - 1
        for j in range(self.steps_per_decision):
            self._inner = j < last
            try:
                step = self._control_step(a, score=False)
            finally:
                self._inner = False
            done = step.terminated or step.truncated
            if done and self._min_clear is None:  # the episode's last step: its clearance is read
                super()._update_clearance(step.state, False)
            steps.append(step)
            known.append(None if self._min_clear is None else self._clear.min_distance_m)
            bounds.append(self._low)
            segments.append((step.state.p_m + offsets, step.state.pulley_m))
            colls.append(self._n_coll)
            motions.append(self._motion)
            slack_steps += int(step.n_slack > 0)
            n_slack += step.n_slack
            n_coll += self._n_coll
            sq_err += step.error_m**2
            max_err = max(max_err, step.error_m)
            if done:
                break
        clearance, min_clear = self._lazy.resolve(known, bounds, segments, self.obstacles)
        # The decision's reward terms at once (the task's functions are batched).
        terms = self.task.reward_terms(
            np.array(clearance),
            np.array(colls),
            np.array([s.error_m for s in steps]),
            np.array([s.events.tension_min_n for s in steps]),
            np.array(motions),
        )
        rewards, terms = self.task.reward(terms, np.array([s.terminated for s in steps]))
        total = 0.0
        for r in rewards.tolist():
            total += r
        n = len(steps)
        # sums over the control steps in their order (a reduction over the first axis adds
        # row after row, as the running sums of the per-step loop did)
        sq_rate = np.square(np.array([s.rate_n_s for s in steps])).sum(axis=0)
        motion = np.abs(np.array(motions)).sum(axis=0)
        info = self._step_info(
            step._replace(terms={k: v[-1] for k, v in terms.items()}, reward=rewards[-1])
        )
        info.update(
            min_clearance_m=min_clear,
            n_slack=n_slack,
            n_collisions=n_coll,
            tracking_error_m=float(np.sqrt(sq_err / n)),
            max_tracking_error_m=max_err,
            tension_rate_n_s=np.sqrt(sq_rate / n),
            mast_motion=motion,
            decision_slack_steps=slack_steps,
            control_steps=n,
        )
        return self._observation(), total, step.terminated, step.truncated, info
