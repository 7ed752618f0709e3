"""``ucpr tune``: Optuna sweeps over hyperparameters and reward weights, shared by many workers."""
