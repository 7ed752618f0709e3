"""The references a ``UCPR-v0`` env runs: its path, its planners, their checks and their cache.

:class:`TrackingReferences` turns the env's ``planner``, ``path`` and ``speed`` into the loop
duration the env is built for and, per episode, the planner and the checked reference
(:meth:`~TrackingReferences.episode_planner`, :meth:`~TrackingReferences.episode_reference`);
the batched backend (:mod:`ucpr_gym.envs.tracking.vector_episodes`) asks it the same way.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ucpr_gym.envs.arguments import check_reference
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.random_paths import random_path
from ucpr_gym.planning.paths.reference import METHODS, TOPP, Reference
from ucpr_gym.planning.paths.segments import PiecewisePath, load_path_arg

__all__ = ["MAX_PATH_DRAWS", "RANDOM_LOOP_S", "TrackingReferences"]

#: Duration of a random path's loop at speed 1 (that of the paper's loop).
RANDOM_LOOP_S = 80.0
#: Draws of a random path whose reference the nominal robot cannot run before reset gives up.
MAX_PATH_DRAWS = 20
#: References kept checked (the fixed path's per planner; random paths are not kept).
_CACHE_SIZE = 16


class TrackingReferences:
    """The references of an env with the (checked) arguments ``planner`` (one of
    ``METHODS``, ``"topp"`` or ``"random"``), ``path`` ("paper", "random" or a path YAML),
    ``speed``, ``n_loops`` and the ``nominal`` robot.

    ``fixed_path`` is the loaded path (None for "random"); ``loop_duration_s`` the duration of
    one loop at ``speed`` (with "topp" the time-optimal one). Raises ``ValueError`` on a path
    that does not load."""

    def __init__(
        self, nominal: RobotParams, planner: str, path: Any, speed: float, n_loops: int
    ) -> None:
        self.nominal, self.planner, self.speed, self.n_loops = nominal, planner, speed, n_loops
        self.fixed_path = None if path == "random" else load_path_arg(path)
        self._cache: dict[tuple[str, PiecewisePath], Reference] = {}
        if planner == TOPP:
            self.loop_duration_s = self.new_reference(self.fixed_path, TOPP).duration_s
        else:
            self.loop_duration_s = (
                self.fixed_path.duration_s if self.fixed_path else RANDOM_LOOP_S
            ) / self.speed

    def check_fixed(self) -> None:
        """Refuse now a fixed path's reference the robot cannot run (each planner of
        "random"); nothing to check for random paths."""
        if self.fixed_path is not None:
            for method in METHODS if self.planner == "random" else (self.planner,):
                self.reference(self.fixed_path, method)

    def new_reference(self, path: PiecewisePath, planner: str) -> Reference:
        """``planner`` on ``path`` at this env's speed (for the nominal robot's limits)."""
        return Reference(path, planner, self.speed, robot=self.nominal)

    def reference(self, path: PiecewisePath, planner: str, keep: bool = True) -> Reference:
        """The reference of ``planner`` on ``path``, refused (ValueError, nothing changed) if
        its loop length differs from this env's, if ``n_loops > 1`` and the path is open, or
        if the nominal robot cannot run it (:func:`~ucpr_gym.envs.arguments.check_reference`).
        Checked once per distinct (planner, path) while ``keep``."""
        key = (planner, path)
        if key in self._cache:
            return self._cache[key]
        reference = self.new_reference(path, planner)
        loop_s = reference.duration_s if planner == TOPP else path.duration_s / self.speed
        if abs(loop_s - self.loop_duration_s) > 1e-9:
            raise ValueError(
                f"path '{path.name}' with planner {planner!r} lasts {loop_s * self.speed} s at "
                f"speed 1; this env was built for {self.loop_duration_s * self.speed} s loops"
            )
        if self.n_loops > 1 and not path.closed:
            raise ValueError(f"n_loops={self.n_loops} needs a closed path; '{path.name}' is open")
        check_reference(reference, self.nominal)
        if keep:
            if len(self._cache) >= _CACHE_SIZE:
                self._cache.clear()
            self._cache[key] = reference
        return reference

    def episode_planner(self, options: dict[str, Any], rng: np.random.Generator) -> str:
        """The episode's planner: ``options["planner"]`` or the env's (drawn if "random")."""
        planner = options.get("planner", self.planner)
        if planner == "random":
            planner = str(rng.choice(METHODS))
        if planner not in (*METHODS, TOPP):
            raise ValueError(
                f"options['planner'] must be one of {(*METHODS, TOPP)}, got {planner!r}"
            )
        return planner

    def episode_reference(
        self, planner: str, path: Any, rng: np.random.Generator
    ) -> tuple[PiecewisePath, Reference]:
        """The episode's path and checked reference: ``path`` (an option: a PiecewisePath,
        "paper" or a YAML file), the fixed path, or a random path, drawn again (up to
        :data:`MAX_PATH_DRAWS` times) while the nominal robot cannot run its reference."""
        if path is not None:
            path = path if isinstance(path, PiecewisePath) else load_path_arg(path)
            return path, self.reference(path, planner, keep=path is self.fixed_path)
        if self.fixed_path is not None:
            return self.fixed_path, self.reference(self.fixed_path, planner)
        if planner == TOPP:
            raise ValueError("planner='topp' needs a fixed path, not path='random'")
        for _ in range(MAX_PATH_DRAWS):
            path = random_path(self.nominal, rng, self.speed, duration_s=RANDOM_LOOP_S)
            try:
                return path, self.reference(path, planner, keep=False)
            except ValueError as err:
                refused = err
        raise ValueError(f"no random path in {MAX_PATH_DRAWS} draws fits: {refused}")
