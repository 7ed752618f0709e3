"""ucpr_gym: a Gymnasium benchmark for an under-constrained cable-suspended parallel robot.

Importing the package registers the environments (string entry points, so subprocess vector
envs can import them): ``gymnasium.make("UCPR-v0")`` or, without a prior import,
``gymnasium.make("ucpr_gym:UCPR-v0")``.
"""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

#: Every environment id this package registers.
ENV_IDS = ("UCPR-v0", "UCPR-Masts-v0", "UCPR-Masts-v1")

# UCPR-v0 defaults: the 80 s paper loop at speed 8 (10 s) with 50 Hz control -> 500 steps.
# UCPR-Masts-v0: the same loop at speed 4 (20 s, so the masts can move in time) -> 1000 steps.
# UCPR-Masts-v1: that loop in decisions at 2 Hz -> 40 steps.
_MAX_STEPS = {"UCPR-v0": 500, "UCPR-Masts-v0": 1000, "UCPR-Masts-v1": 40}
_ENTRY = {
    "UCPR-v0": "ucpr_gym.envs.tracking:UcprTrackingEnv",
    "UCPR-Masts-v0": "ucpr_gym.envs.masts:UcprMastsEnv",
    "UCPR-Masts-v1": "ucpr_gym.envs.masts_v1:UcprMastsV1Env",
}

for _id in ENV_IDS:
    if _id not in registry:
        register(id=_id, entry_point=_ENTRY[_id], max_episode_steps=_MAX_STEPS[_id])
