"""Training, evaluation and imitation of SB3 agents, tuning, and the demo job's pieces.

Importable functions (``train``, ``train_seeds``, ``evaluate``, ``imitate``, ``tune``,
``train_students``); their commands (``ucpr train``, ``ucpr evaluate``, ``ucpr imitate``,
``ucpr demo``, ``ucpr tune``, ``ucpr oracle-student``) live in :mod:`ucpr_gym.cli`.
A module that a parser or a core-only path imports (``sb3.factory``, ``sb3.model_policy``,
``evaluate``, …) imports Stable-Baselines3, torch and optuna only inside the function that needs
them; the modules that are SB3 or Optuna code throughout (``sb3.run``, ``sb3.train``,
``sb3.vec_envs``, ``tune.space``, ``tune.storage``, ``tune.worker``, ``tune.report``) import them
at module level and are imported after the command's extras check, so ``--help`` works without
the ``train`` extra.
"""
