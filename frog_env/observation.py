"""Observation vector of the frog_env ids: body state, joints, contacts and the forbidden map.

The layout of the vector is given by :func:`observation_structure` (name -> size, in order);
every env exposes it as ``env.unwrapped.observation_structure``.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from frog_env import robot
from frog_env.perception import ForbiddenMap


def observation_structure(map_samples: int) -> dict[str, int]:
    """Names and sizes of the observation's parts, in order."""
    return {
        "trunk_height": 1,
        "trunk_quat": 4,
        "trunk_linvel": 3,
        "trunk_angvel": 3,
        "joint_pos": 8,
        "joint_vel": 8,
        "foot_contact": 4,
        "map_left": map_samples,
        "map_right": map_samples,
    }


def map_window(fmap: ForbiddenMap, trunk_x: float, length: float, samples: int) -> NDArray:
    """Both tracks' forbidden map sampled at ``samples`` points over [x, x + length] (0/1)."""
    return fmap.window(trunk_x, length=length, n=samples)


def build(
    data: mujoco.MjData,
    ids: robot.RobotIds,
    contacts: NDArray[np.bool_],
    window: NDArray,
) -> NDArray[np.float32]:
    """Concatenate the parts of :func:`observation_structure` into one float32 vector."""
    linvel, angvel = robot.body_velocity(data)
    return np.concatenate(
        [
            data.qpos[2:3],
            robot.trunk_quat(data),
            linvel,
            angvel,
            robot.joint_positions(data, ids),
            robot.joint_velocities(data, ids),
            contacts.astype(np.float64),
            np.asarray(window, dtype=np.float64).reshape(-1),
        ]
    ).astype(np.float32)
