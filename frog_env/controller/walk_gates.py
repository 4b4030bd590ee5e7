"""Per control step in a walk or a stop: which lift-offs may happen (extension).

The paper's walk lifts one leg at a time in its sequence. With CPG phases alone, two legs
may cross lift-off together or a foot may lift before the trunk has come forward over its
support; :class:`WalkGates` holds such a leg just before lift-off until it is its turn, the
other feet are down and the trunk has come far enough (``frog_env.sequencer``). In a stop it
lets one leg go at a time, and keeps planted a foot whose stop swing would cross a zone.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import sequencer
from frog_env.cpg import gait_offsets

from .map_view import MapView
from .oscillator import GaitCPG
from .sensors import Sensors

if TYPE_CHECKING:
    from .config import ControllerConfig

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
RF = C.LEG_INDEX["RF"]
LEG_IDS = np.arange(C.N_LEGS)


class WalkGates:
    """The walk period's lift-off order and who has swung, and the legs held at lift-off."""

    def __init__(self, cfg: ControllerConfig, dt: float) -> None:
        self.cfg, self.dt = cfg, dt
        self.swung = np.zeros(C.N_LEGS, dtype=bool)
        """Legs that have lifted off in the current walk period."""
        self.order: tuple[int, ...] = sequencer.walk_order(gait_offsets(cfg.walk_gait))
        """Lift-off order of the current walk period."""
        self.last_swung: int | None = None
        """The leg that lifted off last."""
        self.rf_pending = False
        """RF's swing of this walk period was deferred at the period start: its next lift-off
        is that swing, not a new period."""
        self.hold_time = np.zeros(C.N_LEGS)
        """Time (s) each leg has waited at lift-off."""
        self.deferred = np.zeros(C.N_LEGS, dtype=bool)
        """Legs put back before lift-off in this control step."""

    # ---- queries --------------------------------------------------------------------------
    def next_in_turn(self) -> int | None:
        """The next leg to lift off in this walk period (None: all have swung)."""
        return sequencer.next_in_turn(self.swung, self.order)

    def trunk_target(
        self, leg: int, cpg: GaitCPG, sensors: Sensors, footholds: FloatArray
    ) -> tuple[float, float]:
        """``sequencer.trunk_target`` for ``leg`` from the measured feet and trunk; the feet
        that bear are those in stance except ``leg``.

        Known, kept as measured: called before the gates, a leg held at lift-off has just
        crossed it again and counts as not bearing, so its foot does not bound the trunk's
        speed (docs/paper-mapping.md, section 5, "Known open problems")."""
        needed = sequencer.trunk_needed(footholds, self.cfg.sequencer)
        bearing = cpg.in_stance()
        bearing[leg] = False
        x = sensors.trunk_x
        return sequencer.trunk_target(
            leg, x, sensors.com_x - x, sensors.feet_x, needed, bearing, self.cfg.sequencer
        )

    def hurry(
        self,
        cpg: GaitCPG,
        sensors: Sensors,
        footholds: FloatArray,
        velocity_stance: BoolArray,
        v_cmd: float,
    ) -> FloatArray:
        """Extra phase speed (rad/s) for the leg whose turn it is, while its gates are open
        but its oscillator has not reached lift-off yet (``SequencerConfig.hurry``).

        The period's order need not be the CPG's rhythm (a stride may go last); without this
        the leg in turn would wait for its phase while the trunk moves on and every foot
        falls behind. Its stance targets follow the velocity sweep, not the phase, so a
        faster stance phase moves no joint."""
        extra = np.zeros(C.N_LEGS)
        nxt = self.next_in_turn()
        if nxt is None or cpg.state[nxt, 1] < 0.0 or not velocity_stance[nxt]:
            return extra
        if not sequencer.support_ready(nxt, cpg.in_swing(), sensors.down):
            return extra
        target, _ = self.trunk_target(nxt, cpg, sensors, footholds)
        t_swing = np.pi / cpg.cfg.omega_swing
        reach = sensors.trunk_x + max(v_cmd, 0.0) * t_swing
        if reach < target - self.cfg.sequencer.gate_tolerance:
            return extra
        extra[nxt] = self.cfg.sequencer.hurry * cpg.cfg.omega_stance
        return extra

    def walk_speed(
        self,
        cpg: GaitCPG,
        lift_offs: BoolArray,
        sensors: Sensors,
        footholds: FloatArray,
        v_nominal: float,
    ) -> float:
        """Trunk speed of a gated walk (``sequencer.walk_trunk_speed``) for the leg in swing,
        else the next one in turn; ``lift_offs``: legs that crossed lift-off in this step
        (not swinging yet: the gates decide)."""
        swinging = np.nonzero(cpg.in_swing() & ~lift_offs)[0]
        leg = int(swinging[0]) if len(swinging) else self.next_in_turn()
        if leg is None:
            return v_nominal
        target, cap = self.trunk_target(leg, cpg, sensors, footholds)
        v = sequencer.walk_trunk_speed(v_nominal, sensors.trunk_x, target, cap, self.cfg.sequencer)
        return float(min(v, self.cfg.trunk.max_body_speed))

    # ---- gates ----------------------------------------------------------------------------
    def begin_step(self) -> None:
        """A new control step: no leg deferred yet."""
        self.deferred = np.zeros(C.N_LEGS, dtype=bool)

    def note_deferred(self, legs: BoolArray) -> None:
        """``legs`` were put back before lift-off in this control step."""
        self.deferred |= legs

    def gate(
        self,
        cpg: GaitCPG,
        lift_offs: BoolArray,
        sensors: Sensors,
        footholds: FloatArray,
        v_cmd: float,
    ) -> BoolArray:
        """The lift-offs of a walk period that must wait (to be deferred).

        RF's lift-off that would start the next period waits until every leg has swung in
        this one; any other lift-off waits for its turn, for loaded support and for the
        trunk (or ``max_hold``)."""
        cfg = self.cfg.sequencer
        defer = np.zeros(C.N_LEGS, dtype=bool)
        if not lift_offs.any():
            return defer
        # Legs that crossed lift-off in this very step are decided here, not yet swinging.
        in_swing = cpg.in_swing() & ~lift_offs
        loaded = sensors.down
        t_swing = np.pi / cpg.cfg.omega_swing
        reach = sensors.trunk_x + max(v_cmd, 0.0) * t_swing
        for i in np.nonzero(lift_offs)[0]:
            support = sequencer.support_ready(i, in_swing & (LEG_IDS != i), loaded)
            if i == RF and not self.rf_pending:
                ok = bool(self.swung.all()) and support  # next period
            else:
                turn = self.next_in_turn() == i
                target, _ = self.trunk_target(int(i), cpg, sensors, footholds)
                ready = reach >= target - cfg.gate_tolerance
                if turn and support and not ready and self.hold_time[i] >= cfg.max_hold:
                    ready = True
                ok = turn and support and ready
                if ok and i != RF:
                    self.swung[i] = True
                if ok:
                    self.last_swung = int(i)
            if ok:
                # A leg let go in this step is in the air for the legs decided after it:
                # without this two legs whose phases cross lift-off in the same step both
                # went (seen: both fore legs at once, the trunk pitched 8 deg onto its nose).
                in_swing[i] = True
            defer[i] = not ok
        self.hold_time = np.where(defer, self.hold_time + self.dt, 0.0)
        return defer

    def gate_stop(
        self,
        cpg: GaitCPG,
        lift_offs: BoolArray,
        sensors: Sensors,
        view: MapView | None,
        trunk_v: float,
    ) -> tuple[BoolArray, BoolArray]:
        """Extension: the lift-offs of a stop that must wait, and the legs among them that
        stay planted for good (they count as having made their stop swing).

        A leg whose stop swing would carry its foot back across a zone
        (:meth:`MapView.crosses_back`) stays planted (``SwingConfig.stop_clear_of_zones``):
        stepping back under its hip, or in place far ahead of it, dropped it in the mark it
        had just strided over. In a walk rhythm (sequencer on) any other lift-off waits until
        the other three feet are down, one leg at a time: the walk's gates are off once the
        robot stops, and the legs they had held at lift-off all went at once
        (docs/paper-mapping.md, section 5, "Stop.")."""
        defer = np.zeros(C.N_LEGS, dtype=bool)
        planted = np.zeros(C.N_LEGS, dtype=bool)
        if not lift_offs.any():
            return defer, planted
        one_at_a_time = cpg.gait != "trot" and self.cfg.sequencer.enabled
        plant = self.cfg.swing.stop_clear_of_zones
        in_swing = cpg.in_swing() & ~lift_offs
        loaded = sensors.down
        feet_x = sensors.feet_x
        t_swing = np.pi / cpg.cfg.omega_swing
        for i in np.nonzero(lift_offs)[0]:
            hip_td = float(sensors.hips_x[i]) + trunk_v * t_swing
            if (
                plant
                and view is not None
                and view.crosses_back(int(i), view.stop_target(int(i), hip_td), float(feet_x[i]))
            ):
                defer[i] = planted[i] = True
                continue
            others = in_swing & (LEG_IDS != i)
            if not one_at_a_time or sequencer.support_ready(int(i), others, loaded):
                in_swing[i] = True
            else:
                defer[i] = True
        return defer, planted

    # ---- period boundaries ----------------------------------------------------------------
    def rf_lift_off_is_pending_swing(self) -> bool:
        """At RF's lift-off: True if it is the swing deferred at this walk period's start
        (then it counts as swung), False if it starts a new period."""
        if not self.rf_pending:
            return False
        self.rf_pending = False
        self.swung[RF] = True
        return True

    def clear(self) -> None:
        """A period that is not gated: no order in progress."""
        self.swung[:] = False
        self.rf_pending = False
        self.last_swung = None

    def start_walk_period(
        self,
        cpg: GaitCPG,
        lift_offs: BoolArray,
        sensors: Sensors,
        footholds: FloatArray,
        v_cmd: float,
    ) -> tuple[BoolArray, bool]:
        """At the commit of a walk plan (RF has just lifted off): this period's order; legs
        already in swing keep it as this period's swing; legs that lifted off in this very
        step wait; RF waits too if the trunk is not yet forward enough for its foothold.
        Returns the legs to defer and whether RF waits."""
        cfg = self.cfg.sequencer
        in_swing = cpg.in_swing()
        fresh = lift_offs & (LEG_IDS != RF)
        feet = sensors.feet_x
        # A leg already in swing lands where this plan wants it: its position counts as new.
        start = np.where(in_swing & ~fresh, footholds, feet)
        start[RF] = feet[RF]
        preferred = sequencer.walk_order(gait_offsets(self.cfg.walk_gait))
        previous = self.last_swung if self.swung.any() else None
        self.order = sequencer.choose_order(start, footholds, preferred, previous, cfg)
        self.swung = in_swing & ~fresh
        self.swung[RF] = True
        self.rf_pending = False
        t_swing = np.pi / self.cfg.walk.omega_swing
        target, _ = self.trunk_target(RF, cpg, sensors, footholds)
        first = sequencer.next_in_turn(self.swung & (LEG_IDS != RF), self.order)
        reach = sensors.trunk_x + max(v_cmd, 0.0) * t_swing
        rf_wait = first != RF or reach < target - cfg.gate_tolerance
        if not rf_wait:
            self.last_swung = RF
        else:
            fresh[RF] = True
            self.swung[RF] = False
            self.rf_pending = True
        return fresh, rf_wait
