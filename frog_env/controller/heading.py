"""Once per gait period: the heading correction (extension; docs/paper-mapping.md, section 5).

A pitch-only robot cannot turn, but its trunk yaws when the left hips travel further than the
right ones. Half the side-to-side stance-sweep difference that steers the yaw to
``-lateral_gain * y`` is added to one side's legs and removed from the other's
(:class:`HeadingConfig`, ``ControllerConfig.heading``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env.checks import check_fields, check_non_negative
from frog_env.scalar import clamp

from .sensors import Sensors

if TYPE_CHECKING:
    from .config import ControllerConfig

FloatArray = NDArray[np.float64]
SIDE = np.array([1.0 if y > 0 else -1.0 for y in C.HIP_Y])
"""+1 for the left legs, -1 for the right legs."""
MAX_YAW_TARGET = 0.08
"""Largest desired yaw (rad) of the drift correction."""


@dataclass(frozen=True)
class HeadingConfig:
    """The heading correction (extension; docs/paper-mapping.md, section 5, `heading_gain`).
    Read by :class:`Heading`. Both gains 0 switch it off (the paper's robot walks straight
    and has none: :meth:`paper`)."""

    heading_gain: float = 1.0
    """Fraction of the yaw error corrected per period by the side-to-side step difference."""
    lateral_gain: float = 2.0
    """Desired yaw (rad) per metre of lateral drift, steering back to the centre line."""
    max_heading_step: float = 0.04
    """Largest heading correction added to or removed from a step (m)."""
    trot_heading_gain: float = 3.0
    """``heading_gain`` in trot periods (extension): a trot stands on a diagonal pair whose
    feet must slip sideways for the trunk to yaw, and the walk's gain stays below what breaks
    them loose (docs/paper-mapping.md, section 5, `heading_gain`)."""
    trot_max_heading_step: float = 0.08
    """``max_heading_step`` in trot periods (m)."""

    def __post_init__(self) -> None:
        check_fields(self)
        check_non_negative(
            self,
            (
                "heading_gain",
                "lateral_gain",
                "max_heading_step",
                "trot_heading_gain",
                "trot_max_heading_step",
            ),
        )

    @classmethod
    def paper(cls) -> HeadingConfig:
        """No heading correction: both gains 0 (the steps stay as planned)."""
        return cls(heading_gain=0.0, trot_heading_gain=0.0)


class Heading:
    """The period's per-leg extra stance sweep (m)."""

    def __init__(self, cfg: ControllerConfig) -> None:
        self.cfg = cfg.heading
        self.steer = np.zeros(C.N_LEGS)
        """Extra stance sweep (m) of each leg in the current period."""

    def correct(self, sensors: Sensors, walk_period: bool) -> FloatArray:
        """The new period's :attr:`steer`; trot periods use the stronger
        ``trot_heading_gain`` and ``trot_max_heading_step``."""
        cfg = self.cfg
        yaw = sensors.yaw
        yaw_des = clamp(-cfg.lateral_gain * sensors.trunk_y, -MAX_YAW_TARGET, MAX_YAW_TARGET)
        track_width = abs(C.TRACK_Y[0] - C.TRACK_Y[1])
        if walk_period:
            gain, limit = cfg.heading_gain, cfg.max_heading_step
        else:
            gain, limit = cfg.trot_heading_gain, cfg.trot_max_heading_step
        diff = gain * (yaw - yaw_des) * track_width
        half = clamp(0.5 * diff, -limit, limit)
        self.steer = SIDE * half
        return self.steer
