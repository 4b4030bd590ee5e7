"""FROG in MuJoCo for one layout: stepping, divergence detection and touchdown events.

This is the physics stage shared by every frog_env id. It knows nothing about rewards or
policies: envs call :meth:`FrogSim.step` with actuator commands and read the state through
:mod:`frog_env.robot`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import robot
from frog_env.scene import DEFAULT_XML, build_model
from frog_env.terrain import Layout

FloatArray = NDArray[np.float64]

CONTACT_THRESHOLD = 5.0
"""Touch sensor force (N) above which a foot counts as on the ground."""


@dataclass(frozen=True)
class Touchdown:
    """A foot landing: leg name, world position (m) and time (s), inside a zone or not."""

    leg: str
    x: float
    y: float
    t: float
    in_zone: bool

    def to_dict(self) -> dict[str, object]:
        return {"leg": self.leg, "x": self.x, "y": self.y, "t": self.t, "in_zone": self.in_zone}


@dataclass(frozen=True)
class StepResult:
    """What happened during one control step."""

    touchdowns: tuple[Touchdown, ...]
    liftoffs: NDArray[np.bool_]
    diverged: bool
    energy: float
    """Positive mechanical work of the actuators (J), summed over the control step."""


def points_in_rectangles(xy: FloatArray, rects: FloatArray) -> NDArray[np.bool_]:
    """For points (n, 2) and rectangles (m, 4) as (x_min, x_max, y_min, y_max): inside any."""
    if len(rects) == 0:
        return np.zeros(len(xy), dtype=bool)
    x, y = xy[:, 0:1], xy[:, 1:2]
    inside = (rects[:, 0] <= x) & (x <= rects[:, 1]) & (rects[:, 2] <= y) & (y <= rects[:, 3])
    return inside.any(axis=1)


class FrogSim:
    """Model and data of FROG on one layout, rebuilt when the layout changes."""

    def __init__(self, xml_file: str | os.PathLike[str] = DEFAULT_XML, frame_skip: int = 10):
        if not isinstance(frame_skip, int | np.integer) or frame_skip < 1:
            raise ValueError(f"frame_skip must be an integer >= 1, got {frame_skip!r}")
        self.xml_file = xml_file
        self.frame_skip = int(frame_skip)
        self.layout: Layout | None = None
        self.model: mujoco.MjModel
        self.data: mujoco.MjData
        self.ids: robot.RobotIds
        self._rects = np.zeros((0, 4))
        self._contact = np.zeros(C.N_LEGS, dtype=bool)

    @property
    def dt(self) -> float:
        """Control period (s): physics timestep x frame_skip."""
        return float(self.model.opt.timestep) * self.frame_skip

    def load(self, layout: Layout) -> bool:
        """Use ``layout``; returns True if the model was rebuilt."""
        if layout == self.layout:
            return False
        self.model = build_model(layout, self.xml_file)
        self.data = mujoco.MjData(self.model)
        self.ids = robot.RobotIds.from_model(self.model)
        self.layout = layout
        self._rects = np.array(
            [[o.x_min, o.x_max, o.y_min, o.y_max] for o in layout.obstacles], dtype=np.float64
        ).reshape(-1, 4)
        return True

    def reset(self, rng: np.random.Generator, noise_scale: float = 0.0) -> None:
        """Nominal standing pose with feet on the ground, plus uniform joint noise."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[2] = C.NOMINAL_HIP_HEIGHT
        q = np.asarray(C.NOMINAL_QPOS_JOINTS, dtype=np.float64)
        if noise_scale > 0:
            q = q + rng.uniform(-noise_scale, noise_scale, size=q.shape)
        d.qpos[self.ids.joint_qpos] = q
        d.ctrl[self.ids.actuators] = q
        mujoco.mj_forward(m, d)
        # Put the lowest foot exactly on the ground so the start does not drop or sink.
        d.qpos[2] -= float(np.min(robot.foot_positions(d, self.ids)[:, 2])) - C.FOOT_RADIUS
        mujoco.mj_forward(m, d)
        self._contact = robot.foot_forces(d, self.ids) > CONTACT_THRESHOLD
        self._contact[:] = True

    def contacts(self) -> NDArray[np.bool_]:
        """Which feet are on the ground (touch force above ``CONTACT_THRESHOLD``)."""
        return robot.foot_forces(self.data, self.ids) > CONTACT_THRESHOLD

    def step(self, ctrl: FloatArray) -> StepResult:
        """Apply actuator commands for one control step (``frame_skip`` physics steps)."""
        m, d = self.model, self.data
        warn = mujoco.mjtWarning
        bad_before = int(d.warning[warn.mjWARN_BADQACC].number)
        d.ctrl[self.ids.actuators] = ctrl
        mujoco.mj_step(m, d, nstep=self.frame_skip)
        diverged = int(d.warning[warn.mjWARN_BADQACC].number) > bad_before or not (
            np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
        )
        power = robot.joint_torques(d, self.ids) * robot.joint_velocities(d, self.ids)
        energy = float(np.clip(power, 0.0, None).sum()) * self.dt
        contact = self.contacts()
        landed = contact & ~self._contact
        lifted = ~contact & self._contact
        self._contact = contact
        touchdowns: tuple[Touchdown, ...] = ()
        if landed.any():
            feet = robot.foot_positions(d, self.ids)
            legs = np.nonzero(landed)[0]
            inside = points_in_rectangles(feet[legs, :2], self._rects)
            touchdowns = tuple(
                Touchdown(C.LEGS[i], float(feet[i, 0]), float(feet[i, 1]), float(d.time), bool(z))
                for i, z in zip(legs, inside, strict=False)
            )
        return StepResult(touchdowns, lifted, diverged, energy)
