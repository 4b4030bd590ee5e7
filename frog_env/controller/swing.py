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

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import libm
from frog_env.amplitude import Amplitudes
from frog_env.checks import check_fields, check_non_negative

from .map_view import MapView
from .oscillator import GaitCPG
from .sensors import Sensors

if TYPE_CHECKING:
    from .config import ControllerConfig

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
Phase = tuple[bool, bool, bool]
"""(gating, stopping, walk_period) of the control step."""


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
        ``foothold_feedback`` the planned amplitudes are used open loop (the paper).
        (:func:`retarget_kernel`; :func:`retarget_together` for a batch.)"""
        retarget_together([SwingStep(self, cpg, sensors, view, planned, trunk_v, phase)])

    def _open_loop(self, in_swing: BoolArray, planned: Amplitudes) -> None:
        """The paper: the swing legs take the planned amplitudes and footholds."""
        tp, u = self.theta_plus.copy(), self.u.copy()
        tp[in_swing] = planned.theta_plus[in_swing]
        u[in_swing] = planned.u[in_swing]
        self.targets[in_swing] = self.footholds[in_swing]
        self.theta_plus, self.u = tp, u

    def _aim(
        self, in_swing: BoolArray, hip_td: FloatArray, view: MapView | None, phase: Phase
    ) -> None:
        """Each swing leg's landing point (``targets``): its planned foothold, moved up to
        the trunk in a gated walk (:meth:`follow_trunk`) or to the stop's foothold
        (:meth:`stop_foothold`); ``hip_td``: where each hip will be at touchdown."""
        gating, stopping, _ = phase
        follow = gating and self.cfg.gait_plan.follow_trunk > 0.0
        if not (follow or stopping):
            self.targets = np.where(in_swing, self.footholds, self.targets)
            return
        for i in np.nonzero(in_swing)[0]:
            if follow:
                self.follow_trunk(int(i), hip_td[i], view)
            target = (
                self.footholds[i] if not stopping else self.stop_foothold(int(i), hip_td[i], view)
            )
            self.targets[i] = target

    def _correction_bound(self, phase: Phase) -> float:
        """The largest landing change (m) of the retargeting in this period's gait."""
        swing = self.cfg.swing
        return swing.max_foothold_correction_walk if phase[2] else swing.max_foothold_correction


def retarget_kernel(
    in_swing: BoolArray,
    targets: FloatArray,
    hip_td: FloatArray,
    planned_theta_plus: FloatArray,
    planned_u: FloatArray,
    theta_plus: FloatArray,
    u: FloatArray,
    leg_length: float | FloatArray,
    lim: float | FloatArray,
    lim_c: float | FloatArray,
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """(theta+, u, legs that hit the amplitude bound) of the swing legs (eq. 7 / eq. 8,
    ``(..., 4)`` rows; the others keep ``theta_plus`` and ``u``): the landing point
    ``targets`` relative to the hip at touchdown ``hip_td``, changed by at most ``lim_c``
    (m) from where the planned amplitudes (``planned_*``) put it, with ``|sin theta+|`` at
    most ``lim``; a landing behind the hip is a short step u (eq. 8). Per-robot numbers are
    scalars for one robot or ``(k, 1)`` columns for a batch."""
    nominal = leg_length * np.sin(planned_theta_plus) - planned_u
    offset = nominal + np.clip(targets - hip_td - nominal, -lim_c, lim_c)
    ratio = offset / leg_length
    hit = in_swing & (np.abs(ratio) > lim)
    ratio = np.clip(ratio, -lim, lim)
    ahead = ratio >= 0
    tp = np.where(in_swing, np.where(ahead, libm.asin(ratio), 0.0), theta_plus)
    short = np.where(in_swing, np.where(ahead, 0.0, -ratio * leg_length), u)
    return tp, short, hit


@dataclass(slots=True)
class SwingStep:
    """One robot's swing retargeting of a control step (:meth:`SwingRetarget.retarget`'s
    arguments): a lockstep request (:mod:`frog_env.lockstep`) that the controller yields in
    its ``finish_steps``, served for a batch by :meth:`serve_batch`."""

    swing: SwingRetarget
    cpg: GaitCPG
    sensors: Sensors
    view: MapView | None
    planned: Amplitudes
    trunk_v: float
    phase: Phase

    @staticmethod
    def serve_batch(reqs: Sequence[SwingStep]) -> list[None]:
        """Serve ``reqs`` (distinct robots) together; each robot's state changes exactly as
        it would alone."""
        retarget_together(reqs)
        return [None] * len(reqs)


def _rows(arrays: list[FloatArray]) -> FloatArray:
    """Per-robot arrays as the rows of one batch array (one robot: a view of its own)."""
    return arrays[0][None] if len(arrays) == 1 else np.array(arrays)


def _column(values: list[float]) -> FloatArray | float:
    """Per-robot numbers as a ``(k, 1)`` column (one robot: the number)."""
    return values[0] if len(values) == 1 else np.array(values)[:, None]


def retarget_together(reqs: Sequence[SwingStep]) -> None:
    """:meth:`SwingRetarget.retarget` of every request's robot: the landing points robot by
    robot (their map queries), the amplitudes of all robots with their swing legs in one
    :func:`retarget_kernel` call (one robot: on its own arrays). Each robot gets the bits
    it gets alone."""
    live, swinging = [], []
    for r in reqs:
        in_swing = r.cpg.in_swing()
        if not in_swing.any():
            continue
        if not r.swing.cfg.swing.foothold_feedback:
            r.swing._open_loop(in_swing, r.planned)
            continue
        live.append(r)
        swinging.append(in_swing)
    if not live:
        return
    sws = [r.swing for r in live]
    in_swing = _rows(swinging)
    t_swing = _column([np.pi / r.cpg.cfg.omega_swing for r in live])
    remaining = np.clip(t_swing - _rows([sw._swing_time for sw in sws]), 0.0, None)
    hip_td = (
        _rows([r.sensors.hips_x for r in live]) + _column([r.trunk_v for r in live]) * remaining
    )
    for j, (r, sw) in enumerate(zip(live, sws, strict=True)):
        sw._aim(in_swing[j], hip_td[j], r.view, r.phase)
    cfgs = [sw.cfg for sw in sws]
    tp, u, hit = retarget_kernel(
        in_swing,
        _rows([sw.targets for sw in sws]),
        hip_td,
        _rows([r.planned.theta_plus for r in live]),
        _rows([r.planned.u for r in live]),
        _rows([sw.theta_plus for sw in sws]),
        _rows([sw.u for sw in sws]),
        _column([c.amplitude.leg_length for c in cfgs]),
        _column([np.sin(c.amplitude.max_amplitude) for c in cfgs]),
        _column([sw._correction_bound(r.phase) for r, sw in zip(live, sws, strict=True)]),
    )
    hits = np.count_nonzero(hit, axis=-1).tolist()
    for j, sw in enumerate(sws):
        sw.theta_plus, sw.u = tp[j], u[j]
        sw.clip_events += hits[j]
