"""Per control step: the stance legs' backward amplitudes theta-_i (eq. 6) and leg angles.

At touchdown each leg takes its theta-_i. In the paper's planned stance it is the period's
eq. 6 value and the stance follows the CPG phase. In the velocity stance (extension, walk
periods by default) the sweep is computed each control step instead: one trunk reference
``x_des`` advances at the commanded trunk speed (kept within ``anchor_lead`` /
``anchor_lag`` of the measured trunk), and each stance foot's leg angle is the one that puts
the foot at the world x where it first touched the ground (its anchor) with the hip at the
reference. All stance legs then agree on where the trunk should be (no internal forces that
rock the trunk onto a diagonal), and a foot that loses load stays over its anchor instead of
drifting with the trunk; theta-_i is where the sweep has got to when the leg lifts off
(eq. 6's k_H is the integral of the commanded speed over the stance).

Its switches: :class:`StanceConfig` (``ControllerConfig.stance``) and
:class:`GroundSeekConfig` (``ControllerConfig.seek``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final, Literal

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import libm
from frog_env.checks import check_fields, check_non_negative
from frog_env.scalar import clamp

from .map_view import MapView, keep_out_edges
from .oscillator import GaitCPG
from .sensors import Sensors

if TYPE_CHECKING:
    from .config import ControllerConfig

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
GROUND_SEEK_HEIGHT = 0.003
"""A stance foot more than this (m) above the ground is hanging (ground seeking)."""


@dataclass(frozen=True)
class StanceConfig:
    """How theta-_i is chosen, and the anchored velocity stance's extensions (read by
    :class:`StanceSweep`; ``zone_clamp`` also by the controller's
    :class:`~frog_env.controller.map_view.MapView`)."""

    stance_mode: Literal["planned", "walk_velocity"] = "walk_velocity"
    """How theta-_i is chosen at touchdown. "planned": the period's eq. 6 value from the
    planned previous amplitudes (the paper). "walk_velocity" (default, extension): in walk
    periods the anchored velocity stance (:mod:`frog_env.controller.stance`), in trot periods
    "planned"."""
    anchor_lead: float = 0.03
    """Largest distance (m) the anchored sweep's trunk reference may run ahead of the
    measured trunk: the push the stance legs give it."""
    anchor_lag: float = 0.06
    """Largest distance (m) the reference may lag behind the measured trunk: a trunk that runs
    ahead of it is braked by the stance legs, but not pulled back further than this."""
    stop_anchor_lag: float = 0.12
    """Extension: ``anchor_lag`` (m) while stopping, so the stance legs brake a trunk still
    moving at the stop instead of letting it drag their reference along
    (docs/paper-mapping.md, section 5, "Stop."). Equal to ``anchor_lag``: off."""
    hold_landing: bool = True
    """Extension (velocity stance): a foot whose swing has ended before it touched the
    ground keeps its world x (and seeks the ground) instead of its leg angle, with which it
    moves forward with the trunk and comes down ahead of its foothold."""
    hold_landing_trot: bool = True
    """Extension: in a trot period, a foot whose swing ends before it touches the ground,
    with a forbidden interval (inflated by the planner's margin) within
    ``hold_landing_reach`` ahead of it, takes the velocity stance for the rest of that
    stance, so ``hold_landing`` keeps it at its world x until it lands; False: the planned
    stance from touchdown on (measured: docs/paper-mapping.md, section 5)."""
    hold_landing_reach: float = 0.2
    """How far ahead of the foot (m) a zone makes ``hold_landing_trot`` act (unbounded, it
    changed the flat-ground trot: docs/paper-mapping.md)."""
    stance_brake: float = 0.06
    """Extension (rad): in the velocity stance the commanded trunk speed fades to 0 as the
    most swept-back stance leg comes within this angle of the amplitude bound. The clipped
    leg otherwise stays put while the trunk keeps moving over it, the feet end up far behind
    the hips and the robot tips. 0 disables it."""
    zone_clamp: float = 0.02
    """Extension (m): an anchored stance foot is never commanded into a forbidden interval
    inflated by this; less than the planner's margin, so a foot at an inflated edge is
    untouched. 0 disables it."""

    def __post_init__(self) -> None:
        check_fields(self)
        check_non_negative(
            self,
            (
                "anchor_lead",
                "anchor_lag",
                "stop_anchor_lag",
                "hold_landing_reach",
                "stance_brake",
                "zone_clamp",
            ),
        )

    @classmethod
    def paper(cls) -> StanceConfig:
        """The paper's planned eq. 6 stance in every period, and every velocity-stance
        extension off (they act only in it, but each is off in its own right too)."""
        base = cls()
        return cls(
            stance_mode="planned",
            stop_anchor_lag=base.anchor_lag,
            hold_landing=False,
            hold_landing_trot=False,
            stance_brake=0.0,
            zone_clamp=0.0,
        )

    def velocity_stance(self, walk_period: bool) -> bool:
        """Whether the stance legs follow the commanded trunk speed in a walk (True) or trot
        (False) period (``stance_mode``)."""
        return self.stance_mode == "walk_velocity" and walk_period


@dataclass(frozen=True)
class GroundSeekConfig:
    """Extension: ground seeking of the velocity stance's hanging feet (read by
    :meth:`StanceSweep.seek_ground`)."""

    ground_seek: bool = True
    """Extension: lengthen a stance leg whose foot hangs in the air
    (:meth:`frog_env.controller.stance.StanceSweep.seek_ground`)."""
    seek_rate: float = 0.15
    """Lengthening speed (m/s) of a hanging stance leg."""
    seek_relax_rate: float = 0.05
    """Speed (m/s) at which the lengthening relaxes once the foot is loaded or swings."""
    max_extension: float = 0.04
    """Largest lengthening (m)."""

    def __post_init__(self) -> None:
        check_fields(self)
        check_non_negative(self, ("seek_rate", "seek_relax_rate", "max_extension"))

    @classmethod
    def paper(cls) -> GroundSeekConfig:
        """No ground seeking: the legs keep the stance knee flexion."""
        return cls(ground_seek=False)


class StanceSweep:
    """theta-_i of each leg, and the velocity stance's angles, anchors and leg lengthening."""

    def __init__(self, cfg: ControllerConfig, dt: float) -> None:
        self.cfg, self.dt = cfg, dt
        self.theta_minus = np.zeros(C.N_LEGS)
        """Backward amplitude theta-_i (rad) of each leg's current or last stance."""
        self.velocity = np.zeros(C.N_LEGS, dtype=bool)
        """Legs whose current stance follows the commanded trunk speed (set at touchdown or
        at a switch into a velocity-stance period; kept until lift-off)."""
        self.angle = np.zeros(C.N_LEGS)
        """Leg angle (rad) of each velocity-stance leg."""
        self.anchor = np.zeros(C.N_LEGS)
        """World x (m) where each velocity-stance foot first touched the ground."""
        self.extension = np.zeros(C.N_LEGS)
        """Leg lengthening (m) of the ground seeking (``ground_seek``)."""
        self.x_des = 0.0
        """Trunk reference (m) of the anchored sweep."""
        self.clip_events = 0
        """Control steps x legs whose sweep hit ``max_amplitude``."""
        self._had_contact = np.zeros(C.N_LEGS, dtype=bool)
        self._anchored = np.zeros(C.N_LEGS, dtype=bool)
        self._pending = np.zeros(C.N_LEGS, dtype=bool)
        self._steer_acc = np.zeros(C.N_LEGS)
        self._lim = float(np.sin(cfg.amplitude.max_amplitude))
        """sin of the amplitude bound: the largest |offset| / leg length of the sweep."""

    # ---- phase events ---------------------------------------------------------------------
    def start(
        self,
        leg: int,
        sensors: Sensors,
        view: MapView | None,
        velocity_period: bool,
        landing: float,
        planned_theta_minus: float,
    ) -> None:
        """Touchdown of ``leg``: its theta-_i (eq. 6).

        Planned stance: the period's eq. 6 value ``planned_theta_minus``. Velocity stance
        (``velocity_period``, or a trot foot still in the air near a zone: ``hold_landing_trot``,
        which reads the map and so not in "blind" mode): the sweep starts from the angle of
        the ``landing`` (m ahead of the hip) this swing commanded."""
        cfg = self.cfg
        tm = self.theta_minus.copy()
        airborne = (
            cfg.stance.hold_landing_trot
            and cfg.mode == "planner"
            and bool(sensors.forces[leg] <= C.CONTACT_THRESHOLD)
            and self._zone_ahead(leg, sensors, view, cfg.stance.hold_landing_reach)
        )
        self.velocity[leg] = velocity_period or airborne
        if not self.velocity[leg]:
            tm[leg] = planned_theta_minus
        else:
            L = cfg.amplitude.leg_length
            self.angle[leg] = float(libm.asin(clamp(landing / L, -1.0, 1.0)))
        self.theta_minus = tm

    @staticmethod
    def _zone_ahead(leg: int, sensors: Sensors, view: MapView | None, reach: float) -> bool:
        """Whether a planning interval of ``leg``'s track meets the stretch from its foot to
        ``reach`` (m) ahead of it."""
        if view is None:
            return False
        x = float(sensors.feet_x[leg])
        return view.meets(leg, x, x + reach)

    def follow_from(self, legs: BoolArray, angles: FloatArray) -> None:
        """``legs`` (in stance) switch to the velocity sweep from leg ``angles`` (rad): the
        ones they are commanded at now, so no target jumps."""
        self.angle = np.where(legs, angles, self.angle)
        self.velocity |= legs

    def hold_leg(self, leg: int, angle: float) -> None:
        """``leg`` waits in a velocity stance at leg ``angle`` (rad)."""
        self.angle[leg] = angle
        self.velocity[leg] = True

    def release(self, leg: int) -> None:
        """``leg`` leaves the velocity stance (it lifts off)."""
        self.velocity[leg] = False

    # ---- per control step -----------------------------------------------------------------
    def brake(self, cpg: GaitCPG, lifting: int | None) -> float:
        """Factor in [0, 1] on the commanded trunk speed (``stance_brake``): it fades to 0 as
        the most swept-back velocity-stance leg (except ``lifting``, about to lift off: the
        trunk may come over it) comes within ``stance_brake`` of the amplitude bound."""
        cfg = self.cfg
        sweeping = self.velocity & cpg.in_stance()
        if lifting is not None:
            sweeping[lifting] = False
        if not sweeping.any():
            return 1.0
        room = float(np.min(self.angle[sweeping])) + cfg.amplitude.max_amplitude
        return clamp(room / cfg.stance.stance_brake, 0.0, 1.0)

    def seek_ground(self, sensors: Sensors) -> None:
        """Extension: a foot that should carry load (velocity stance) but hangs in the air
        lengthens its leg until it touches; loaded feet and swings relax back
        (:func:`seek_kernel`).

        Four stiff position-controlled legs are a four-legged table: a 2 deg pitch or roll
        lifts one foot by 2-3 cm and the trunk rests on the other three, or on a diagonal.
        In a statically supported walk the foot left hanging is exactly the one the next
        lift-off needs on the ground (``SequencerConfig``'s support check).
        """
        seek = self.cfg.seek
        if not seek.ground_seek:
            return
        self.extension = seek_kernel(
            self.extension,
            self._anchored | self._pending,
            sensors.loaded,
            sensors.feet[:, 2],
            self.dt,
            seek,
        )

    def sweep(
        self,
        cpg: GaitCPG,
        sensors: Sensors,
        view: MapView | None,
        steer: FloatArray,
        v_cmd: float,
        stopping: bool,
    ) -> None:
        """The velocity stance's leg angles and theta-_i for this control step (module doc),
        with the heading correction ``steer`` (m per stance) added to the hip travel
        (:func:`sweep_kernel`, then :func:`angle_kernel`; :func:`sweep_together` for a
        batch)."""
        if not self.velocity.any():
            self._idle(sensors)
            return
        shift = self._advance_reference(sensors.trunk_x, v_cmd, stopping)
        swept = sweep_kernel(
            self._sweep_state(),
            cpg.in_stance(),
            sensors.loaded,
            sensors.feet_x,
            sensors.hips_x,
            steer,
            stopping,
            np.pi / cpg.cfg.omega_stance,
            shift,
            self.cfg.stance.hold_landing,
            self.dt,
            self.cfg.amplitude.leg_length,
        )
        self._keep_out(swept, sensors.hips_x, view)
        angle, theta_minus, hits = angle_kernel(
            swept, self.angle, self.theta_minus, self.cfg.amplitude.leg_length, self._lim
        )
        self._store(swept, angle, theta_minus, int(np.count_nonzero(hits)))

    # ---- the sweep's pieces, shared by one robot and a batch ------------------------------
    def _idle(self, sensors: Sensors) -> None:
        """No leg in the velocity stance: the reference rests on the trunk, no anchors."""
        self.x_des = sensors.trunk_x
        self._anchored[:] = False
        self._pending[:] = False

    def _advance_reference(self, x: float, v_cmd: float, stopping: bool) -> float:
        """Move the trunk reference ``x_des`` on at the commanded speed, within
        ``anchor_lead`` ahead of and the lag behind the measured trunk ``x`` (Python floats:
        the same bits alone and in a batch); its offset from the trunk (m)."""
        c = self.cfg.stance
        lag = c.stop_anchor_lag if stopping else c.anchor_lag
        self.x_des = clamp(self.x_des + max(v_cmd, 0.0) * self.dt, x - lag, x + c.anchor_lead)
        return self.x_des - x

    def _sweep_state(self) -> SweepState:
        """The state :func:`sweep_kernel` reads (this robot's own arrays, not copied)."""
        return SweepState(
            self.velocity, self._had_contact, self._anchored, self._pending, self.anchor,
            self._steer_acc, self.angle,
        )  # fmt: skip

    def _keep_out(self, swept: Swept, hips: FloatArray, view: MapView | None) -> None:
        """:meth:`keep_out_of_zones` on ``swept.offset`` (in place; it reads the anchors)."""
        if swept.held.any():
            self.anchor = swept.anchor
            swept.offset[...] = self.keep_out_of_zones(swept.held, swept.offset, hips, view)

    def _store(self, swept: Swept, angle: FloatArray, theta_minus: FloatArray, hits: int) -> None:
        """Keep this control step's sweep (one robot's rows)."""
        self.velocity = swept.velocity
        self._had_contact = swept.had_contact
        self.anchor = swept.anchor
        self._anchored = swept.anchored
        self._pending = swept.pending
        self._steer_acc = swept.steer_acc
        self.clip_events += hits
        self.angle = angle
        self.theta_minus = theta_minus

    def keep_out_of_zones(
        self, held: BoolArray, offset: FloatArray, hips: FloatArray, view: MapView | None
    ) -> FloatArray:
        """Extension (``zone_clamp``): hold each anchored stance foot's commanded world x
        (measured hip + ``offset``) out of the forbidden intervals of its track, inflated by
        ``zone_clamp``, on its anchor's side. A loaded foot does not move (the command only
        changes its force), but a foot that loses load goes where it is commanded, up to
        ``anchor_lag`` ahead of its anchor, and a foot planned at an edge touched down again
        inside the zone. A foot anchored inside a zone is left alone."""
        if not self.clamps(view):
            return offset
        return _clamp_offsets(held, offset, hips, view.keep_out(self.anchor, hips + offset))

    def clamps(self, view: MapView | None) -> bool:
        """Whether the zone clamp acts (``zone_clamp`` on, and a map to clamp against)."""
        return self.cfg.stance.zone_clamp > 0.0 and view is not None

    def angle_pair(self, v_cmd: float) -> AnglePair:
        """Velocity-stance leg angles (rad, NaN for the other legs) now and one control step
        later at ``v_cmd`` (for the feed-forward); None if no leg is in it
        (:func:`angles_kernel`)."""
        if not self.velocity.any():
            return (None, None)
        return angles_kernel(self.velocity, self.angle, self._lead(v_cmd))

    def _lead(self, v_cmd: float) -> float:
        """How far (sin of the leg angle) the sweep moves a stance foot back in one control
        step at ``v_cmd``."""
        return max(v_cmd, 0.0) * self.dt / self.cfg.amplitude.leg_length


AnglePair = tuple[FloatArray | None, FloatArray | None]
"""Velocity-stance leg angles (rad) now and one control step ahead; None: no leg in it."""


def angles_kernel(
    velocity: BoolArray, angle: FloatArray, lead: float | FloatArray
) -> tuple[FloatArray, FloatArray]:
    """(now, ahead): the ``velocity`` legs' angles, and those angles once their feet have
    moved back by ``lead`` (sin of the angle, :meth:`StanceSweep._lead`); NaN elsewhere."""
    ahead = libm.asin(np.clip(np.sin(angle) - lead, -1.0, 1.0))
    return np.where(velocity, angle, np.nan), np.where(velocity, ahead, np.nan)


def _clamp_offsets(
    held: BoolArray, offset: FloatArray, hips: FloatArray, edges: FloatArray
) -> FloatArray:
    """``offset`` with each held leg that has a zone clamp ``edges`` (not NaN) moved to it."""
    return np.where(held & ~np.isnan(edges), edges - hips, offset)


def _rows(arrays: list[FloatArray] | list[BoolArray]) -> NDArray[Any]:
    """Per-robot arrays as the rows of one batch array (``np.array`` copies a list several
    times faster than ``np.stack``)."""
    return np.array(arrays)


def _column(values: list[Any]) -> NDArray[Any]:
    """Per-robot numbers as a ``(k, 1)`` column, broadcast over the legs."""
    return np.array(values)[:, None]


def seek_kernel(
    extension: FloatArray,
    was_held: BoolArray,
    loaded: BoolArray,
    feet_z: FloatArray,
    dt: float | FloatArray,
    seek: GroundSeekConfig | Sequence[GroundSeekConfig],
) -> FloatArray:
    """The ground seeking's new leg lengthening (m, ``(..., 4)``): a foot held in the
    velocity stance (``was_held``, the last step's anchored or pending feet) that is not
    ``loaded`` and more than ``GROUND_SEEK_HEIGHT`` above the ground lengthens its leg at
    ``seek_rate``, the others relax at ``seek_relax_rate``, within ``[0, max_extension]``.
    ``dt`` and ``seek``: one robot's, or ``(k, 1)`` and one config per robot of a batch."""
    seeking = was_held & ~loaded & (feet_z - C.FOOT_RADIUS > GROUND_SEEK_HEIGHT)
    if isinstance(seek, GroundSeekConfig):
        up, down, top = seek.seek_rate, seek.seek_relax_rate, seek.max_extension
    else:
        up, down, top = (
            _column([getattr(c, name) for c in seek])
            for name in ("seek_rate", "seek_relax_rate", "max_extension")
        )
    rate = np.where(seeking, up, -down)
    return np.clip(extension + rate * dt, 0.0, top)


@dataclass(slots=True)
class SweepState:
    """What the sweep reads of :class:`StanceSweep` (arrays ``(..., 4)``)."""

    velocity: BoolArray
    had_contact: BoolArray
    anchored: BoolArray
    pending: BoolArray
    anchor: FloatArray
    steer_acc: FloatArray
    angle: FloatArray


@dataclass(slots=True)
class Swept:
    """What :func:`sweep_kernel` computes (new arrays ``(..., 4)``); ``offset`` is the
    commanded foot x from the hip (m), which the zone clamp may still change in place."""

    velocity: BoolArray
    had_contact: BoolArray
    anchored: BoolArray
    pending: BoolArray
    held: BoolArray
    anchor: FloatArray
    steer_acc: FloatArray
    offset: FloatArray


def sweep_kernel(
    state: SweepState,
    in_stance: BoolArray,
    loaded: BoolArray,
    feet_x: FloatArray,
    hips: FloatArray,
    steer: FloatArray,
    stopping: bool | BoolArray,
    t_stance: float | FloatArray,
    shift: float | FloatArray,
    hold_landing: bool | BoolArray,
    dt: float | FloatArray,
    leg_length: float | FloatArray,
) -> Swept:
    """The anchored velocity stance of one control step up to each held foot's commanded
    offset from its hip (module doc). Per-robot numbers are scalars for one robot or
    ``(k, 1)`` columns for a batch; ``shift`` is the trunk reference minus the trunk (m)."""
    velocity = state.velocity & in_stance
    had = (state.had_contact | loaded) & in_stance
    # Before its first contact the foot keeps its landing angle (it comes down where the
    # swing put it); after that it sweeps even when briefly unloaded, so a foot that
    # bounces stays where it is on the ground instead of travelling with the trunk.
    stance = in_stance & velocity & had
    # A foot whose swing has ended but that has not touched yet (the trunk is high or
    # pitched) holds its world x instead of its leg angle (``hold_landing``): with the
    # angle it travels with the trunk and comes down ahead of its foothold.
    pending = in_stance & velocity & ~had & hold_landing
    rate = np.where(stopping, 0.0, steer / t_stance)
    held = stance | pending
    new = (stance & ~state.anchored) | (pending & ~state.pending)
    anchor = np.where(new, feet_x, state.anchor)
    steer_acc = np.where(stance, state.steer_acc + rate * dt, 0.0)
    hip_des = hips + shift + steer_acc
    # A pending foot bears nothing: it is placed over its anchor from the measured hip.
    hip_at = np.where(pending, hips, hip_des)
    offset = np.where(held, anchor - hip_at, leg_length * np.sin(state.angle))
    return Swept(velocity, had, stance, pending, held, anchor, steer_acc, offset)


def angle_kernel(
    swept: Swept,
    angle: FloatArray,
    theta_minus: FloatArray,
    leg_length: float | FloatArray,
    lim: float | FloatArray,
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """(leg angles, theta-_i, legs that hit the amplitude bound): each held leg's angle puts
    its foot at ``swept.offset`` from the hip, at most ``asin(lim)`` back or forward."""
    held, offset = swept.held, swept.offset
    hit = held & (offset / leg_length < -lim)
    new_angle = np.where(held, libm.asin(np.clip(offset / leg_length, -lim, lim)), angle)
    return new_angle, np.where(held, -new_angle, theta_minus), hit


@dataclass(slots=True)
class StanceStep:
    """One robot's stance work of a control step: the ground seeking, then the sweep, of
    ``stance`` with its inputs; answered with :meth:`StanceSweep.angle_pair`. A lockstep
    request (:mod:`frog_env.lockstep`) that the controller yields in its ``finish_steps``,
    served for a batch by :meth:`serve_batch`."""

    stance: StanceSweep
    cpg: GaitCPG
    sensors: Sensors
    view: MapView | None
    steer: FloatArray
    v_cmd: float
    stopping: bool

    @staticmethod
    def serve_batch(reqs: Sequence[StanceStep]) -> list[AnglePair]:
        """Serve ``reqs`` (distinct robots) together: each robot's state changes exactly as
        it would alone, and each gets its :meth:`StanceSweep.angle_pair`. One robot runs the
        same kernels on its own arrays."""
        if len(reqs) == 1:
            r = reqs[0]
            r.stance.seek_ground(r.sensors)
            r.stance.sweep(r.cpg, r.sensors, r.view, r.steer, r.v_cmd, r.stopping)
            return [r.stance.angle_pair(r.v_cmd)]
        seek_ground_together([r.stance for r in reqs], [r.sensors for r in reqs])
        sweep_together(reqs)
        return angle_pairs_together(reqs)


def angle_pairs_together(reqs: Sequence[StanceStep]) -> list[AnglePair]:
    """:meth:`StanceSweep.angle_pair` of every request's robot (:func:`angles_kernel` over
    the robots with a velocity-stance leg, as one batch)."""
    out: list[AnglePair] = [(None, None)] * len(reqs)
    live = [j for j, r in enumerate(reqs) if r.stance.velocity.any()]
    if not live:
        return out
    sts = [reqs[j].stance for j in live]
    now, ahead = angles_kernel(
        _rows([st.velocity for st in sts]),
        _rows([st.angle for st in sts]),
        _column([st._lead(reqs[j].v_cmd) for j, st in zip(live, sts, strict=True)]),
    )
    for i, j in enumerate(live):
        out[j] = (now[i], ahead[i])
    return out


def seek_ground_together(sweeps: Sequence[StanceSweep], sensors: Sequence[Sensors]) -> None:
    """:meth:`StanceSweep.seek_ground` of robots ``sweeps`` with their ``sensors``, as one
    batch of ``(k, 4)`` rows (:func:`seek_kernel`)."""
    pairs = [(st, sn) for st, sn in zip(sweeps, sensors, strict=True) if st.cfg.seek.ground_seek]
    if not pairs:
        return
    ext = seek_kernel(
        _rows([st.extension for st, _ in pairs]),
        _rows([st._anchored | st._pending for st, _ in pairs]),
        _rows([sn.loaded for _, sn in pairs]),
        _rows([sn.feet[:, 2] for _, sn in pairs]),
        _column([st.dt for st, _ in pairs]),
        [st.cfg.seek for st, _ in pairs],
    )
    for j, (st, _) in enumerate(pairs):
        st.extension = ext[j]


_STATE_FIELDS: Final = (
    "velocity", "_had_contact", "_anchored", "_pending", "anchor", "_steer_acc", "angle",
)  # fmt: skip
"""The :class:`StanceSweep` fields behind :class:`SweepState`, in its order."""


def sweep_together(reqs: Sequence[StanceStep]) -> None:
    """:meth:`StanceSweep.sweep` of every request's robot, as one batch of ``(k, 4)`` rows
    (:func:`sweep_kernel`, :func:`angle_kernel`): per-robot numbers as ``(k, 1)`` columns,
    the trunk reference advanced robot by robot in Python floats, and the zone clamp asking
    each robot's own map view, so that each robot gets the bits it gets alone."""
    live = []
    for r in reqs:
        if r.stance.velocity.any():
            live.append(r)
        else:
            r.stance._idle(r.sensors)
    if not live:
        return
    sts = [r.stance for r in live]
    cfgs = [st.cfg for st in sts]
    L = _column([c.amplitude.leg_length for c in cfgs])
    shift = [
        st._advance_reference(r.sensors.trunk_x, r.v_cmd, r.stopping)
        for r, st in zip(live, sts, strict=True)
    ]
    state = SweepState(*(_rows([getattr(st, name) for st in sts]) for name in _STATE_FIELDS))
    hips = _rows([r.sensors.hips_x for r in live])
    swept = sweep_kernel(
        state,
        _rows([r.cpg.in_stance() for r in live]),
        _rows([r.sensors.loaded for r in live]),
        _rows([r.sensors.feet_x for r in live]),
        hips,
        _rows([r.steer for r in live]),
        _column([r.stopping for r in live]),
        _column([np.pi / r.cpg.cfg.omega_stance for r in live]),
        _column(shift),
        _column([c.stance.hold_landing for c in cfgs]),
        _column([st.dt for st in sts]),
        L,
    )
    clamped = [j for j, (st, r) in enumerate(zip(sts, live, strict=True)) if st.clamps(r.view)]
    if clamped:
        views = [live[j].view.clamped_legs for j in clamped]  # type: ignore[union-attr]
        zones = np.full((len(clamped), C.N_LEGS, max(v.shape[1] for v in views), 2), np.nan)
        for i, v in enumerate(views):
            zones[i, :, : v.shape[1]] = v
        rows = np.array(clamped)
        h, off = hips[rows], swept.offset[rows]
        edges = keep_out_edges(zones, swept.anchor[rows], h + off)
        swept.offset[rows] = _clamp_offsets(swept.held[rows], off, h, edges)
    rows_of = [Swept(*(getattr(swept, f)[j] for f in Swept.__slots__)) for j in range(len(live))]
    angle, theta_minus, hit = angle_kernel(
        swept,
        state.angle,
        _rows([st.theta_minus for st in sts]),
        L,
        _column([st._lim for st in sts]),
    )
    hits = np.count_nonzero(hit, axis=1).tolist()
    for j, (st, row) in enumerate(zip(sts, rows_of, strict=True)):
        st._store(row, angle[j], theta_minus[j], hits[j])
