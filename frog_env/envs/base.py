"""Shared machinery of the frog_env ids: layouts, physics, perception, reward, episode end.

Subclasses define the action space and how an action becomes actuator commands; they call
:meth:`FrogBaseEnv._advance` once per control step and :meth:`FrogBaseEnv._finish` once per
env step.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import observation, rewards, robot
from frog_env.perception import ForbiddenMap, Perception, PerceptionConfig
from frog_env.scene import DEFAULT_XML
from frog_env.sim import FrogSim, Touchdown
from frog_env.terrain import Layout, TerrainConfig, generate_layout, load_layout

DEFAULT_CAMERA = {"distance": 4.0, "elevation": -25.0, "azimuth": 120.0, "lookat": [0.0, 0.0, 0.5]}
RESET_OPTIONS = ("layout",)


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
    raise ValueError(f"{name} must be a {cls.__name__} or a dict, got {value!r}")


@dataclass
class _StepAccumulator:
    """What the control steps of one env step add up to."""

    x_start: float = 0.0
    control_steps: int = 0
    energy: float = 0.0
    new_violations: int = 0
    touchdowns: list[Touchdown] = field(default_factory=list)
    diverged: bool = False


class FrogBaseEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Base class; see :class:`frog_env.envs.frog_cross_v0.FrogCrossEnv` for the documentation."""

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 50}

    def __init__(
        self,
        xml_file: str | os.PathLike[str] = DEFAULT_XML,
        frame_skip: int = 10,
        terrain: TerrainConfig | Mapping[str, Any] | None = None,
        perception: PerceptionConfig | Mapping[str, Any] | None = None,
        forward_reward_weight: float = 1.0,
        energy_cost_weight: float = 0.002,
        violation_penalty: float = 10.0,
        fall_penalty: float = 50.0,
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
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r} is not one of {self.metadata['render_modes']}"
            )
        for name, value, lo in (
            ("min_trunk_height", min_trunk_height, 0.0),
            ("max_tilt", max_tilt, 0.0),
            ("map_length", map_length, 0.0),
            ("reset_noise_scale", reset_noise_scale, -1e-300),
        ):
            if not np.isfinite(value) or value <= lo:
                raise ValueError(f"{name}={value!r} must be a finite number > {max(lo, 0.0)}")
        if not isinstance(map_samples, int | np.integer) or map_samples < 1:
            raise ValueError(f"map_samples={map_samples!r} must be an integer >= 1")
        self.terrain_config: TerrainConfig = _as_config(terrain, TerrainConfig, "terrain")
        self.perception_config: PerceptionConfig = _as_config(
            perception, PerceptionConfig, "perception"
        )
        self.weights = rewards.RewardWeights(
            forward_reward_weight, energy_cost_weight, violation_penalty, fall_penalty
        )
        self.terminate_on_violation = bool(terminate_on_violation)
        self.min_trunk_height = float(min_trunk_height)
        self.max_tilt = float(max_tilt)
        self.map_length = float(map_length)
        self.map_samples = int(map_samples)
        self.reset_noise_scale = float(reset_noise_scale)
        self.render_mode = render_mode
        self.width, self.height, self.camera_name = int(width), int(height), camera_name

        self.sim = FrogSim(xml_file, frame_skip)
        self.sim.load(generate_layout(self.terrain_config, np.random.default_rng(0)))
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.sim.dt)}
        self.frame_skip = self.sim.frame_skip
        self.observation_structure = observation.observation_structure(self.map_samples)
        self.observation_space = self._make_observation_space()
        self._renderer: Any = None
        self.perception: Perception | None = None
        self._violations = 0
        self._acc = _StepAccumulator()
        self._init_kwargs: dict[str, Any] = {}

    # ---- spaces ---------------------------------------------------------------------------
    def _make_observation_space(self) -> spaces.Box:
        lo, hi = [], []
        for name, size in self.observation_structure.items():
            if name in ("trunk_quat",):
                lo += [-1.0] * size
                hi += [1.0] * size
            elif name in ("foot_contact", "map_left", "map_right"):
                lo += [0.0] * size
                hi += [1.0] * size
            else:
                lo += [-np.inf] * size
                hi += [np.inf] * size
        return spaces.Box(np.array(lo, np.float32), np.array(hi, np.float32), dtype=np.float32)

    # ---- properties -----------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Control period (s) = model timestep x frame_skip."""
        return self.sim.dt

    @property
    def model(self) -> Any:
        return self.sim.model

    @property
    def data(self) -> Any:
        return self.sim.data

    @property
    def layout(self) -> Layout:
        assert self.sim.layout is not None
        return self.sim.layout

    @property
    def violations(self) -> int:
        return self._violations

    def forbidden_map(self) -> ForbiddenMap:
        """The perceived forbidden map of the current step."""
        assert self.perception is not None, "call reset() first"
        return self.perception.map

    # ---- reset ----------------------------------------------------------------------------
    def _choose_layout(self, options: Mapping[str, Any] | None) -> Layout:
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; known: {list(RESET_OPTIONS)}")
        src = options.get("layout")
        if src is None:
            return generate_layout(self.terrain_config, self.np_random)
        if isinstance(src, Layout):
            return src
        if isinstance(src, str | os.PathLike | Path | Mapping):
            return load_layout(src)
        raise ValueError(f"options['layout'] must be a path, a dict or a Layout, got {src!r}")

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        layout = self._choose_layout(options)
        if self.sim.load(layout) and self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.sim.reset(self.np_random, self.reset_noise_scale)
        self.perception = Perception(layout, self.perception_config, self.np_random)
        self.perception.update(float(self.data.qpos[0]), float(self.data.qpos[1]))
        self._violations = 0
        self._acc = _StepAccumulator(x_start=float(self.data.qpos[0]))
        self._on_reset()
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), self._info(terms=None, fell=False, goal=False)

    def _on_reset(self) -> None:
        """Hook for subclasses (the scripted controller resets here)."""

    # ---- stepping -------------------------------------------------------------------------
    def _advance(self, ctrl: NDArray[np.float64]) -> bool:
        """One control step with actuator commands ``ctrl``; True if the episode must end."""
        res = self.sim.step(ctrl)
        acc = self._acc
        acc.control_steps += 1
        acc.energy += res.energy
        acc.diverged |= res.diverged
        acc.touchdowns.extend(res.touchdowns)
        bad = sum(t.in_zone for t in res.touchdowns)
        acc.new_violations += bad
        self._violations += bad
        fell, goal = self._episode_flags()
        return acc.diverged or fell or goal or (bad > 0 and self.terminate_on_violation)

    def _episode_flags(self) -> tuple[bool, bool]:
        d = self.data
        if self._acc.diverged:
            return True, False
        fell = rewards.has_fallen(
            float(d.qpos[2]), robot.tilt(d.qpos[3:7]), self.min_trunk_height, self.max_tilt
        )
        return fell, float(d.qpos[0]) >= self.layout.goal_x

    def _finish(
        self, extra_info: Mapping[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Reward, episode end and info for the env step that the last _advance calls made."""
        acc = self._acc
        x_now = float(self.data.qpos[0]) if not acc.diverged else acc.x_start
        if not np.isfinite(x_now):
            x_now = acc.x_start
        fell, goal = self._episode_flags()
        dt = self.dt * max(acc.control_steps, 1)
        terms = rewards.reward_terms(
            self.weights, x_now - acc.x_start, dt, acc.energy, acc.new_violations, fell
        )
        reward = rewards.total(terms)
        terminated = bool(
            acc.diverged or fell or goal or (acc.new_violations > 0 and self.terminate_on_violation)
        )
        if self.perception is not None and not acc.diverged:
            self.perception.update(x_now, float(self.data.qpos[1]))
        obs = self._get_obs()
        info = self._info(terms, fell, goal)
        if extra_info:
            info.update(extra_info)
        self._acc = _StepAccumulator(x_start=x_now)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    # ---- observation and info -------------------------------------------------------------
    def _get_obs(self) -> NDArray[np.float32]:
        d = self.data
        window = observation.map_window(
            self.forbidden_map(), float(d.qpos[0]), self.map_length, self.map_samples
        )
        obs = observation.build(d, self.sim.ids, self.sim.contacts(), window)
        if not np.isfinite(obs).all():
            obs = np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        return np.clip(obs, self.observation_space.low, self.observation_space.high)

    def _info(self, terms: Mapping[str, float] | None, fell: bool, goal: bool) -> dict[str, Any]:
        d = self.data
        yaw, _, _ = robot.yaw_pitch_roll(d.qpos[3:7])
        info: dict[str, Any] = {
            "x_position": float(d.qpos[0]),
            "y_position": float(d.qpos[1]),
            "x_velocity": float(d.qvel[0]),
            "yaw": yaw,
            "violations": self._violations,
            "touchdowns": tuple(t.to_dict() for t in self._acc.touchdowns),
            "fell": bool(fell),
            "goal_reached": bool(goal),
            "physics_diverged": bool(self._acc.diverged),
            "time": float(d.time),
        }
        for key in ("reward_forward", "reward_energy", "reward_violation", "reward_fall"):
            info[key] = 0.0 if terms is None else float(terms[key])
        return info

    # ---- rendering ------------------------------------------------------------------------
    def render(self) -> NDArray[np.uint8] | NDArray[np.float32] | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to make()")
            return None
        if self._renderer is None:
            from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

            cam = self.camera_name or C.TRACK_CAMERA
            self._renderer = MujocoRenderer(
                self.model,
                self.data,
                DEFAULT_CAMERA if cam is None else None,
                width=self.width,
                height=self.height,
                camera_name=cam,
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
        return state
