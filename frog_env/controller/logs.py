"""What the controller records for metrics and plots: one entry per period and per touchdown."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass
class PeriodLog:
    """What the controller planned in one period (for metrics and plots)."""

    t: float
    gait: str
    steps: FloatArray
    footholds: FloatArray
    hip_displacement: float
    reason: str


@dataclass
class FootholdLog:
    """A touchdown compared with the foothold planned for it."""

    leg: int
    t: float
    planned_x: float
    actual_x: float

    @property
    def error(self) -> float:
        return self.actual_x - self.planned_x
