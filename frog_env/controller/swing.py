"""Per control step: where each swing lands, and its forward amplitude (eqs 7-8).

At lift-off, and again at every control step of the swing, each swinging leg's theta+_i
(eq. 7) or short-step saturation u_i (eq. 8) is solved so that the foot lands on its planned
world foothold given where the hip really is and how fast the trunk really moves (the loop
is closed on reality, not on the plan). Stops and walks move the landing point itself: a
stop lands a swing under its hip (clear of zones), a walk keeps it up with the trunk.
Its switches: :class:`SwingConfig` (``ControllerConfig.swing``); the walk's ``follow_trunk``
is the period planner's (``ControllerConfig.gait_plan``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import libm
from frog_env.amplitude import Amplitudes
from frog_env.checks import check_fields, check_non_negative
from frog_env.scalar import clamp

from .map_view import MapView
from .oscillator import GaitCPG
from .sensors import Sensors

if TYPE_CHECKING:
    from .config import ControllerConfig

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class SwingConfig:
    """The swing retargeting (read by :class:`SwingRetarget`; ``stop_clear_of_zones`` also
    by :meth:`~frog_env.controller.walk_gates.WalkGates.gate_stop`)."""

    foothold_feedback: bool = True
    """Retarget theta+ during each swing from the measured hip and trunk velocity (else the
    planned eq. 7 amplitude is used open loop, as in the paper)."""
    max_foothold_correction: float = 0.05
    """Largest change (m) of a landing point, relative to the hip, made by the retargeting:
    the foot stays near where eq. 7 puts it, so it keeps catching the trunk."""
    max_foothold_correction_walk: float = 0.3
    """The same bound in walk periods: three feet carry the trunk, so the swing foot may go
    wherever the planner wants it (landing precisely at obstacle edges)."""
    stop_clear_of_zones: bool = True
    """Extension (session 11): a stop never swings a foot back across a zone. A leg about to
    lift off whose stop swing would stays planted (``WalkGates.gate_stop``), a swing already
    in the air that lifted off beyond such a zone steps in place
    (:meth:`SwingRetarget.stop_foothold`); a foot that had just strided over a small mark
    before the strip was otherwise sent back under its hip, into the mark
    (docs/paper-mapping.md, section 5, "Stop."). False: every leg makes its stop swing, to
    under its hip or behind the zone that point lies in."""

    def __post_init__(self) -> None:
        check_fields(self)
        check_non_negative(self, ("max_foothold_correction", "max_foothold_correction_walk"))

    @classmethod
    def paper(cls) -> SwingConfig:
        """The planned eq. 7-8 amplitudes open loop, and no stop rule about zones."""
        return cls(foothold_feedback=False, stop_clear_of_zones=False)


class SwingRetarget:
    """Planned and current landing points, lift-off points, and theta+_i, u_i of each leg."""

    def __init__(self, cfg: ControllerConfig, dt: float) -> None:
        self.cfg, self.dt = cfg, dt
        hips = np.asarray(C.HIP_X, dtype=np.float64)
        self.footholds = hips.copy()
        """World x (m) the period's plan puts each foot at (``follow_trunk`` may move it)."""
        self.targets = hips.copy()
        """World x (m) each foot's current or last swing is aimed at."""
        self.theta_plus = np.zeros(C.N_LEGS)
        """Forward amplitude theta+_i (rad) of each leg's current or last swing."""
        self.u = np.zeros(C.N_LEGS)
        """Short-step length u_i (m) of eq. 8."""
        self.lift_off_x = hips.copy()
        """World x (m) of each foot at its last lift-off."""
        self.stop_swings = np.zeros(C.N_LEGS, dtype=bool)
        """Legs that have made (or were planted instead of) their swing of the stop."""
        self.clip_events = 0
        """Control steps x legs whose retargeted amplitude hit ``max_amplitude``."""
        self._swing_time = np.zeros(C.N_LEGS)

    def reset(self, feet_x: FloatArray) -> None:
        """Start of an episode: every foot planned where it stands."""
        self.footholds = feet_x.copy()
        self.targets = feet_x.copy()

    def landing(self, leg: int) -> float:
        """Where (m ahead of its hip) ``leg``'s swing was commanded to land:
        ``L sin(theta+) - u``."""
        L = self.cfg.amplitude.leg_length
        return float(L * np.sin(self.theta_plus[leg]) - self.u[leg])

    def lift_off(self, legs: BoolArray, feet_x: FloatArray, stopping: bool) -> None:
        """``legs`` lift off now (their swing clocks restart), then a control step passes."""
        for i in np.nonzero(legs)[0]:
            self._swing_time[i] = 0.0
            self.lift_off_x[i] = feet_x[i]
            if stopping:
                self.stop_swings[i] = True
        self._swing_time += self.dt

    def plant(self, legs: BoolArray) -> None:
        """``legs`` make their stop swing by staying planted."""
        self.stop_swings |= legs

    def resume(self) -> None:
        """A stop is called off (the next plan walks on): no stop swing made."""
        self.stop_swings[:] = False

    def stop_foothold(self, leg: int, hip_td: float, view: MapView | None) -> float:
        """Where a swing caught by a stop lands: under its hip at touchdown ``hip_td``, or
        behind the zone that point lies in (:meth:`MapView.stop_target`); at its lift-off x
        (in place) if a zone lies between it and that point: a foot that has just strided
        over a small mark ahead of the strip otherwise swung back across the mark and often
        landed in it (docs/paper-mapping.md, section 5, "Stop."; the in-place rule is
        ``SwingConfig.stop_clear_of_zones``)."""
        if view is None:
            return hip_td
        target = view.stop_target(leg, hip_td)
        if not self.cfg.swing.stop_clear_of_zones:
            return target
        lift = float(self.lift_off_x[leg])
        return lift if view.crosses_back(leg, target, lift) else target

    def follow_trunk(self, leg: int, hip_td: float, view: MapView | None) -> None:
        """Extension (walk): a swing whose planned foothold lies more than ``follow_back``
        behind where its hip will be at touchdown lands there instead, if that point is
        free and within A_max of the lift-off point (else at the near edge of the forbidden
        interval in the way, if that is still ahead of the plan). The plan was made at the
        period start; the trunk may have come forward since (a stride's trunk target, or
        momentum from a trot), and a foot set down far behind it cannot hold it."""
        cfg = self.cfg
        planned = float(self.footholds[leg])
        floor = min(hip_td - cfg.gait_plan.follow_back, self.lift_off_x[leg] + cfg.planner.max_step)
        if planned >= floor or view is None:
            return
        edge = view.near_edge(leg, floor)
        if edge is not None:
            floor = edge
        if floor > planned:
            self.footholds[leg] = floor

    def retarget(
        self,
        cpg: GaitCPG,
        sensors: Sensors,
        view: MapView | None,
        planned: Amplitudes,
        trunk_v: float,
        phase: tuple[bool, bool, bool],
    ) -> None:
        """Eq. 7 / eq. 8 for every leg in swing, from the measured hip and trunk velocity
        ``trunk_v`` (m/s); ``phase`` = (gating, stopping, walk_period). Without
        ``foothold_feedback`` the planned amplitudes are used open loop (the paper)."""
        in_swing = cpg.in_swing()
        if not in_swing.any():
            return
        gating, stopping, walk_period = phase
        cfg = self.cfg
        tp, u = self.theta_plus.copy(), self.u.copy()
        if not cfg.swing.foothold_feedback:
            tp[in_swing] = planned.theta_plus[in_swing]
            u[in_swing] = planned.u[in_swing]
            self.targets[in_swing] = self.footholds[in_swing]
            self.theta_plus, self.u = tp, u
            return
        L = cfg.amplitude.leg_length
        lim = np.sin(cfg.amplitude.max_amplitude)
        swing = cfg.swing
        lim_c = swing.max_foothold_correction_walk if walk_period else swing.max_foothold_correction
        hips = sensors.hips_x
        t_swing = np.pi / cpg.cfg.omega_swing
        remaining = np.clip(t_swing - self._swing_time, 0.0, None)
        for i in np.nonzero(in_swing)[0]:
            hip_td = hips[i] + trunk_v * remaining[i]
            if gating and cfg.gait_plan.follow_trunk > 0.0:
                self.follow_trunk(int(i), hip_td, view)
            target = self.footholds[i] if not stopping else self.stop_foothold(int(i), hip_td, view)
            self.targets[i] = target
            nominal = L * np.sin(planned.theta_plus[i]) - planned.u[i]
            offset = nominal + clamp(target - hip_td - nominal, -lim_c, lim_c)
            ratio = offset / L
            if abs(ratio) > lim:
                self.clip_events += 1
            ratio = clamp(ratio, -lim, lim)
            if ratio >= 0:
                tp[i], u[i] = libm.asin(ratio), 0.0
            else:
                tp[i], u[i] = 0.0, -ratio * L
        self.theta_plus, self.u = tp, u
