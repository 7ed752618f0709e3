"""Trajectory planning: 1-D profiles, line/arc paths, sampled references (pure numpy).

Layers inside the package, lowest first (a module imports only its own layer or lower ones):

1. :mod:`.profiles` (1-D time laws) and :mod:`.paths.segments` (the given line/arc path);
2. :mod:`.timing`: cable rates, actuator feasibility checks and the time-optimal timing, on a
   :class:`~.paths.segments.PiecewisePath` or any sampled reference (``duration_s``,
   ``scaled_path``, ``sample``);
3. :mod:`.paths.reference`: a path + a planner (a profile per axis, or ``timing.topp``, imported
   lazily because it needs ``toppra``);
4. what is computed from references: :mod:`.paths.deviation`, :mod:`.paths.peaks`,
   :mod:`.paths.table`, :mod:`.paths.random_paths`, :mod:`.paths.speed_limit`.
"""
