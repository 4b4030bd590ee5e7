"""FROG in MuJoCo for one layout: stepping, divergence detection and touchdown events.

This is the physics stage shared by every frog_env id. It knows nothing about rewards or
policies: envs call :meth:`FrogSim.step` with actuator commands and read the state through
:mod:`frog_env.robot`.

Contacts and touchdowns (read at the control rate, once per :meth:`FrogSim.step`):

* a foot is *on the ground* when its touch sensor reads more than ``CONTACT_THRESHOLD``;
* a *liftoff* is the step its contact is lost; the foot position then is remembered;
* a foot's *slide* is the horizontal distance (m) between where a contact began and where
  it ended: a foot that carries the robot without slipping rolls on its 3 cm sphere by a
  few centimetres a stance; ``FrogSim.slide`` adds every ended contact's slide up (the envs
  read and clear it each control step for ``reward_slip``);
* a *touchdown* is the step its contact comes back **at least** ``RETOUCH_DISTANCE`` away
  (3-D) from where it lifted off. A foot that bounces on landing, or rocks up a few
  millimetres while the trunk sways, re-touches where it was and makes no new touchdown,
  so each step of a gait is one touchdown (and one possible violation). A foot that falls
  into a ditch lands on the pit floor, far below, and does make one.

Divergence: MuJoCo's automatic reset on bad ``qpos``/``qvel``/``qacc`` is disabled
(``mjDSBL_AUTORESET``), so a diverged simulation is never put back to the model's initial
state behind the caller's back; :meth:`FrogSim.step` reports it in ``StepResult.diverged``
(a MuJoCo bad-state warning during the step, a non-finite state, or a trunk faster than
``MAX_TRUNK_SPEED``) and the env ends the episode.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import robot
from frog_env.scene import DEFAULT_XML, build_model
from frog_env.terrain import Layout

FloatArray = NDArray[np.float64]

DEFAULT_FRAME_SKIP = 8
"""Physics steps per control step: 8 x 0.0025 s = 0.02 s (docs/physics.md)."""
MAX_FRAME_SKIP = 1000
"""Most physics steps per control step (bounds the work of one env step)."""
TIMESTEP_RANGE = (1e-4, 0.01)
"""Physics timesteps (s) a model may have: a zero or negative one is meaningless, and a
smaller one makes the 1 s settle of :meth:`FrogSim.reset` more than 10,000 steps."""
CONTACT_THRESHOLD = C.CONTACT_THRESHOLD
"""Touch sensor force (N) above which a foot counts as on the ground (``constants``)."""
MAX_TRUNK_SPEED = 100.0
"""Trunk speed (m/s) above which the state counts as diverged. FROG walks at about
0.25 m/s and falls at a few m/s; MuJoCo's own bad-state test (1e10) passes a trunk at
1000 m/s, which moves 20 m in one control step and earns a huge forward reward."""
SETTLE_TIME = 1.0
"""s the robot stands under the PD hold inside :meth:`FrogSim.reset` before an episode."""
RETOUCH_DISTANCE = 0.01
"""A foot that regains contact closer than this (m) to where it lost it makes no touchdown."""


def as_index(idx: NDArray[np.int64]) -> slice | NDArray[np.int64]:
    """A slice for a run of consecutive indices (a view, no copy), else the index array."""
    idx = np.asarray(idx, dtype=np.int64)
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


_MAX_SPEED_SQ = MAX_TRUNK_SPEED * MAX_TRUNK_SPEED
_BAD_STATE_WARNINGS = as_index(
    np.array(
        [
            int(mujoco.mjtWarning.mjWARN_BADQPOS),
            int(mujoco.mjtWarning.mjWARN_BADQVEL),
            int(mujoco.mjtWarning.mjWARN_BADQACC),
        ]
    )
)
"""MuJoCo warnings that mean the state is no longer usable (NaN, inf or above 1e10)."""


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


_NO_TOUCHDOWNS: tuple[Touchdown, ...] = ()
_NO_LIFTOFFS = np.zeros(C.N_LEGS, dtype=bool)
_NO_LIFTOFFS.setflags(write=False)


class StepResult(NamedTuple):
    """What happened during one control step."""

    touchdowns: tuple[Touchdown, ...]
    liftoffs: NDArray[np.bool_]
    """Feet whose contact was lost in this step (LEGS order)."""
    diverged: bool
    energy: float
    """Positive mechanical work of the actuators (J), summed over the control step (0 when
    the step diverged)."""


def points_in_rectangles(xy: FloatArray, rects: FloatArray) -> NDArray[np.bool_]:
    """For points (n, 2) and rectangles (m, 4) as (x_min, x_max, y_min, y_max): inside any.

    Edges count as inside.
    """
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    rects = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
    if len(rects) == 0:
        return np.zeros(len(xy), dtype=bool)
    x, y = xy[:, 0:1], xy[:, 1:2]
    inside = (rects[:, 0] <= x) & (x <= rects[:, 1]) & (rects[:, 2] <= y) & (y <= rects[:, 3])
    return inside.any(axis=1)


class FrogSim:
    """Model and data of FROG on one layout, rebuilt when the layout changes.

    The arrays read at every step are bound once per model as views into ``data``
    (:meth:`_bind`), so a step allocates little; pickling drops and rebuilds them.
    """

    def __init__(
        self, xml_file: str | os.PathLike[str] = DEFAULT_XML, frame_skip: int = DEFAULT_FRAME_SKIP
    ):
        if (
            isinstance(frame_skip, bool)
            or not isinstance(frame_skip, int | np.integer)
            or not 1 <= frame_skip <= MAX_FRAME_SKIP
        ):
            raise ValueError(
                f"frame_skip={frame_skip!r} must be an integer in [1, {MAX_FRAME_SKIP}]"
            )
        self.xml_file = xml_file
        self.frame_skip = int(frame_skip)
        self.layout: Layout | None = None
        self.model: mujoco.MjModel
        self.data: mujoco.MjData
        self.ids: robot.RobotIds
        self._rects = np.zeros((0, 4))
        self._zone_rects: list[tuple[float, float, float, float]] = []
        self._zone_span = (0.0, 0.0)
        """Lowest x_min and highest x_max (m) of the zones: a foot outside is in none."""
        self._zoned = [False] * C.N_LEGS
        """Per foot: its current contact has already counted a violation (at its touchdown,
        or by sliding into a zone); it counts again only after a new touchdown."""
        self.slide_violations: list[Touchdown] = []
        """Loaded feet that entered a zone after a clean touchdown, since last cleared."""
        self._contact = [False] * C.N_LEGS
        self._liftoff_pos = np.zeros((C.N_LEGS, 3))
        self._contact_start = np.zeros((C.N_LEGS, 2))
        self.slide = 0.0
        """Horizontal slide (m) of the contacts that ended since it was last cleared."""
        self._views: dict[str, np.ndarray] = {}

    # ---- model and views ------------------------------------------------------------------
    @property
    def zone_rects(self) -> list[tuple[float, float, float, float]]:
        """The true zones of the loaded layout, ``(x_min, x_max, y_min, y_max)`` each (m)."""
        return self._zone_rects

    @property
    def dt(self) -> float:
        """Control period (s): physics timestep x frame_skip."""
        return float(self._opt.timestep) * self.frame_skip

    def load(self, layout: Layout) -> bool:
        """Use ``layout``; returns True if the model was rebuilt."""
        if layout == self.layout:
            return False
        model = build_model(layout, self.xml_file)
        lo, hi = TIMESTEP_RANGE
        if not lo <= model.opt.timestep <= hi:
            raise ValueError(
                f"xml_file={str(self.xml_file)!r}: timestep={model.opt.timestep!r} s must be "
                f"in [{lo}, {hi}]"
            )
        self.model = model
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        self.data = mujoco.MjData(self.model)
        self.ids = robot.RobotIds.from_model(self.model)
        self.layout = layout
        self._rects = np.array(
            [[o.x_min, o.x_max, o.y_min, o.y_max] for o in layout.obstacles], dtype=np.float64
        ).reshape(-1, 4)
        self._zone_rects = [tuple(r) for r in self._rects.tolist()]
        self._zone_span = (
            (min(r[0] for r in self._zone_rects), max(r[1] for r in self._zone_rects))
            if self._zone_rects
            else (0.0, 0.0)
        )
        self._bind()
        return True

    @property
    def views(self) -> dict[str, np.ndarray]:
        """Arrays bound into ``data`` once per model: ``qpos``, ``qvel``, ``ctrl`` (the
        actuators), ``force`` (actuator forces), ``jvel`` (joint velocities), ``touch``
        (foot touch sensors), ``warnings`` (MuJoCo warning counters). Read-only use."""
        return self._views

    def _bind(self) -> None:
        d, ids = self.data, self.ids
        self._views = {
            "qpos": d.qpos,
            "qvel": d.qvel,
            "ctrl": d.ctrl[as_index(ids.actuators)],
            "force": d.actuator_force[as_index(ids.actuators)],
            "jvel": d.qvel[as_index(ids.joint_dof)],
            "touch": d.sensordata[as_index(ids.touch_adr)],
            "warnings": d.warning.number[_BAD_STATE_WARNINGS],
            "trunk_vel": d.qvel[0:3],
        }
        self._opt = self.model.opt
        self._feet_index = ids.foot_sites
        self._feet_xpos = d.site_xpos[as_index(ids.foot_sites)]  # a view where consecutive
        # The same views as attributes, for the per-step path (a dict lookup less each).
        self._warnings = self._views["warnings"]
        self._ctrl = self._views["ctrl"]
        self._force = self._views["force"]
        self._jvel = self._views["jvel"]
        self._touch = self._views["touch"]
        self._trunk_vel = self._views["trunk_vel"]
        self._power = np.zeros(len(ids.actuators))

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        state["_views"] = {}
        for key in (
            "_opt",
            "_warnings",
            "_ctrl",
            "_force",
            "_jvel",
            "_touch",
            "_trunk_vel",
            "_power",
            "_feet_xpos",
        ):
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        if self.layout is not None:
            self._bind()

    # ---- episode --------------------------------------------------------------------------
    def reset(
        self, rng: np.random.Generator, noise_scale: float = 0.0, settle: float = SETTLE_TIME
    ) -> None:
        """Nominal standing pose plus uniform joint noise (rad), loaded and at rest.

        The joints are set to ``nominal + noise``, the lowest foot is put on the ground, and
        the robot stands for ``settle`` s under the PD hold of that pose, so that it starts
        in its loaded equilibrium (the servos' static deflection under the 55 kg) instead
        of sagging and shifting by about 1 cm in its first 0.5 s. The settled robot is then
        moved back to x = y = 0, its velocities are zeroed and the time restarts at 0.
        """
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
        n = round(settle / float(m.opt.timestep))
        if n > 0:
            mujoco.mj_step(m, d, nstep=n)
            d.qpos[0:2] = 0.0
            d.qvel[:] = 0.0
            d.time = 0.0
            mujoco.mj_forward(m, d)
        self.settle_contacts()

    def settle_contacts(self) -> None:
        """Take the current state as the start of the bookkeeping: every foot counts as on
        the ground (no touchdown at the start) and lifts off from where it is now."""
        self._contact = [True] * C.N_LEGS
        self._liftoff_pos[:] = robot.foot_positions(self.data, self.ids)
        self._contact_start[:] = self._liftoff_pos[:, :2]
        self.slide = 0.0
        self._zoned = [False] * C.N_LEGS
        self.slide_violations = []

    def contacts(self) -> NDArray[np.bool_]:
        """Which feet are on the ground (touch force above ``CONTACT_THRESHOLD``)."""
        return robot.foot_forces(self.data, self.ids) > CONTACT_THRESHOLD

    def step(self, ctrl: FloatArray) -> StepResult:
        """Apply actuator commands for one control step (``frame_skip`` physics steps).

        Divergence is read from MuJoCo's bad-state warnings, which ``mj_step`` raises at
        every substep for a NaN/inf/huge ``qpos`` or ``qvel`` (before integrating) or
        ``qacc``; a step that raises none integrates a checked, bounded ``qacc`` into a
        checked ``qvel``, so its result is finite. A trunk faster than ``MAX_TRUNK_SPEED``
        after the step is a divergence too.
        """
        return StepResult._make(self.step_tuple(ctrl))

    def step_tuple(
        self, ctrl: FloatArray
    ) -> tuple[tuple[Touchdown, ...], NDArray[np.bool_], bool, float]:
        """:meth:`step` with the result as a plain tuple in :class:`StepResult` order
        (the envs' per-step path; a NamedTuple costs a little more to build)."""
        warnings = self._warnings
        bad_before = warnings.tolist()
        self._ctrl[:] = ctrl
        d = self.data
        # All frame_skip substeps in one call: the contacts and touchdowns are read at the
        # control rate, and a bad-state warning of any substep stays in the counters.
        mujoco.mj_step(self.model, d, nstep=self.frame_skip)
        vx, vy, vz = self._trunk_vel.tolist()
        if warnings.tolist() != bad_before or vx * vx + vy * vy + vz * vz > _MAX_SPEED_SQ:
            self._contact = [False] * C.N_LEGS
            return _NO_TOUCHDOWNS, np.zeros(C.N_LEGS, dtype=bool), True, 0.0
        power = np.multiply(self._force, self._jvel, out=self._power).tolist()
        energy = sum([p for p in power if p > 0.0]) * (self._opt.timestep * self.frame_skip)
        touch = self._touch.tolist()
        contact = [f > CONTACT_THRESHOLD for f in touch]
        if contact == self._contact:
            if self._zone_rects:
                self._count_slides(touch)
            return _NO_TOUCHDOWNS, _NO_LIFTOFFS, False, energy
        before, self._contact = self._contact, contact
        lifted = np.array([b and not c for b, c in zip(before, contact, strict=True)])
        landed = np.array([c and not b for b, c in zip(before, contact, strict=True)])
        feet = d.site_xpos[self._feet_index]
        self._liftoff_pos[lifted] = feet[lifted]
        if lifted.any():
            moved = feet[lifted, :2] - self._contact_start[lifted]
            self.slide += float(np.sum(np.hypot(moved[:, 0], moved[:, 1])))
        touchdowns = _NO_TOUCHDOWNS
        if landed.any():
            self._contact_start[landed] = feet[landed, :2]
            far = np.linalg.norm(feet - self._liftoff_pos, axis=1) >= RETOUCH_DISTANCE
            legs = np.nonzero(landed & far)[0]
            if len(legs):
                inside = points_in_rectangles(feet[legs, :2], self._rects)
                t = float(d.time)
                touchdowns = tuple(
                    Touchdown(C.LEGS[i], float(feet[i, 0]), float(feet[i, 1]), t, bool(z))
                    for i, z in zip(legs, inside, strict=True)
                )
                for i, z in zip(legs.tolist(), inside.tolist(), strict=True):
                    self._zoned[i] = z
        if self._zone_rects:
            self._count_slides(touch)
        return touchdowns, lifted, False, energy

    def _count_slides(self, touch: list[float]) -> None:
        """Record each loaded foot (touch above ``SLIDE_LOAD``) whose centre lies in a zone
        while its contact has not counted a violation yet (plain floats: 4 feet, few zones;
        this runs every control step on a layout with zones)."""
        zoned, load = self._zoned, C.SLIDE_LOAD
        if all(f <= load or z for f, z in zip(touch, zoned, strict=True)):
            return
        lo, hi = self._zone_span
        for i, (x, y, _) in enumerate(self._feet_xpos.tolist()):
            if touch[i] <= load or zoned[i] or x < lo or x > hi:
                continue
            for x0, x1, y0, y1 in self._zone_rects:
                if x0 <= x <= x1 and y0 <= y <= y1:
                    zoned[i] = True
                    t = float(self.data.time)
                    self.slide_violations.append(Touchdown(C.LEGS[i], x, y, t, True))
                    break
