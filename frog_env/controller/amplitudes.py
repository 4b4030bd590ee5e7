"""Once per gait period: the planned amplitudes of eqs 6-7 (the amplitude stage).

From the committed steps S_i and hip displacement H the period's forward (theta+) and
backward (theta-) amplitudes and eq. 8's short-step length u (``frog_env.amplitude.adjust``).
The swing stage retargets theta+ from them during each swing; the stance stage starts each
stance from their theta- in the planned stance mode.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import libm
from frog_env.amplitude import AmplitudeConfig, Amplitudes, adjust

FloatArray = NDArray[np.float64]


class PeriodAmplitudes:
    """The period's planned amplitudes, carried from period to period (eq. 6 needs the last)."""

    def __init__(self, cfg: AmplitudeConfig) -> None:
        self.cfg = cfg
        self.planned = Amplitudes.zeros()
        self.clip_events = 0
        """Legs whose planned amplitude hit ``max_amplitude`` (counted per period)."""

    def start_symmetric(self, hip_travel: float) -> None:
        """Start eq. 6 from the steady-trot split in which a foot lands as far ahead of its
        hip as it lifts off behind, for a stance hip travel ``hip_travel`` (m).

        Eq. 6 carries each leg's theta+/theta- split from period to period unchanged, so its
        initial condition decides the split forever; the standstill zeros give each trot pair
        a lopsided split under the paper's H-halving."""
        th = float(libm.asin(0.5 * hip_travel / self.cfg.leg_length))
        self.planned = Amplitudes(np.full(C.N_LEGS, th), np.full(C.N_LEGS, th))

    def plan(self, steps: FloatArray, H: float, duty: float) -> None:
        """Eqs 6-7 (+ the H rules and eq. 8's u) for this period, in the hip frame.

        The hip moves ``duty x H`` during a stance (eq. 6's k_H) and the rest of the period's
        H while a leg swings, so the hip-frame swing of eq. 7 is ``S_i - (1 - duty) H``.
        """
        S_rel = np.asarray(steps) - (1.0 - duty) * H
        prev = self.planned
        self.planned = adjust(duty * H, S_rel, prev, self.cfg) if H > 0 else Amplitudes.zeros()
        self.clip_events += int(np.count_nonzero(self.planned.clipped))

    def steer(self, sweep: FloatArray) -> None:
        """Add ``sweep`` (m) to each leg's planned stance sweep through its theta-."""
        cfg = self.cfg
        lim = np.sin(cfg.max_amplitude)
        ratio = np.sin(self.planned.theta_minus) + sweep / cfg.leg_length
        theta_minus = libm.asin(np.clip(ratio, 0.0, lim))
        self.planned = Amplitudes(
            self.planned.theta_plus, theta_minus, self.planned.u, self.planned.clipped
        )
