"""``UCPR-v0``: the tracking task, its single env and its batched vector env."""
