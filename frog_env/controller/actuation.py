"""Per control step: joint targets (eq. 5 + the knee) and actuator commands (PD + ID).

The CPG state and the amplitudes give each joint's target now and one control step ahead;
their central differences are the desired velocity and acceleration, which the inverse
dynamics (``frog_env.control``, the paper's section II-C) turns into feed-forward torques
folded into the PD command. After a stop the legs are held where they stand. Its switches:
:class:`ActuationConfig` (``ControllerConfig.actuation``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import robot
from frog_env.amplitude import Amplitudes
from frog_env.checks import check_fields, check_non_negative
from frog_env.control import InverseDynamics, actuator_command
from frog_env.joint_targets import joints_from_leg, leg_angles
from frog_env.lockstep import Command, CPGPeek, JointTargets, Steps

from .oscillator import GaitCPG
from .sensors import Sensors

if TYPE_CHECKING:
    from .config import ControllerConfig

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class ActuationConfig:
    """The joint targets' start and the feed-forward's look-ahead (read by
    :class:`Actuation`; ``quiet_gated_lift_off`` through the driver's ``quiet_lift_offs``).

    Not switchable: the hold after a stop (:meth:`Actuation.hold`). The paper plans a stop
    but says nothing of how the robot then stands, so there is no paper's variant to switch
    to; the legs are held where they stand (the vertical pose it replaced is no closer to
    the paper, and snapped loaded feet into the strip: docs/paper-mapping.md, section 5,
    "Stop.")."""

    start_ramp: float = 0.15
    """Seconds over which the knee lift fades in at the start (s); 0: the full lift from
    the first step (not in the paper)."""
    quiet_gated_lift_off: bool = True
    """Extension: while lift-offs are gated (a walk period or a stop), a stance leg whose
    one-step look-ahead crosses into its swing is fed forward like a leg already held at
    lift-off: the gate decides only in the next step, and the look-ahead's velocity and
    acceleration kicked a foot the gate then kept on the ground. Trot periods are unchanged.
    False: the look-ahead as in the paper's control (measured: docs/paper-mapping.md,
    section 5, "Walk sequencing")."""

    def __post_init__(self) -> None:
        check_fields(self)
        check_non_negative(self, ("start_ramp",))

    @classmethod
    def paper(cls) -> ActuationConfig:
        """No knee-lift ramp at the start, the plain one-step look-ahead."""
        return cls(start_ramp=0.0, quiet_gated_lift_off=False)


class Actuation:
    """Target history, the amplitude residual and the hold pose of the actuation stage."""

    def __init__(
        self, model: mujoco.MjModel, ids: robot.RobotIds, cfg: ControllerConfig, dt: float
    ) -> None:
        self.ids, self.cfg, self.dt = ids, cfg, dt
        self.id_model = InverseDynamics(model, ids)
        self.reset()

    def reset(self) -> None:
        """Start of an episode."""
        self.last_q_des = np.asarray(C.NOMINAL_QPOS_JOINTS, dtype=np.float64).copy()
        """The joint targets (rad) of the last command."""
        self.hold_angle = np.zeros(C.N_LEGS)
        """Leg angles (rad) held after the halt."""
        self.amplitude_residual = np.zeros((C.N_LEGS, 2))
        """(theta+, theta-) residual (rad) per leg added before the joint targets (the
        action of ``FrogCrossAmplitude-v0``)."""
        self.amplitude_floored = False
        """Whether the last residual drove an amplitude below 0 (floored there)."""
        self._q_prev: FloatArray | None = None

    def used_amplitudes(self, amps: Amplitudes) -> Amplitudes:
        """``amps`` plus :attr:`amplitude_residual`, floored at 0."""
        res = self.amplitude_residual
        if not res.any():
            self.amplitude_floored = False
            return amps
        tp = amps.theta_plus + res[:, 0]
        tm = amps.theta_minus + res[:, 1]
        self.amplitude_floored = bool(np.any(tp < 0) or np.any(tm < 0))
        return Amplitudes(np.maximum(tp, 0.0), np.maximum(tm, 0.0), amps.u, amps.clipped)

    def targets_request(
        self,
        states: FloatArray,
        amps: Amplitudes,
        t: float,
        stance_angles: tuple[FloatArray | None, FloatArray | None],
        extension: FloatArray,
    ) -> JointTargets:
        """Joint targets (rad) of the CPG ``states`` (m, 4, 2) at controller time ``t`` (s),
        as one request (:mod:`frog_env.lockstep`): the knee lift fades in over
        ``start_ramp``; ``stance_angles`` (one per state, None: the phase-driven stance)
        override the velocity-stance legs."""
        cfg = self.cfg
        ramp = cfg.actuation.start_ramp
        scale = 1.0 if ramp <= 0 else min(1.0, t / ramp)
        stance = np.full((len(states), C.N_LEGS), np.nan)
        for k, angle in enumerate(stance_angles):
            if angle is not None:
                stance[k] = angle
        return JointTargets(
            states,
            self.used_amplitudes(amps),
            cfg.amplitude,
            cfg.joints,
            scale,
            stance,
            np.asarray(extension, dtype=np.float64),
        )

    def command_steps(
        self,
        cpg: GaitCPG,
        amps: Amplitudes,
        t: float,
        stance_angles: tuple[FloatArray | None, FloatArray | None],
        extension: FloatArray,
        deferred: BoolArray,
        quiet: bool,
        sensors: Sensors,
    ) -> Steps[FloatArray]:
        """Actuator commands (ctrl, 8), as lockstep requests (:mod:`frog_env.lockstep`;
        ``run_alone`` for one robot): targets now and one step ahead (``stance_angles``:
        velocity-stance angles now and ahead), and the inverse dynamics with the stance
        sub-model for the loaded stance legs.

        A leg waiting at lift-off (``deferred`` by the gates), or with ``quiet`` (lift-offs
        gated: ``quiet_gated_lift_off``) reaching it in the look-ahead, is kept at its state
        in the look-ahead: the swing's velocity and acceleration feed-forward would kick off
        a foot that may have to stay on the ground."""
        ahead = yield CPGPeek(cpg, self.dt)  # cpg.peek(self.dt), batched with other robots
        assert ahead is not None
        waiting = deferred
        if quiet:
            waiting = waiting | (cpg.in_stance() & (ahead[:, 1] < 0.0))
        if waiting.any():
            ahead = np.where(waiting[:, None], cpg.state, ahead)
        both = yield self.targets_request(
            np.array([cpg.state, ahead]), amps, t, stance_angles, extension
        )
        assert both is not None
        q_des, q_next = both[0], both[1]
        q_prev = q_des if self._q_prev is None else self._q_prev
        self._q_prev = q_des
        self.last_q_des = q_des
        stance = cpg.in_stance() & sensors.loaded
        ctrl = yield Command(
            self.id_model,
            sensors.data,
            q_prev,
            q_des,
            q_next,
            self.dt,
            stance,
            self.cfg.control,
        )
        assert ctrl is not None
        return ctrl

    def halt(self) -> None:
        """The robot has halted: hold each leg at the angle it is commanded at now."""
        self.hold_angle = leg_angles(self.last_q_des)

    def hold(self, sensors: Sensors) -> FloatArray:
        """After a stop: hold each leg at :attr:`hold_angle`, at the stance knee, with
        gravity feed-forward. The feet stay where they stand: holding the legs vertical left
        a loaded foot behind its hip under a large PD error, and the moment it unloaded the
        leg snapped forward into the strip the robot had stopped for
        (docs/paper-mapping.md, section 5, "Stop.")."""
        knee = np.full(C.N_LEGS, self.cfg.joints.knee_stance)
        q_des = joints_from_leg(self.hold_angle, knee)
        tau = self.id_model.torques(sensors.data, np.zeros(8), np.ones(C.N_LEGS, dtype=bool))
        self.last_q_des = q_des
        return actuator_command(q_des, np.zeros(8), tau, self.ids, self.cfg.control)
