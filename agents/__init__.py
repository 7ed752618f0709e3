"""Repository entry points ``python -m agents.{train,evaluate,imitate,demo,tune}``.

Thin shims: the code lives in :mod:`ucpr_gym.training`, which installs with the package as the
``ucpr train|evaluate|imitate|demo|tune`` commands.
"""
