"""The controller's CPG (eqs 1-4) with the phase interventions of its extensions.

:class:`GaitCPG` is :class:`frog_env.cpg.CPG` plus the three ways the controller moves the
oscillators besides integrating them: an extra phase speed (the walk sequencer's hurry),
holding a leg just before lift-off (a gated lift-off), and placing the trot pattern at once
at a walk -> trot switch. The controller changes the CPG's state only through these methods.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env.cpg import CPG

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
RF = C.LEG_INDEX["RF"]


class GaitCPG(CPG):
    """:class:`frog_env.cpg.CPG` with the controller's phase interventions."""

    def set_phase_rate(self, rate: FloatArray) -> None:
        """Extra phase speed (rad/s) per leg from the next :meth:`step` on (0: eqs 1-4)."""
        self.phase_rate = rate

    def in_swing(self) -> BoolArray:
        """Legs in swing (y < 0, phi in (pi, 2 pi))."""
        return self.state[:, 1] < 0.0

    def in_stance(self) -> BoolArray:
        """Legs in stance (y >= 0)."""
        return self.state[:, 1] >= 0.0

    def hold_before_lift_off(self, legs: BoolArray, margin: float) -> None:
        """Put ``legs`` back to phase pi - ``margin`` (still stance) on their radius."""
        phi = np.where(legs, np.pi - margin, self.phases())
        r = np.hypot(self.state[:, 0], self.state[:, 1])
        back = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
        self.state = np.where(legs[:, None], back, self.state)

    def align_trot(self, duty_factor: float) -> bool:
        """At a walk -> trot switch (RF has just lifted off): LH takes RF's state (it lifts
        off with it), LF and RH go to the trot's mid-stance, half a cycle behind RF. Only if
        LF, LH and RH are in stance; True if it moved them."""
        state = self.state.copy()
        in_stance = state[:, 1] >= 0.0
        lf, lh, rh = (C.LEG_INDEX[leg] for leg in ("LF", "LH", "RH"))
        if not np.all(in_stance[[lf, lh, rh]]):
            return False
        r = np.hypot(state[:, 0], state[:, 1])
        mid = np.pi * (duty_factor - 0.5) / duty_factor  # uniform phase duty - 1/2 of a cycle
        state[lh] = state[RF]
        for i in (lf, rh):
            state[i] = (r[i] * np.cos(mid), r[i] * np.sin(mid))
        self.state = state
        return True
