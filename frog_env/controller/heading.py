"""Once per gait period: the heading correction (extension; docs/paper-mapping.md, section 5).

A pitch-only robot cannot turn, but its trunk yaws when the left hips travel further than the
right ones. Half the side-to-side stance-sweep difference that steers the yaw to
``-lateral_gain * y`` is added to one side's legs and removed from the other's.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C

from .config import ControllerConfig
from .sensors import Sensors

FloatArray = NDArray[np.float64]
SIDE = np.array([1.0 if y > 0 else -1.0 for y in C.HIP_Y])
"""+1 for the left legs, -1 for the right legs."""
MAX_YAW_TARGET = 0.08
"""Largest desired yaw (rad) of the drift correction."""


class Heading:
    """The period's per-leg extra stance sweep (m)."""

    def __init__(self, cfg: ControllerConfig) -> None:
        self.cfg = cfg
        self.steer = np.zeros(C.N_LEGS)
        """Extra stance sweep (m) of each leg in the current period."""

    def correct(self, sensors: Sensors, walk_period: bool) -> FloatArray:
        """The new period's :attr:`steer`; trot periods use the stronger
        ``trot_heading_gain`` and ``trot_max_heading_step``."""
        cfg = self.cfg
        yaw = sensors.yaw
        yaw_des = float(
            np.clip(-cfg.lateral_gain * sensors.trunk_y, -MAX_YAW_TARGET, MAX_YAW_TARGET)
        )
        track_width = abs(C.TRACK_Y[0] - C.TRACK_Y[1])
        if walk_period:
            gain, limit = cfg.heading_gain, cfg.max_heading_step
        else:
            gain, limit = cfg.trot_heading_gain, cfg.trot_max_heading_step
        diff = gain * (yaw - yaw_des) * track_width
        half = float(np.clip(0.5 * diff, -limit, limit))
        self.steer = SIDE * half
        return self.steer
