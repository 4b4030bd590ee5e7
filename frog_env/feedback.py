"""Feedback features: what a residual policy needs to infer an unmodelled perturbation.

The base observation is one instant of the robot and the map; a payload, weak motors, a
leg-length calibration error or a push show only in how the controller's plan and the
realised motion *differ over time*. :class:`Feedback` keeps short summaries of that
difference, updated every control step and at every touchdown, for the residual ids'
``feedback_obs=True`` (issue 25):

======================= ==== ======================================================
part                    size what (unit)
======================= ==== ======================================================
``foothold_error_last`` 4    actual - planned x of each leg's latest touchdown (m)
``foothold_error_mean`` 4    the same, exponentially averaged over that leg's
                             touchdowns (m): a payload or a miscalibrated leg shows
                             as a bias of a few centimetres
``tracking_error``      8    q - q_des of every joint, averaged over ``time_constant``
                             (rad): sag under load, weak motors
``trunk_height_mean``   1    trunk centre height, averaged (m)
``trunk_pitch_mean``    1    trunk pitch, averaged (rad)
``forward_speed_mean``  1    trunk forward speed, averaged (m/s): pushes, slipping
======================= ==== ======================================================

Legs in the order LF, RF, LH, RH; joints as in ``joint_pos``. All start at 0 (heights and
speeds at their first measured value) at reset.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Final, Protocol

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C

FloatArray = NDArray[np.float64]

FEEDBACK_PARTS: Final = {
    "foothold_error_last": C.N_LEGS,
    "foothold_error_mean": C.N_LEGS,
    "tracking_error": 2 * C.N_LEGS,
    "trunk_height_mean": 1,
    "trunk_pitch_mean": 1,
    "forward_speed_mean": 1,
}
"""Parts of the feedback vector, in order (19 entries)."""
FEEDBACK_SIZE: Final = sum(FEEDBACK_PARTS.values())


class FootholdRecord(Protocol):
    """A touchdown against its planned foothold (``frog_env.controller.FootholdLog``)."""

    leg: int

    @property
    def error(self) -> float: ...


@dataclass(frozen=True)
class FeedbackConfig:
    """Averaging of the feedback features."""

    foothold_weight: float = 0.3
    """Weight of a leg's newest touchdown in its averaged foothold error (0-1]: about the
    last three touchdowns of the leg, i.e. three gait periods."""
    time_constant: float = 0.5
    """Time constant (s) of the per-control-step averages: about one gait period."""

    def __post_init__(self) -> None:
        w, tau = self.foothold_weight, self.time_constant
        if isinstance(w, bool) or not isinstance(w, int | float) or not 0.0 < w <= 1.0:
            raise ValueError(f"foothold_weight={w!r} must be a number in (0, 1]")
        if isinstance(tau, bool) or not isinstance(tau, int | float) or not tau > 0.0:
            raise ValueError(f"time_constant={tau!r} must be a number > 0")
        if not math.isfinite(tau):
            raise ValueError(f"time_constant={tau!r} must be finite")


class Feedback:
    """Running summaries of plan against reality (see the module docstring)."""

    def __init__(self, dt: float, cfg: FeedbackConfig | None = None):
        self.cfg = cfg or FeedbackConfig()
        self.alpha = min(1.0, dt / self.cfg.time_constant)
        """Weight of the newest control step in the averages."""
        self.vector = np.zeros(FEEDBACK_SIZE)
        """The features, in :data:`FEEDBACK_PARTS` order (updated in place)."""
        self._last = self.vector[0:4]
        self._mean = self.vector[4:8]
        self._tracking = self.vector[8:16]
        self._seen = [False] * C.N_LEGS
        self._started = False

    def reset(self) -> None:
        """Forget the episode so far."""
        self.vector[:] = 0.0
        self._seen = [False] * C.N_LEGS
        self._started = False

    def on_footholds(self, records: Iterable[FootholdRecord]) -> None:
        """Add touchdowns (each leg's error enters its last and averaged foothold error)."""
        w = self.cfg.foothold_weight
        for rec in records:
            leg, err = rec.leg, rec.error
            if self._seen[leg]:
                self._mean[leg] += w * (err - self._mean[leg])
            else:
                self._mean[leg] = err
                self._seen[leg] = True
            self._last[leg] = err

    def on_control_step(
        self, q: FloatArray, q_des: FloatArray, height: float, pitch: float, speed: float
    ) -> None:
        """Average one control step's joint tracking error (rad), trunk height (m), pitch
        (rad) and forward speed (m/s)."""
        a, v = self.alpha, self.vector
        if not self._started:
            self._tracking[:] = q - q_des
            v[16], v[17], v[18] = height, pitch, speed
            self._started = True
            return
        self._tracking += a * ((q - q_des) - self._tracking)
        v[16] += a * (height - v[16])
        v[17] += a * (pitch - v[17])
        v[18] += a * (speed - v[18])


def pitch_of(quat: FloatArray | list[float]) -> float:
    """Trunk pitch (rad, nose down positive about +y) of a (w, x, y, z) quaternion."""
    w, x, y, z = (float(c) for c in quat)
    s = 2.0 * (w * y - z * x)
    return math.asin(max(-1.0, min(1.0, s)))
