"""Shared machinery of the frog_env ids: layouts, physics, perception, reward, episode end.

Subclasses define the action space and how an action becomes actuator commands; they call
:meth:`FrogBaseEnv._advance` once per control step (it returns True when the episode must
end) and :meth:`FrogBaseEnv._finish` once per env step.

The per-step path is kept lean (see ``benchmarks/step_rate.py``): the state is read through
the sim's bound views, the observation is filled into preallocated buffers, and the map
window is computed by a :class:`frog_env.observation.MapSampler`.
"""

from __future__ import annotations

import collections
import math
import os
from collections.abc import Mapping
from dataclasses import replace
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import observation, rewards, robot
from frog_env.constants import CONTACT_THRESHOLD
from frog_env.perception import ForbiddenMap, Perception, PerceptionConfig
from frog_env.perturbation import (
    NominalPhysics,
    Perturbation,
    PerturbationConfig,
    apply_physics,
    draw,
    push_force,
)
from frog_env.scene import DEFAULT_XML, copy_model
from frog_env.sim import DEFAULT_FRAME_SKIP, FrogSim, Touchdown, as_index
from frog_env.terrain import Layout, TerrainConfig, generate_layout, load_layout

DEFAULT_CAMERA = {"distance": 4.0, "elevation": -25.0, "azimuth": 120.0, "lookat": [0.0, 0.0, 0.5]}
RESET_OPTIONS = ("layout",)
REWARD_KEYS = (
    "reward_forward",
    "reward_energy",
    "reward_violation",
    "reward_fall",
    "reward_slip",
    "reward_near_miss",
    "reward_foothold",
)
_ZERO_TERMS = dict.fromkeys(REWARD_KEYS, 0.0)
MAX_MAP_SAMPLES = 1000
"""Most map samples per track in the observation (``map_samples``)."""
MAX_NEAR_MISS_MARGIN = 1.0
"""Largest ``near_miss_margin`` (m): wider than a zone gap, every touchdown is a near miss."""
MAX_RENDER_SIZE = 8192
"""Largest render ``width`` and ``height`` (pixels)."""
MAX_RESET_NOISE = 0.5
"""Largest ``reset_noise_scale`` (rad): more starts the joints anywhere in their range, or
outside it, and the start pose is no longer a standing robot."""


def _as_config(value: Any, cls: type, name: str) -> Any:
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        try:
            return cls(**value)
        except TypeError as err:
            raise ValueError(f"{name}: {err}") from None
        except ValueError as err:
            raise ValueError(f"{name}: {err}") from None
    raise ValueError(f"{name} must be a {cls.__name__} or a dict, got {value!r}")


def _finite(name: str, value: Any, lo: float | None = None, strict: bool = True) -> float:
    """``value`` as a float; ValueError naming it unless finite and above ``lo``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name}={value!r} must be a number")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{name}={value!r} must be finite")
    if lo is not None and (out <= lo if strict else out < lo):
        raise ValueError(f"{name}={value!r} must be {'>' if strict else '>='} {lo}")
    return out


def _positive_int(name: str, value: Any, hi: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"{name}={value!r} must be an integer >= 1")
    if hi is not None and value > hi:
        raise ValueError(f"{name}={value!r} must be an integer in [1, {hi}]")
    return int(value)


class _StepAccumulator:
    """What the control steps of one env step add up to."""

    __slots__ = (
        "closeness",
        "control_steps",
        "diverged",
        "energy",
        "fell",
        "foothold_error",
        "goal",
        "new_violations",
        "slide",
        "slides",
        "touchdowns",
        "x_start",
    )

    def __init__(self, x_start: float = 0.0):
        self.touchdowns: list[Touchdown] = []
        self.slides: list[Touchdown] = []
        self.restart(x_start)

    def restart(self, x_start: float) -> None:
        """Start the next env step at trunk x ``x_start`` (m)."""
        self.x_start = x_start
        self.control_steps = 0
        self.energy = 0.0
        self.closeness = 0.0
        self.foothold_error = 0.0
        self.new_violations = 0
        self.slide = 0.0
        if self.touchdowns:
            self.touchdowns = []
        if self.slides:
            self.slides = []
        self.diverged = False
        self.fell = False
        self.goal = False


class FrogBaseEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Base class; see :class:`frog_env.envs.frog_cross_v0.FrogCrossEnv` for the documentation."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["human", "rgb_array", "depth_array"],
        "render_fps": 50,
    }
    has_controller: ClassVar[bool] = False
    """True for the ids driven by the scripted controller (they accept belief perturbations
    of the controller's kinematics)."""
    rate_terms_per_control_step: ClassVar[bool] = False
    """If True, the rate terms (forward, slip) of a step spanning n control steps are divided
    by one control step's duration instead of n of them: the step's reward is then the sum
    of the per-control-step rewards of the same trajectory (the period-level residual id)."""

    def __init__(
        self,
        xml_file: str | os.PathLike[str] = DEFAULT_XML,
        frame_skip: int = DEFAULT_FRAME_SKIP,
        terrain: TerrainConfig | Mapping[str, Any] | None = None,
        perception: PerceptionConfig | Mapping[str, Any] | None = None,
        forward_reward_weight: float = 1.0,
        energy_cost_weight: float = 0.002,
        violation_penalty: float = 10.0,
        fall_penalty: float = 50.0,
        slip_penalty: float = 0.5,
        near_miss_penalty: float = 0.0,
        near_miss_margin: float = rewards.NEAR_MISS_MARGIN,
        terminate_on_violation: bool = True,
        min_trunk_height: float = 0.45,
        max_tilt: float = 0.6,
        map_length: float = 1.5,
        map_samples: int = 30,
        reset_noise_scale: float = 0.01,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera_name: str | None = None,
        perturbation: PerturbationConfig | Mapping[str, Any] | None = None,
    ):
        modes = self.metadata["render_modes"]
        if render_mode is not None and render_mode not in modes:
            raise ValueError(f"render_mode={render_mode!r} is not one of {modes} or None")
        frame_skip = _positive_int("frame_skip", frame_skip)
        self.map_samples = _positive_int("map_samples", map_samples, MAX_MAP_SAMPLES)
        self.width = _positive_int("width", width, MAX_RENDER_SIZE)
        self.height = _positive_int("height", height, MAX_RENDER_SIZE)
        if camera_name is not None and not isinstance(camera_name, str):
            raise ValueError(f"camera_name={camera_name!r} must be a camera name or None")
        self.min_trunk_height = _finite("min_trunk_height", min_trunk_height, 0.0)
        self.max_tilt = _finite("max_tilt", max_tilt, 0.0)
        if self.max_tilt > math.pi:
            raise ValueError(f"max_tilt={max_tilt!r} must be <= pi")
        self.map_length = _finite("map_length", map_length, 0.0)
        self.reset_noise_scale = _finite("reset_noise_scale", reset_noise_scale, 0.0, False)
        if self.reset_noise_scale > MAX_RESET_NOISE:
            raise ValueError(
                f"reset_noise_scale={reset_noise_scale!r} must be <= {MAX_RESET_NOISE} rad"
            )
        if not isinstance(terminate_on_violation, bool | np.bool_):
            raise ValueError(f"terminate_on_violation={terminate_on_violation!r} must be a bool")
        self.terminate_on_violation = bool(terminate_on_violation)
        self.weights = rewards.RewardWeights(
            _finite("forward_reward_weight", forward_reward_weight),
            _finite("energy_cost_weight", energy_cost_weight),
            _finite("violation_penalty", violation_penalty),
            _finite("fall_penalty", fall_penalty),
            _finite("slip_penalty", slip_penalty),
            _finite("near_miss_penalty", near_miss_penalty),
        )
        self.near_miss_margin = _finite("near_miss_margin", near_miss_margin, 0.0)
        if self.near_miss_margin > MAX_NEAR_MISS_MARGIN:
            raise ValueError(
                f"near_miss_margin={near_miss_margin!r} must be <= {MAX_NEAR_MISS_MARGIN} m"
            )
        self.terrain_config: TerrainConfig = _as_config(terrain, TerrainConfig, "terrain")
        self.perception_config: PerceptionConfig = _as_config(
            perception, PerceptionConfig, "perception"
        )
        self.perturbation_config = PerturbationConfig.from_value(perturbation)
        if self.perturbation_config.leg_length_scale != 1.0 and not self.has_controller:
            raise ValueError(
                f"perturbation leg_length_scale={self.perturbation_config.leg_length_scale!r}: "
                f"{type(self).__name__} has no controller whose kinematics it could miscalibrate"
            )
        self.perturbation = Perturbation()
        """This episode's draw of ``perturbation_config`` (``info["perturbation"]`` at reset)."""
        self._nominal_physics: NominalPhysics | None = None
        self._physics_changed = False
        self._delay: collections.deque[NDArray[np.float64]] | None = None
        self._pushes = False
        self.render_mode = render_mode
        self._camera = self.perception_config.model != "perfect"
        self.update_perception_each_step = True
        """Refresh a camera map every env step (False in the residual ids, whose controller
        refreshes it once per gait period, at its planning point)."""

        self.sim = FrogSim(xml_file, frame_skip)
        self.sim.load(generate_layout(self.terrain_config, np.random.default_rng(0)))
        cam = C.TRACK_CAMERA if camera_name is None else camera_name
        if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, str(cam)) < 0:
            raise ValueError(f"camera_name={camera_name!r}: the model has no such camera")
        self.camera_name = cam
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.sim.dt)}
        self.frame_skip = self.sim.frame_skip
        self.observation_structure = observation.observation_structure(self.map_samples)
        self.observation_space = self._make_observation_space()
        self._renderer: Any = None
        self.perception: Perception | None = None
        self._violations = 0
        self._slide_violations = 0
        self._acc = _StepAccumulator()
        self._goal_x = self.layout.goal_x
        self._dt = self.sim.dt
        self._bind_observation()
        self._last_obs = np.zeros(self.observation_space.shape, dtype=np.float32)
        self._last_kin = (0.0, 0.0, 0.0, 0.0, 0.0)
        self._state: tuple[list[float], list[float]] | None = None
        """The state as lists while :meth:`_finish` builds the observation, else None."""

    # ---- spaces ---------------------------------------------------------------------------
    def _make_observation_space(self) -> spaces.Box:
        lo, hi = [], []
        for name, size in self.observation_structure.items():
            if name == "trunk_quat":
                lo += [-1.0] * size
                hi += [1.0] * size
            elif name in ("foot_contact", "map_left", "map_right"):
                lo += [0.0] * size
                hi += [1.0] * size
            else:
                lo += [-np.inf] * size
                hi += [np.inf] * size
        return spaces.Box(np.array(lo, np.float32), np.array(hi, np.float32), dtype=np.float32)

    def _bind_observation(self) -> None:
        ids = self.sim.ids
        self._obs_builder = observation.ObservationBuilder(
            self.map_samples, as_index(ids.joint_qpos), as_index(ids.joint_dof)
        )
        self._sampler: observation.MapSampler | None = None

    # ---- properties -----------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Control period (s) = model timestep x frame_skip."""
        return self.sim.dt

    @property
    def model(self) -> mujoco.MjModel:
        return self.sim.model

    @property
    def data(self) -> mujoco.MjData:
        return self.sim.data

    @property
    def layout(self) -> Layout:
        assert self.sim.layout is not None
        return self.sim.layout

    @property
    def violations(self) -> int:
        """Touchdowns inside a forbidden zone so far in this episode."""
        return self._violations

    @property
    def slide_violations(self) -> int:
        """Loaded feet that slid into a forbidden zone after a clean touchdown, so far."""
        return self._slide_violations

    def forbidden_map(self) -> ForbiddenMap:
        """The perceived forbidden map of the current step."""
        assert self.perception is not None, "call reset() first"
        return self.perception.map

    # ---- reset ----------------------------------------------------------------------------
    def _choose_layout(self, options: Mapping[str, Any] | None) -> Layout:
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"reset options must be a dict, got {options!r}")
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; known: {list(RESET_OPTIONS)}")
        src = options.get("layout")
        if src is None:
            return generate_layout(self.terrain_config, self.np_random)
        if isinstance(src, str | os.PathLike):
            try:
                return load_layout(src)
            except ValueError as err:
                raise ValueError(f"options['layout']: {err}") from None
        if isinstance(src, Layout | Mapping):
            return load_layout(src)
        raise ValueError(f"options['layout'] must be a path, a dict or a Layout, got {src!r}")

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        layout = self._choose_layout(options)
        if self.sim.load(layout):
            self._bind_observation()
            self._nominal_physics, self._physics_changed = None, False
            if self._renderer is not None:
                self._renderer.close()
                self._renderer = None
        self.perturbation = draw(self.perturbation_config, self.np_random)
        self._apply_physics(self.perturbation)
        self.sim.reset(self.np_random, self.reset_noise_scale)
        self._start_actuation(self.perturbation)
        qpos = self.data.qpos
        self.perception = self._perceive(layout, self.perturbation)
        self.perception.update(
            float(qpos[0]), float(qpos[1]), robot.yaw_of(qpos[3:7]), ground_y=robot.ground_y(qpos)
        )
        self._violations = 0
        self._slide_violations = 0
        self._goal_x = layout.goal_x
        self._dt = self.sim.dt
        self._acc = _StepAccumulator(x_start=float(qpos[0]))
        self._on_reset()
        obs = self._get_obs()
        info = self._info(None)
        info["perturbation"] = self.perturbation.to_dict()
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _on_reset(self) -> None:
        """Hook for subclasses (the scripted controller resets here)."""

    # ---- perturbations (frog_env.perturbation) -------------------------------------------
    def _apply_physics(self, p: Perturbation) -> None:
        """Set the model's payload, foot friction and torque limits for ``p`` (physics); the
        nominal draw on a model never changed touches nothing."""
        changes = p.payload_mass > 0.0 or p.foot_friction is not None or p.motor_strength != 1.0
        if not changes and not self._physics_changed:
            return
        ids = self.sim.ids
        if self._nominal_physics is None:
            self._nominal_physics = NominalPhysics.of(
                self.model, ids.trunk, ids.foot_geoms, ids.actuators
            )
        apply_physics(
            self.model, ids.trunk, ids.foot_geoms, ids.actuators, self._nominal_physics, p
        )
        self._physics_changed = changes

    def belief_model(self) -> mujoco.MjModel:
        """The model the controller believes in: the nominal one, whatever the payload."""
        if not self._physics_changed or self._nominal_physics is None:
            return self.model
        model = copy_model(self.model)
        ids = self.sim.ids
        apply_physics(
            model, ids.trunk, ids.foot_geoms, ids.actuators, self._nominal_physics, Perturbation()
        )
        return model

    def _start_actuation(self, p: Perturbation) -> None:
        """Latency queue (filled with the settled hold command) and pushes of ``p``."""
        steps = p.latency_steps(self.sim.dt)
        hold = self.sim.views["ctrl"].copy()
        self._delay = collections.deque([hold.copy() for _ in range(steps)]) if steps else None
        self._pushes = bool(p.push_times)

    def _perceive(self, layout: Layout, p: Perturbation) -> Perception:
        """The perception of ``layout`` under ``p``'s beliefs: the map shifted by
        ``perception_bias_x`` and its edges' noise set to ``perception_noise``."""
        cfg = self.perception_config
        if p.perception_noise is not None:
            cfg = replace(cfg, boundary_noise=p.perception_noise)
        seen = layout
        if p.perception_bias_x != 0.0:
            b = p.perception_bias_x
            try:
                seen = replace(
                    layout,
                    obstacles=tuple(
                        replace(o, x_min=o.x_min + b, x_max=o.x_max + b) for o in layout.obstacles
                    ),
                )
            except ValueError as err:
                raise ValueError(f"perturbation perception_bias_x={b!r}: {err}") from None
        return Perception(seen, cfg, self.np_random)

    # ---- stepping -------------------------------------------------------------------------
    def _advance(self, ctrl: NDArray[np.float64]) -> bool:
        """One control step with actuator commands ``ctrl``; True if the episode must end."""
        if self._delay is not None:  # actuation latency: the command of k steps ago
            self._delay.append(np.array(ctrl, dtype=np.float64))
            ctrl = self._delay.popleft()
        if self._pushes:
            fx, fy = push_force(self.perturbation, float(self.data.time))
            self.data.xfrc_applied[self.sim.ids.trunk, 0:2] = (fx, fy)
        touchdowns, _, diverged, energy = self.sim.step_tuple(ctrl)
        acc = self._acc
        acc.control_steps += 1
        if diverged:
            acc.diverged = True
            acc.fell = acc.goal = False
            return True
        acc.energy += energy
        if self.sim.slide:
            acc.slide += self.sim.slide
            self.sim.slide = 0.0
        if touchdowns:
            acc.touchdowns.extend(touchdowns)
            bad = sum(t.in_zone for t in touchdowns)
            acc.new_violations += bad
            self._violations += bad
            if self.weights.near_miss:
                rects, margin = self.sim.zone_rects, self.near_miss_margin
                for t in touchdowns:
                    if not t.in_zone:
                        acc.closeness += rewards.near_miss(t.x, t.y, rects, margin)
        if self.sim.slide_violations:
            acc.slides.extend(self.sim.slide_violations)
            n = len(self.sim.slide_violations)
            acc.new_violations += n
            self._slide_violations += n
            self.sim.slide_violations = []
        acc.fell, acc.goal = self._episode_flags()
        return acc.fell or acc.goal or (acc.new_violations > 0 and self.terminate_on_violation)

    def _episode_flags(self) -> tuple[bool, bool]:
        """(fell, goal reached) for the current, finite, state."""
        q = self.sim.views["qpos"].tolist()
        qx, qy = q[4], q[5]
        cos_tilt = 1.0 - 2.0 * (qx * qx + qy * qy)
        tilt = math.acos(min(1.0, max(-1.0, cos_tilt)))
        fell = rewards.has_fallen(q[2], tilt, self.min_trunk_height, self.max_tilt)
        return fell, q[0] >= self._goal_x

    def _finish(
        self, extra_info: Mapping[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Reward, episode end and info for the env step that the last _advance calls made."""
        acc = self._acc
        diverged = acc.diverged
        if acc.control_steps == 0 and not diverged:
            acc.fell, acc.goal = self._episode_flags()
        fell, goal = acc.fell, acc.goal
        if diverged:
            x_now = acc.x_start
            kin = self._last_kin
        else:
            # The state is read once here for the reward, the observation and the info.
            views = self.sim.views
            state = (views["qpos"].tolist(), views["qvel"].tolist())
            kin = self._kinematics(state)
            x_now = kin[0]
        reward, terms = rewards.reward_and_terms(
            self.weights,
            x_now - acc.x_start,
            self._dt * (1 if self.rate_terms_per_control_step else max(acc.control_steps, 1)),
            acc.energy,
            acc.new_violations,
            fell or diverged,
            acc.slide,
            acc.closeness,
            acc.foothold_error,
        )
        terminated = bool(
            diverged or fell or goal or (acc.new_violations > 0 and self.terminate_on_violation)
        )
        if diverged:
            obs = self._last_obs.copy()
        else:
            if self._camera and self.update_perception_each_step and self.perception is not None:
                self.perception.update(x_now, kin[1], kin[3], ground_y=kin[4])
            self._state = state
            try:
                obs = self._get_obs()
            finally:
                self._state = None
        info = self._info(terms, kin, extra_info)
        acc.restart(x_now)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    # ---- observation and info -------------------------------------------------------------
    def _get_obs(self) -> NDArray[np.float32]:
        views = self.sim.views
        qpos, qvel = views["qpos"], views["qvel"]
        state = self._state  # set by _finish: this state as lists
        if state is None:
            state = (qpos.tolist(), qvel.tolist())
        perception = self.perception
        assert perception is not None, "call reset() first"
        fmap = perception.map
        sampler = self._sampler
        if sampler is None or sampler.fmap is not fmap:
            sampler = self._sampler = observation.MapSampler(
                fmap, self.map_length, self.map_samples
            )
        window = sampler.window(state[0][0])
        contacts = [f > CONTACT_THRESHOLD for f in views["touch"].tolist()]
        obs = self._obs_builder.build(qpos, qvel, contacts, window, state)
        self._last_obs = obs
        return obs

    def _kinematics(
        self, state: tuple[list[float], list[float]] | None = None
    ) -> tuple[float, float, float, float, float]:
        """Trunk x, y (m), forward velocity (m/s), yaw (rad) and ground y (m,
        :func:`robot.ground_y`) of the current, finite, state
        (``state``: qpos and qvel as lists, if read already); kept as the last finite ones
        (for the info of a diverged step)."""
        if state is None:
            views = self.sim.views
            state = (views["qpos"].tolist(), views["qvel"].tolist())
        q = state[0]
        kin = self._last_kin = (q[0], q[1], state[1][0], robot.yaw_of(q[3:7]), robot.ground_y(q))
        return kin

    def _info(
        self,
        terms: Mapping[str, float] | None,
        kin: tuple[float, float, float, float, float] | None = None,
        extra_info: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """The step info; ``kin`` from :meth:`_kinematics` if already read for this state."""
        acc = self._acc
        if kin is None:
            kin = self._last_kin if acc.diverged else self._kinematics()
        x, y, vx, yaw, y_ground = kin
        info: dict[str, Any] = {
            "x_position": x,
            "y_position": y,
            "ground_y": y_ground,
            "x_velocity": vx,
            "yaw": yaw,
            "violations": self._violations,
            "slide_violations": self._slide_violations,
            "slides": tuple(t.to_dict() for t in acc.slides) if acc.slides else (),
            "touchdowns": tuple(t.to_dict() for t in acc.touchdowns) if acc.touchdowns else (),
            "fell": bool(acc.fell),
            "goal_reached": bool(acc.goal),
            "physics_diverged": bool(acc.diverged),
            "time": float(self.sim.data.time),
            "energy": float(acc.energy),
            "foot_slide": float(acc.slide),
            **(_ZERO_TERMS if terms is None else terms),
        }
        if extra_info:
            info.update(extra_info)
        return info

    # ---- rendering ------------------------------------------------------------------------
    def render(self) -> NDArray[np.uint8] | NDArray[np.float32] | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to make()")
            return None
        if self._renderer is None:
            from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

            self._renderer = MujocoRenderer(
                self.model,
                self.data,
                None,
                width=self.width,
                height=self.height,
                camera_name=self.camera_name,
            )
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ---- pickling -------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_sampler"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind_observation()
