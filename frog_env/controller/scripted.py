"""The driver: one control step through the stages in the paper's order.

planner (once per period) -> amplitudes -> CPG -> joint targets -> torques. Each stage owns
the state it writes; this class only reads the sensors once, hands the stages what they
need and keeps the episode's logs and its phase (walk period, stopping, halted).
"""

from __future__ import annotations

from collections.abc import Iterable

import mujoco
import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import robot
from frog_env.amplitude import Amplitudes
from frog_env.control import InverseDynamics
from frog_env.joint_targets import leg_angles
from frog_env.lockstep import CPGStep, Steps, run_alone
from frog_env.perception import ForbiddenMap
from frog_env.planner import Plan
from frog_env.sim import Touchdown

from .actuation import Actuation
from .amplitudes import PeriodAmplitudes
from .config import ControllerConfig
from .heading import Heading
from .logs import FootholdLog, PeriodLog
from .map_view import MapView
from .oscillator import GaitCPG
from .period_planner import PeriodPlanner
from .sensors import Sensors
from .stance import StanceStep, StanceSweep
from .swing import SwingRetarget
from .trunk import TrunkCommand
from .walk_gates import WalkGates

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
RF = C.LEG_INDEX["RF"]
LH = C.LEG_INDEX["LH"]
HOLD_PHASE_MARGIN = 0.02
"""A leg waiting at lift-off is held this far (rad) before phi = pi, still in stance."""
NO_LEGS = np.zeros(C.N_LEGS, dtype=bool)
NO_LEGS.setflags(write=False)


class ScriptedController:
    """The paper's controller as a scripted policy (see the package docstring).

    Per control step a driver calls :meth:`advance`; if it returns True a period starts and
    :meth:`commit` takes the planner's proposal (plus a residual); then :meth:`finish` gives
    the actuator commands, and :meth:`on_touchdowns` records the physics step's landings.
    :meth:`command` does the three for a plain loop.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        ids: robot.RobotIds,
        dt: float,
        cfg: ControllerConfig | None = None,
    ):
        self.cfg = cfg or ControllerConfig()
        self.model, self.ids, self.dt = model, ids, float(dt)
        self.actuation = Actuation(model, ids, self.cfg, self.dt)
        self.reset_state()

    # ---- lifecycle ------------------------------------------------------------------------
    def reset_state(self) -> None:
        """Every stage at its start of an episode, before the feet are known."""
        cfg, dt = self.cfg, self.dt
        self.cpg = GaitCPG(cfg.trot, gait="trot", phase0=np.pi - 1e-3)
        self.planner = PeriodPlanner(cfg)
        self.amplitudes = PeriodAmplitudes(cfg.amplitude)
        self.trunk = TrunkCommand(cfg, dt)
        self.heading = Heading(cfg)
        self.gates = WalkGates(cfg, dt)
        self.stance = StanceSweep(cfg, dt)
        self.swing = SwingRetarget(cfg, dt)
        self.actuation.reset()
        self.periods: list[PeriodLog] = []
        self.footholds: list[FootholdLog] = []
        self.walk_period = False
        """Whether the current period is a walk (any plan but a trot)."""
        self.stopping = False
        """A stop plan was committed: the robot comes to rest."""
        self.halted = False
        """The robot has come to rest: the legs hold (:meth:`Actuation.hold`)."""
        self.new_period = False
        """Whether this control step's :meth:`advance` started a period."""
        self._t = 0.0
        self._events: tuple[BoolArray, BoolArray] = (NO_LEGS, NO_LEGS)
        self._view: MapView | None = None
        self._sensors: Sensors | None = None

    def reset(self, data: mujoco.MjData) -> None:
        """Start of an episode: foot frames at the feet's initial positions."""
        self.reset_state()
        feet_x = robot.foot_positions(data, self.ids)[:, 0]
        self.planner.reset(feet_x)
        self.swing.reset(feet_x)
        self.trunk.x_ref = float(data.qpos[0])
        if self.cfg.gait_plan.trot_stagger:
            self.amplitudes.start_symmetric(
                self.cfg.trot.duty_factor * self.cfg.planner.step_length
            )

    # ---- what the envs and the metrics read -------------------------------------------------
    @property
    def plan(self) -> Plan | None:
        """The planner's latest proposal (None before the first period)."""
        return self.planner.plan

    @property
    def planned_footholds(self) -> FloatArray:
        """World x (m) where the current period puts each foot."""
        return self.swing.footholds

    @property
    def forbidden_map(self) -> ForbiddenMap | None:
        """The perceived map of the last control step (None before the first)."""
        return None if self._view is None else self._view.map

    @property
    def amps(self) -> Amplitudes:
        """The amplitudes in use: theta+ and u of the swings, theta- of the stances."""
        return Amplitudes(self.swing.theta_plus, self.stance.theta_minus, self.swing.u)

    @property
    def clip_events(self) -> int:
        """How often an amplitude hit ``max_amplitude`` (planned, swing and stance)."""
        return self.amplitudes.clip_events + self.swing.clip_events + self.stance.clip_events

    @property
    def amplitude_residual(self) -> FloatArray:
        """(theta+, theta-) residual (rad) per leg of ``FrogCrossAmplitude-v0``."""
        return self.actuation.amplitude_residual

    @amplitude_residual.setter
    def amplitude_residual(self, value: FloatArray) -> None:
        self.actuation.amplitude_residual = value

    @property
    def amplitude_floored(self) -> bool:
        return self.actuation.amplitude_floored

    @property
    def last_q_des(self) -> FloatArray:
        """The joint targets (rad) of the last command."""
        return self.actuation.last_q_des

    @property
    def hold_angle(self) -> FloatArray:
        """Leg angles (rad) held after the halt."""
        return self.actuation.hold_angle

    @property
    def id_model(self) -> InverseDynamics:
        return self.actuation.id_model

    @property
    def map_view(self) -> MapView | None:
        """The view of :attr:`forbidden_map` the stages query (one per map)."""
        return self._view

    @property
    def quiet_lift_offs(self) -> bool:
        """Whether a stance leg reaching lift-off gets no swing feed-forward now
        (``actuation.quiet_gated_lift_off``, while lift-offs are gated: a walk period or a
        stop)."""
        return self.cfg.actuation.quiet_gated_lift_off and (self.gating or self.stopping)

    @property
    def gating(self) -> bool:
        """Whether lift-offs are gated now: a walk period run with a walk rhythm, the
        sequencer on, not stopping."""
        return (
            self.walk_period
            and self.cpg.gait != "trot"
            and self.cfg.sequencer.enabled
            and not self.stopping
        )

    # ---- per control step -----------------------------------------------------------------
    def command(self, data: mujoco.MjData, fmap: ForbiddenMap) -> FloatArray:
        """Actuator commands (ctrl, 8) for this control step: advance, commit, finish."""
        if self.advance(data, fmap):
            self.commit(data)
        return self.finish(data)

    def _read(self, data: mujoco.MjData) -> Sensors:
        """This control step's sensors (read once: :meth:`advance` reads them)."""
        s = self._sensors
        if s is None or not s.is_of(data):
            s = self._sensors = Sensors.read(data, self.ids)
        return s

    def advance(self, data: mujoco.MjData, fmap: ForbiddenMap) -> bool:
        """First half of a control step: integrate the CPG, detect phase events, and at a
        period boundary ask the planner for a proposal. True if a proposal awaits
        :meth:`commit` (the residual envs let the agent act at that point)."""
        return run_alone(self.advance_steps(data, fmap))

    def advance_steps(self, data: mujoco.MjData, fmap: ForbiddenMap) -> Steps[bool]:
        """:meth:`advance` as a generator that yields its CPG integration
        (:mod:`frog_env.lockstep`), so that a batch of robots can integrate together."""
        cfg = self.cfg
        s = self._sensors = Sensors.read(data, self.ids)
        self._t += self.dt
        self.trunk.sense(s.trunk_vx)
        self.new_period = False
        self._events = (NO_LEGS, NO_LEGS)
        self.gates.begin_step()
        if self.halted:
            return False
        if self._view is None or self._view.map is not fmap:
            self._view = MapView(fmap, cfg.planner, cfg.stance.zone_clamp)
        footholds = self.swing.footholds
        if self.gating and cfg.sequencer.hurry > 0.0:
            rate = self.gates.hurry(self.cpg, s, footholds, self.stance.velocity, self.trunk.v_cmd)
        else:
            rate = np.zeros(C.N_LEGS)
        self.cpg.set_phase_rate(rate)
        yield CPGStep(self.cpg, self.dt, cfg.cpg_substeps)
        self._events = self.cpg.last_events
        v_cmd = self.trunk.nominal(s.trunk_x, self.cpg.cfg.period, self.stopping)
        gating = self.gating
        if gating:
            v_cmd = self.gates.walk_speed(self.cpg, self._events[1], s, footholds, v_cmd)
        brake = 1.0
        if cfg.stance.stance_brake > 0.0:
            # The leg about to lift off does not bear the trunk any more: the trunk may come
            # forward over it (that is what a stride waits for).
            brake = self.stance.brake(self.cpg, self.gates.next_in_turn() if gating else None)
        self.trunk.limit(v_cmd, self.walk_period, brake)
        if gating:
            self._defer(self.gates.gate(self.cpg, self._events[1], s, footholds, self.trunk.v_cmd))
        elif self.stopping:
            defer, planted = self.gates.gate_stop(
                self.cpg, self._events[1], s, self._view, self.trunk.v
            )
            self.swing.plant(planted)
            self._defer(defer)
        if self._events[1][RF]:
            if self.gates.rf_lift_off_is_pending_swing():
                return False
            progress = self.planner.realised_progress(
                s.feet_x, self.swing.targets, self.cpg.in_swing()
            )
            self.planner.propose(progress, fmap, s.trunk_x, self.trunk.v)
            self.new_period = True
            return True
        return False

    def _defer(self, legs: BoolArray) -> None:
        """Put ``legs`` back just before lift-off (still stance) and drop their lift-off
        events: they wait there, foot on the ground."""
        if not legs.any():
            return
        self.gates.note_deferred(legs)
        self.cpg.hold_before_lift_off(legs, HOLD_PHASE_MARGIN)
        stance_started, swing_started = self._events
        self._events = (stance_started, swing_started & ~legs)

    def commit(self, data: mujoco.MjData, residual: FloatArray | None = None) -> FloatArray:
        """Accept the proposal plus a per-leg step residual (m); returns the steps used.

        The residual is added to the planner's S_i before amplitude adjustment and is not
        filtered: a residual that puts a foot in a forbidden zone is the agent's to learn.
        A stop plan ignores it; a plan that walks on after a stop calls the stop off.
        """
        plan = self.planner.plan
        assert plan is not None, "commit() without a proposal"
        cfg = self.cfg
        s = self._read(data)
        progress = self.planner.progress
        if plan.stop:
            self.stopping = True
            steps = np.zeros(C.N_LEGS)
        else:
            if self.stopping:
                self.stopping = False
                self.swing.resume()
            res = np.zeros(C.N_LEGS) if residual is None else np.asarray(residual, dtype=np.float64)
            steps = np.asarray(plan.steps, dtype=np.float64) + res
        self.planner.count += 1
        # Amplitudes (eqs 6-7) from the steps; the heading correction acts on the stance
        # sweeps only.
        H = float(np.mean(steps))
        duty = (cfg.walk if plan.gait == "walk" else cfg.trot).duty_factor
        if cfg.gait_plan.trot_stagger and self.planner.count == 1 and plan.gait == "trot":
            # Gait initiation: amplitudes (eqs 6-7) of a steady trot; only the first pair's
            # foothold is A/2 (retargeting lands it), so the eq. 6 split stays symmetric.
            H = float(cfg.planner.step_length)
            self.amplitudes.plan(np.full(C.N_LEGS, cfg.planner.step_length), H, duty)
        else:
            self.amplitudes.plan(steps, H, duty)
        self.walk_period = plan.gait != "trot"
        velocity_stance = cfg.stance.velocity_stance(self.walk_period)
        if not plan.stop:
            steer = self.heading.correct(s, self.walk_period)
            if not velocity_stance:
                self.amplitudes.steer(steer)  # planned (eq. 6) stance sweeps
        origins = self.planner.origins
        self.swing.footholds = origins + progress + steps
        # Trunk reference: centred over the feet at the period start, then H per period.
        x_ref = float(np.mean(origins + progress - np.asarray(C.HIP_X)))
        self.trunk.start_period(H, x_ref)
        self.periods.append(
            PeriodLog(
                self._t,
                plan.gait,
                steps.copy(),
                self.swing.footholds.copy(),
                float(np.mean(steps)),
                plan.reason,
            )
        )
        gait = cfg.walk_gait if self.walk_period else "trot"
        if gait != self.cpg.gait:
            self.cpg.set_gait(gait)
            self.cpg.set_config(cfg.trot if gait == "trot" else cfg.walk)
            if gait == "trot" and cfg.sequencer.enabled and not self.stopping:
                self._trot_phases()
        if self.gating:
            fresh, rf_wait = self.gates.start_walk_period(
                self.cpg, self._events[1], s, self.swing.footholds, self.trunk.v_cmd
            )
            if rf_wait:
                self.stance.hold_leg(RF, float(leg_angles(self.last_q_des)[RF]))
            self._defer(fresh)
        else:
            self.gates.clear()
        if velocity_stance:
            # Legs already in stance switch to the velocity sweep from the angle they are
            # commanded at now (continuous targets).
            new = self.cpg.in_stance() & ~self.stance.velocity
            if new.any():
                self.stance.follow_from(new, leg_angles(self.last_q_des))
        return steps

    def _trot_phases(self) -> None:
        """At a walk -> trot switch (RF has just lifted off, the other feet are down): put
        the oscillators on the trot pattern at once instead of leaving it to the coupling,
        which needs 3-4 cycles (:meth:`GaitCPG.align_trot`). LH lifts off with RF; LF and
        RH, at mid-stance, and the other stance legs follow the velocity sweep until
        lift-off, so no joint target jumps."""
        in_stance = self.cpg.in_stance()
        if not self.cpg.align_trot(self.cfg.trot.duty_factor):
            return
        # Stance legs keep their commanded angles (no jump of the hip target).
        new = in_stance & ~self.stance.velocity
        new[LH] = False
        self.stance.follow_from(new, leg_angles(self.last_q_des))
        self.stance.release(LH)
        stance_started, swing_started = self._events
        swing_started = swing_started.copy()
        swing_started[LH] = True
        self._events = (stance_started, swing_started)

    def finish(self, data: mujoco.MjData) -> FloatArray:
        """Second half of a control step: phase-event amplitudes, swing retargeting, torques."""
        return run_alone(self.finish_steps(data))

    def finish_steps(self, data: mujoco.MjData) -> Steps[FloatArray]:
        """:meth:`finish` as a generator that yields the feed-forward's CPG look-ahead
        (:mod:`frog_env.lockstep`)."""
        s = self._read(data)
        if self.halted:
            return self.actuation.hold(s)
        cfg = self.cfg
        stance_started, swing_started = self._events
        velocity_stance = cfg.stance.velocity_stance(self.walk_period)
        planned = self.amplitudes.planned
        for i in np.nonzero(stance_started)[0]:
            leg = int(i)
            self.stance.start(
                leg,
                s,
                self._view,
                velocity_stance,
                self.swing.landing(leg),
                float(planned.theta_minus[leg]),
            )
        self.swing.lift_off(swing_started, s.feet_x, self.stopping)
        # the stance legs' seeking and sweep, answered with their angles now and ahead
        angles = yield StanceStep(
            self.stance,
            self.cpg,
            s,
            self._view,
            self.heading.steer,
            self.trunk.v_cmd,
            self.stopping,
        )
        phase = (self.gating, self.stopping, self.walk_period)
        self.swing.retarget(self.cpg, s, self._view, planned, self.trunk.v, phase)
        if self.stopping and self.swing.stop_swings.all() and not swing_started.any():
            if np.all(self.cpg.state[:, 1] > 0.0):
                self.halted = True
                self.actuation.halt()
                return self.actuation.hold(s)
        return (
            yield from self.actuation.command_steps(
                self.cpg,
                self.amps,
                self._t,
                angles,
                self.stance.extension,
                self.gates.deferred,
                self.quiet_lift_offs,
                s,
            )
        )

    def on_touchdown(self, leg: int, x: float, t: float) -> None:
        """Record a realised foothold against the one planned for that swing."""
        self.footholds.append(FootholdLog(leg, t, float(self.swing.targets[leg]), float(x)))

    def on_touchdowns(self, touchdowns: Iterable[Touchdown]) -> None:
        """:meth:`on_touchdown` of each of the sim's touchdowns (the loop every driver runs
        after a physics step)."""
        for td in touchdowns:
            self.on_touchdown(C.LEG_INDEX[td.leg], td.x, td.t)
