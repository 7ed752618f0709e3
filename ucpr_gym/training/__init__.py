"""Training, evaluation and imitation of SB3 agents, tuning, and the demo job's pieces.

Importable functions (``train``, ``train_seeds``, ``evaluate``, ``imitate``, ``tune``,
``train_students``); their commands (``ucpr train``, ``ucpr evaluate``, ``ucpr imitate``,
``ucpr demo``, ``ucpr tune``, ``ucpr oracle-student``) live in :mod:`ucpr_gym.cli`.
Stable-Baselines3 and torch (the ``train`` extra) are imported only when a function needs them,
so ``--help`` works without them.
"""
