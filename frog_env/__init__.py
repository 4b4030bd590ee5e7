"""frog-env: a MuJoCo benchmark for quadruped locomotion over planar obstacles.

Importing the package registers the Gymnasium ids in the ``frog_env`` namespace::

    import gymnasium as gym
    import frog_env  # noqa: F401
    env = gym.make("frog_env/FrogCross-v0")

or, without the import, ``gym.make("frog_env:frog_env/FrogCross-v0")``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

MAX_EPISODE_STEPS = 3000
"""TimeLimit of the control-rate ids: 3000 steps of 0.02 s = 60 s."""

MAX_PERIODS = 150
"""TimeLimit of FrogCrossFoothold-v0, in gait periods (env steps)."""

_IDS = {
    "frog_env/FrogCross-v0": (
        "frog_env.envs.frog_cross_v0:FrogCrossEnv",
        "frog_env.vector:FrogCrossVectorEnv",
        MAX_EPISODE_STEPS,
    ),
    "frog_env/FrogCrossFoothold-v0": (
        "frog_env.envs.residual_v0:FrogCrossFootholdEnv",
        "frog_env.vector:FrogCrossFootholdVectorEnv",
        MAX_PERIODS,
    ),
    "frog_env/FrogCrossAmplitude-v0": (
        "frog_env.envs.residual_v0:FrogCrossAmplitudeEnv",
        "frog_env.vector:FrogCrossAmplitudeVectorEnv",
        MAX_EPISODE_STEPS,
    ),
}
"""Each id's env, its native vector env (``gym.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")``, :mod:`frog_env.vector`) and its TimeLimit."""


def _register() -> None:
    for env_id, (entry_point, vector_entry_point, steps) in _IDS.items():
        if env_id not in registry:
            register(
                id=env_id,
                entry_point=entry_point,
                vector_entry_point=vector_entry_point,
                max_episode_steps=steps,
            )


_register()
