"""Training, evaluation and imitation of SB3 agents, and the demo job.

Installed commands: ``ucpr train``, ``ucpr evaluate``, ``ucpr imitate``, ``ucpr demo``; in a
repository checkout also ``python -m agents.<name>``. Each module has ``main(argv=None)`` and
importable functions. Stable-Baselines3 and torch (the ``train`` extra) are imported only when
a command runs, so ``--help`` works without them.
"""
