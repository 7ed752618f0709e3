"""Repository entry points ``python -m agents.{train,evaluate,imitate,demo,tune,oracle_student}``.

Thin shims: the commands live in :mod:`ucpr_gym.cli` (the library they run in
:mod:`ucpr_gym.training`), which install with the package as the
``ucpr train|evaluate|imitate|demo|tune|oracle-student`` commands.
"""
