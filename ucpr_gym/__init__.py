"""ucpr_gym: a Gymnasium benchmark for an under-constrained cable-suspended parallel robot.

Importing the package registers the environments (string entry points, so subprocess vector
envs can import them): ``gymnasium.make("UCPR-v0")`` or, without a prior import,
``gymnasium.make("ucpr_gym:UCPR-v0")``.
"""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

#: Every environment id this package registers.
ENV_IDS = ("UCPR-v0", "UCPR-Masts-v0", "UCPR-Masts-v1")

# No fixed max_episode_steps: the horizon follows speed, control_hz and n_loops (the defaults
# give 500 steps for UCPR-v0, 1000 for UCPR-Masts-v0 and 40 decisions for UCPR-Masts-v1);
# each env truncates itself when its loop is done and reports that horizon in
# env.spec.max_episode_steps (envs/horizon.py).
_ENTRY = {
    "UCPR-v0": "ucpr_gym.envs.tracking.env:UcprTrackingEnv",
    "UCPR-Masts-v0": "ucpr_gym.envs.masts.v0:UcprMastsEnv",
    "UCPR-Masts-v1": "ucpr_gym.envs.masts.v1:UcprMastsV1Env",
}
# Native batched vector envs (``gymnasium.make_vec(id, num_envs=N)``).
_VECTOR_ENTRY = {
    "UCPR-v0": "ucpr_gym.envs.tracking.vector:UcprTrackingVectorEnv",
    "UCPR-Masts-v0": "ucpr_gym.envs.masts.vector_v0:UcprMastsVectorEnv",
    "UCPR-Masts-v1": "ucpr_gym.envs.masts.vector_v1:UcprMastsV1VectorEnv",
}

for _id in ENV_IDS:
    if _id not in registry:
        register(id=_id, entry_point=_ENTRY[_id], vector_entry_point=_VECTOR_ENTRY.get(_id))
