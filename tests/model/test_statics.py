"""The static equilibrium search (``ucpr_gym.model.statics``) on stiff cables."""

import gymnasium as gym
import numpy as np

import ucpr_gym  # noqa: F401
from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.model.kinematics import cable_vectors, make_q
from ucpr_gym.model.statics import elastic_tensions, equilibrium_position
from ucpr_gym.params import default_robot


def test_equilibrium_balances_the_weight_to_the_tolerance():
    robot = default_robot()
    rest = np.array([0.5626349550242294, 0.5645501922111864, 0.5645501922111864])
    p = equilibrium_position(robot, rest, np.array([0.0, 0.0, 0.3]))
    q = make_q(p, None, None)
    d = cable_vectors(robot, q)
    force = elastic_tensions(robot, q, rest) @ (d / np.linalg.norm(d, axis=-1, keepdims=True))
    weight = robot.end_effector_mass_kg * robot.gravity_m_s2
    assert np.abs(force - [0.0, 0.0, weight]).max() < 1e-7 * weight


def test_reset_does_not_depend_on_what_ran_before():
    """fsolve's forward-difference Jacobian stopped ("converged") 7e-6 N from the equilibrium
    of this episode's start when an unplanned nominal env had run first in the process; the
    Newton polish finds it either way, and the start state is the same."""
    env = gym.make("UCPR-v0", planner="quintic")
    alone, _ = env.reset(seed=0)
    gym.make("UCPR-v0", planner="unplanned", randomization=Randomization.none()).reset(seed=0)
    after, _ = gym.make("UCPR-v0", planner="quintic").reset(seed=0)
    np.testing.assert_allclose(after, alone, rtol=0, atol=1e-6)
