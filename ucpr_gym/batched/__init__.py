"""Batched UCPR physics: N robots stepped at once in numpy, equal to the PyBullet simulator."""
