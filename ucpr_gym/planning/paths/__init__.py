"""The planned path and its reference: the six-segment closed path (eq. 20-22), random paths, the
timed reference, its deviation, peaks, tables and the uniform planners' speed limit.

``segments`` sits below :mod:`ucpr_gym.planning.timing`; ``reference`` and the modules built on
it sit above (see :mod:`ucpr_gym.planning`)."""
