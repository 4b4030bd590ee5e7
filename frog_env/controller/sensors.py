"""What the controller measures, read from ``MjData`` once per control step.

Every stage reads this snapshot, never ``MjData`` itself: the measurements of one control
step are then the same for all of them by construction. Only the inverse dynamics
(:mod:`frog_env.controller.actuation`) evaluates the model on ``data``, which it keeps.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import mujoco
import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import robot

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
FOOT_DOWN_HEIGHT = 0.015
"""A foot whose centre is within this (m) of its resting height counts as down."""


@dataclass(eq=False)
class Sensors:
    """One control step's measurements (world frame, m, N; legs in ``C.LEGS`` order).

    A snapshot: its arrays are read-only and nothing rebinds its fields. Not a frozen
    dataclass only because one is built per robot and control step, and a frozen
    dataclass's ``__init__`` costs several times as much."""

    data: mujoco.MjData
    """The ``MjData`` read (for the inverse dynamics only)."""
    time: float
    """Simulated time (s) of the reading."""
    trunk_x: float
    trunk_y: float
    trunk_vx: float
    """World x velocity (m/s) of the trunk."""
    quat: FloatArray
    """Trunk orientation (w, x, y, z)."""
    com_x: float
    """World x (m) of the robot's centre of mass."""
    feet: FloatArray
    """Foot centres (4, 3)."""
    hips_x: FloatArray
    """Hip axes' world x (4,)."""
    forces: FloatArray
    """Touch sensor readings (4,)."""

    @classmethod
    def read(cls, data: mujoco.MjData, ids: robot.RobotIds) -> Sensors:
        """The snapshot of ``data`` now (read-only copies)."""
        quat = data.qpos[3:7].copy()
        feet = robot.foot_positions(data, ids)
        hips_x = robot.hip_positions(data, ids)[:, 0].copy()
        forces = robot.foot_forces(data, ids)
        for a in (quat, feet, hips_x, forces):
            a.setflags(write=False)
        return cls(
            data=data,
            time=float(data.time),
            trunk_x=float(data.qpos[0]),
            trunk_y=float(data.qpos[1]),
            trunk_vx=float(data.qvel[0]),
            quat=quat,
            com_x=float(data.subtree_com[ids.trunk, 0]),
            feet=feet,
            hips_x=hips_x,
            forces=forces,
        )

    def is_of(self, data: mujoco.MjData) -> bool:
        """Whether this is the reading of ``data`` at its current time."""
        return self.data is data and self.time == float(data.time)

    @property
    def feet_x(self) -> FloatArray:
        return self.feet[:, 0]

    @cached_property
    def loaded(self) -> BoolArray:
        """Feet whose touch sensor reads more than ``C.CONTACT_THRESHOLD`` (read-only,
        computed once per snapshot: several stages ask)."""
        loaded = self.forces > C.CONTACT_THRESHOLD
        loaded.setflags(write=False)
        return loaded

    @cached_property
    def down(self) -> BoolArray:
        """Feet touching the ground (touch force, or within ``FOOT_DOWN_HEIGHT`` of it: in a
        four-foot stance one foot often carries no load for a moment; read-only)."""
        z = self.feet[:, 2]
        down = self.loaded | (z < C.FOOT_RADIUS + FOOT_DOWN_HEIGHT)
        down.setflags(write=False)
        return down

    @property
    def yaw(self) -> float:
        """Trunk yaw (rad)."""
        yaw, _, _ = robot.yaw_pitch_roll(self.quat)
        return yaw
