"""Fault matrix of the env side (issue 26): every bad input gets a one-line error naming the
argument and its value, or the documented result.

Each row is a case id, a call (given a scratch folder) and what must happen: an error type
and a regex the message must match, or ``RESULT`` and the value the call must return.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import frog_env  # noqa: F401
from frog_env import intervals, terrain
from frog_env.amplitude import AmplitudeConfig
from frog_env.control import ControlConfig
from frog_env.controller import (
    ActuationConfig,
    ControllerConfig,
    GaitPlanConfig,
    GroundSeekConfig,
    HeadingConfig,
    StanceConfig,
    SwingConfig,
    TrunkConfig,
)
from frog_env.cpg import CPGConfig
from frog_env.envs.frog_cross_v0 import FrogCrossEnv
from frog_env.envs.residual_v0 import FrogCrossAmplitudeEnv, FrogCrossFootholdEnv
from frog_env.feedback import FeedbackConfig
from frog_env.joint_targets import JointTargetConfig
from frog_env.perception import Perception, PerceptionConfig
from frog_env.perturbation import PerturbationConfig
from frog_env.planner import PlannerConfig, initial_progress, lags, plan_period
from frog_env.rewards import RewardWeights
from frog_env.scene import ASSETS_DIR, MAX_GROUND_TILES, build_model
from frog_env.sequencer import SequencerConfig
from frog_env.terrain import Layout, Obstacle, TerrainConfig, is_feasible, load_layout

CROSS = "frog_env/FrogCross-v0"
FOOTHOLD = "frog_env/FrogCrossFoothold-v0"
AMPLITUDE = "frog_env/FrogCrossAmplitude-v0"
IDS = (CROSS, FOOTHOLD, AMPLITUDE)
RESULT = "result"
"""Expected-kind of a row whose call must return a value instead of raising."""
GOOD = {
    "version": 1,
    "goal_x": 8.0,
    "mode": "mark",
    "obstacles": [{"x_min": 1.2, "x_max": 1.5, "y_min": -0.7, "y_max": 0.0}],
}
GOOD_TEXT = json.dumps(GOOD)
ORIGINS = np.array([0.45, 0.45, -0.45, -0.45])
FREE = (intervals.EMPTY, intervals.EMPTY)

Case = Callable[[Path], Any]


def _file(tmp: Path, content: str | bytes, name: str = "layout.json") -> Path:
    path = tmp / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def _load(content: str | bytes, name: str = "layout.json") -> Case:
    return lambda tmp: load_layout(_file(tmp, content, name))


def _make(env_id: str, **kwargs: Any) -> Case:
    def call(_tmp: Path) -> None:
        gym.make(env_id, **kwargs).close()

    return call


def _step(env_id: str, action: Any) -> Case:
    def call(_tmp: Path) -> None:
        env = gym.make(env_id)
        try:
            env.reset(seed=0)
            env.unwrapped.step(action)
        finally:
            env.close()

    return call


def _trunk_at_1000_m_per_s(_tmp: Path) -> tuple[bool, bool, float]:
    env = gym.make(CROSS)
    env.reset(seed=0)
    env.unwrapped.data.qvel[0] = 1000.0
    _, reward, terminated, _, info = env.step(np.zeros(8))
    env.close()
    return bool(terminated), bool(info["physics_diverged"]), float(reward)


def _xml_with_timestep(tmp: Path, timestep: str) -> Path:
    text = (ASSETS_DIR / "scene.xml").read_text(encoding="utf-8")
    text = text.replace('<include file="frog.xml"/>', f'<include file="{ASSETS_DIR}/frog.xml"/>')
    return _file(tmp, text.replace('timestep="0.0025"', f'timestep="{timestep}"'), "s.xml")


def _exact_max_step_layouts(_tmp: Path) -> set[bool]:
    """is_feasible of a 0.35 m obstacle (0.45 m inflated: exactly A_max) at 730 positions."""
    xs = np.round(np.arange(1.2, 8.5, 0.01), 2).tolist()
    return {
        is_feasible(Layout(9.0, "mark", (Obstacle(x, x + 0.35, -0.5, 0.5),)), 0.45, 0.05)
        for x in xs
    }


def _spread_ditches(_tmp: Path) -> None:
    obstacles = tuple(
        Obstacle(2.0 * k, 2.0 * k + 0.2, -0.9 + 0.0017 * k, 0.1 + 0.0017 * k) for k in range(1, 200)
    )
    build_model(Layout(420.0, "ditch", obstacles))


def _reset_with(options: dict[str, Any]) -> Case:
    def call(_tmp: Path) -> None:
        env = gym.make(CROSS)
        try:
            env.reset(seed=0, options=options)
        finally:
            env.close()

    return call


HUGE_INT = "1" + "0" * 400
LONG_INT = "1" + "0" * 5000
DEEP = "[" * 100_000 + "]" * 100_000
TOO_MANY = {**GOOD, "obstacles": GOOD["obstacles"] * (terrain.MAX_OBSTACLES + 1)}

CASES: list[tuple[str, Case, Any, Any]] = [
    # ---- layout files
    (
        "layout-missing",
        lambda tmp: load_layout(tmp / "nope.json"),
        ValueError,
        r"nope\.json'.*not found",
    ),
    ("layout-directory", lambda tmp: load_layout(tmp), ValueError, r"is not a file"),
    (
        "layout-not-utf8",
        _load(b'{"version": \xff}', "latin.json"),
        ValueError,
        r"latin\.json'.*not UTF-8.*byte 12",
    ),
    (
        "layout-huge-int",
        _load(GOOD_TEXT.replace("8.0", HUGE_INT)),
        ValueError,
        r"layout\.json: goal_x=1000.*too large",
    ),
    (
        "layout-int-too-long",
        _load(GOOD_TEXT.replace("8.0", LONG_INT)),
        ValueError,
        r"layout\.json: invalid JSON: .*4300 digits",
    ),
    ("layout-deep", _load(DEEP), ValueError, r"layout\.json: invalid JSON: nested too deeply"),
    (
        "layout-duplicate-key",
        _load('{"version": 1, "version": 1, "goal_x": 8.0, "mode": "mark", "obstacles": []}'),
        ValueError,
        r"layout\.json: invalid JSON: duplicate key 'version'",
    ),
    (
        "layout-duplicate-obstacle-key",
        _load(GOOD_TEXT.replace('"x_max": 1.5', '"x_max": 1.5, "x_max": 1.6')),
        ValueError,
        r"duplicate key 'x_max'",
    ),
    (
        "layout-too-many",
        _load(json.dumps(TOO_MANY)),
        ValueError,
        r"1001 obstacles, more than MAX_OBSTACLES = 1000",
    ),
    ("layout-good", lambda tmp: load_layout(_file(tmp, GOOD_TEXT)).goal_x, RESULT, 8.0),
    ("layout-path-type", lambda tmp: Layout.from_json(3), ValueError, r"path=3"),  # type: ignore[arg-type]
    (
        "reset-layout-missing",
        _reset_with({"layout": "/nonexistent/x.json"}),
        ValueError,
        r"options\['layout'\].*x\.json",
    ),
    (
        "reset-layout-directory",
        lambda tmp: _reset_with({"layout": tmp})(tmp),
        ValueError,
        r"options\['layout'\]: layout file .* is not a file",
    ),
    ("reset-too-many", _reset_with({"layout": TOO_MANY}), ValueError, r"MAX_OBSTACLES = 1000"),
    # ---- bounded work
    (
        "terrain-density-1e6",
        _make(CROSS, terrain={"density": 1e6}),
        ValueError,
        r"density=1000000\.0.*MAX_EXPECTED_OBSTACLES = 500",
    ),
    (
        "terrain-long-corridor",
        _make(CROSS, terrain={"goal_x": 1e6}),
        ValueError,
        r"density=0\.5.*expected",
    ),
    (
        "layout-goal-x-huge",
        lambda _t: Layout(1e300, "ditch"),
        ValueError,
        r"goal_x=1e\+300 must be > 0\.65 .* <= MAX_GOAL_X = 1000000\.0",
    ),
    (
        "terrain-goal-x-huge",
        _make(CROSS, terrain={"goal_x": 1e7, "density": 0.0}),
        ValueError,
        r"goal_x=10000000\.0 must be > 0\.65 and <= MAX_GOAL_X",
    ),
    (
        "ditch-tiles",
        _spread_ditches,
        ValueError,
        rf"199 ditches.*MAX_GROUND_TILES = {MAX_GROUND_TILES}",
    ),
    (
        "timestep-0",
        lambda tmp: gym.make(CROSS, xml_file=_xml_with_timestep(tmp, "0")),
        ValueError,
        r"xml_file=.*s\.xml.*timestep=0\.0 s must be in \[0\.0001, 0\.01\]",
    ),
    (
        "timestep-negative",
        lambda tmp: gym.make(CROSS, xml_file=_xml_with_timestep(tmp, "-0.001")),
        ValueError,
        r"timestep=-0\.001 s",
    ),
    (
        "timestep-1e-7",
        lambda tmp: gym.make(CROSS, xml_file=_xml_with_timestep(tmp, "1e-7")),
        ValueError,
        r"timestep=1e-07 s",
    ),
    (
        "frame-skip-huge",
        _make(CROSS, frame_skip=10**6),
        ValueError,
        r"frame_skip=1000000 must be an integer in \[1, 1000\]",
    ),
    (
        "map-samples-huge",
        _make(CROSS, map_samples=10**7),
        ValueError,
        r"map_samples=10000000 must be an integer in \[1, 1000\]",
    ),
    (
        "width-huge",
        _make(CROSS, width=10**6),
        ValueError,
        r"width=1000000 must be an integer in \[1, 8192\]",
    ),
    (
        "reset-noise-huge",
        _make(CROSS, reset_noise_scale=1e300),
        ValueError,
        r"reset_noise_scale=1e\+300 must be <= 0\.5 rad",
    ),
    ("trunk-1000-m-per-s", _trunk_at_1000_m_per_s, RESULT, (True, True, -50.0)),
    # ---- env kwargs: bools are not numbers, strings are not flags, configs are configs
    (
        "controller-str",
        _make(FOOTHOLD, controller="abc"),
        ValueError,
        r"controller='abc' must be a ControllerConfig or None",
    ),
    (
        "controller-dict",
        _make(AMPLITUDE, controller={}),
        ValueError,
        r"controller=\{\} must be a ControllerConfig or None",
    ),
    (
        "step-residual-bool",
        _make(FOOTHOLD, step_residual_scale=True),
        ValueError,
        r"step_residual_scale=True is not a number",
    ),
    (
        "step-residual-str",
        _make(FOOTHOLD, step_residual_scale="a"),
        ValueError,
        r"step_residual_scale='a' is not a number",
    ),
    (
        "step-residual-negative",
        _make(FOOTHOLD, step_residual_scale=-1.0),
        ValueError,
        r"step_residual_scale=-1\.0 must be >= 0",
    ),
    (
        "amplitude-residual-bool",
        _make(AMPLITUDE, amplitude_residual_scale=True),
        ValueError,
        r"amplitude_residual_scale=True is not a number",
    ),
    (
        "amplitude-residual-nan",
        _make(AMPLITUDE, amplitude_residual_scale=math.nan),
        ValueError,
        r"amplitude_residual_scale=nan must be finite",
    ),
    (
        "near-miss-penalty-nan",
        _make(CROSS, near_miss_penalty=math.nan),
        ValueError,
        r"near_miss_penalty=nan must be finite",
    ),
    (
        "near-miss-margin-zero",
        _make(FOOTHOLD, near_miss_margin=0.0),
        ValueError,
        r"near_miss_margin=0\.0 must be > 0",
    ),
    (
        "near-miss-margin-huge",
        _make(AMPLITUDE, near_miss_margin=2.0),
        ValueError,
        r"near_miss_margin=2\.0 must be <= 1\.0 m",
    ),
    (
        "foothold-penalty-negative",
        _make(FOOTHOLD, foothold_penalty=-1.0),
        ValueError,
        r"foothold_penalty=-1\.0 must be >= 0",
    ),
    (
        "foothold-penalty-inf",
        _make(AMPLITUDE, foothold_penalty=math.inf),
        ValueError,
        r"foothold_penalty=inf must be finite",
    ),
    (
        "feedback-obs-str",
        _make(FOOTHOLD, feedback_obs="yes"),
        ValueError,
        r"feedback_obs='yes' must be True or False",
    ),
    (
        "feedback-weight-zero",
        lambda _tmp: FeedbackConfig(foothold_weight=0.0),
        ValueError,
        r"foothold_weight=0\.0 must be a number in \(0, 1\]",
    ),
    (
        "feedback-time-constant-inf",
        lambda _tmp: FeedbackConfig(time_constant=math.inf),
        ValueError,
        r"time_constant=inf must be finite",
    ),
    (
        "record-trajectory-str",
        _make(FOOTHOLD, record_trajectory="no"),
        ValueError,
        r"record_trajectory='no' must be True or False",
    ),
    (
        "record-trajectory-int",
        _make(AMPLITUDE, record_trajectory=1),
        ValueError,
        r"record_trajectory=1 must be True or False",
    ),
    (
        "planner-mode-bool",
        _make(FOOTHOLD, planner_mode=True),
        ValueError,
        r"planner_mode=True must be 'planner' or 'blind'",
    ),
    (
        "follow-robot-str",
        _make(CROSS, perception={"follow_robot": "no"}),
        ValueError,
        r"follow_robot='no' must be True or False",
    ),
    (
        "terminate-str",
        _make(AMPLITUDE, terminate_on_violation="no"),
        ValueError,
        r"terminate_on_violation='no' must be a bool",
    ),
    (
        "weight-bool",
        _make(FOOTHOLD, forward_reward_weight=True),
        ValueError,
        r"forward_reward_weight=True must be a number",
    ),
    (
        "noise-bool",
        _make(CROSS, reset_noise_scale=True),
        ValueError,
        r"reset_noise_scale=True must be a number",
    ),
    (
        "height-bool",
        _make(CROSS, min_trunk_height=True),
        ValueError,
        r"min_trunk_height=True must be a number",
    ),
    (
        "map-length-bool",
        _make(CROSS, map_length=True),
        ValueError,
        r"map_length=True must be a number",
    ),
    (
        "frame-skip-bool",
        _make(AMPLITUDE, frame_skip=True),
        ValueError,
        r"frame_skip=True must be an integer",
    ),
    (
        "camera-name-int",
        _make(CROSS, camera_name=5),
        ValueError,
        r"camera_name=5 must be a camera name or None",
    ),
    (
        "terrain-density-bool",
        _make(CROSS, terrain={"density": True}),
        ValueError,
        r"density=True is not a number",
    ),
    ("terrain-mode-int", _make(CROSS, terrain={"mode": 1}), ValueError, r"mode=1 must be one of"),
    (
        "perception-noise-bool",
        _make(FOOTHOLD, perception={"boundary_noise": True}),
        ValueError,
        r"boundary_noise=True is not a number",
    ),
    ("xml-file-bool", _make(CROSS, xml_file=True), ValueError, r"xml_file=True"),
    # ---- config dataclasses
    (
        "controller-gain-bool",
        lambda _t: dataclasses.replace(HeadingConfig(), heading_gain=True),
        ValueError,
        r"HeadingConfig\.heading_gain=True is not a number",
    ),
    (
        "controller-flag-str",
        lambda _t: SwingConfig(foothold_feedback="no"),
        ValueError,
        r"SwingConfig\.foothold_feedback='no' must be True or False",
    ),
    (
        "controller-int-float",
        lambda _t: ControllerConfig(cpg_substeps=4.0),
        ValueError,
        r"ControllerConfig\.cpg_substeps=4\.0 must be an integer",
    ),
    (
        "controller-literal",
        lambda _t: StanceConfig(stance_mode="fast"),
        ValueError,
        r"StanceConfig\.stance_mode='fast' must be one of",
    ),
    (
        "controller-nested-dict",
        lambda _t: ControllerConfig(planner={}),
        ValueError,
        r"ControllerConfig\.planner=\{\} must be a PlannerConfig",
    ),
    (
        "controller-nested-group-dict",
        lambda _t: ControllerConfig(stance={}),
        ValueError,
        r"ControllerConfig\.stance=\{\} must be a StanceConfig",
    ),
    (
        "planner-level-tolerance-nan",
        lambda _t: PlannerConfig(level_tolerance=math.nan),
        ValueError,
        r"PlannerConfig\.level_tolerance=nan must be finite",
    ),
    (
        "planner-edge-clearance-negative",
        lambda _t: PlannerConfig(edge_clearance=-0.01),
        ValueError,
        r"edge_clearance must be >= 0, got -0\.01",
    ),
    (
        "planner-max-step-bool",
        lambda _t: PlannerConfig(max_step=True),
        ValueError,
        r"PlannerConfig\.max_step=True is not a number",
    ),
    (
        "planner-flag-str",
        lambda _t: PlannerConfig(early_stop="no"),
        ValueError,
        r"PlannerConfig\.early_stop='no' must be True or False",
    ),
    (
        "planner-spread-str",
        lambda _t: PlannerConfig(support_spread="a"),
        ValueError,
        r"PlannerConfig\.support_spread='a' is not a number",
    ),
    (
        "amplitude-bool",
        lambda _t: AmplitudeConfig(leg_length=True),
        ValueError,
        r"AmplitudeConfig\.leg_length=True is not a number",
    ),
    (
        "cpg-bool",
        lambda _t: CPGConfig(alpha=True),
        ValueError,
        r"CPGConfig\.alpha=True is not a number",
    ),
    (
        "sequencer-flag-str",
        lambda _t: SequencerConfig(enabled="yes"),
        ValueError,
        r"SequencerConfig\.enabled='yes' must be True or False",
    ),
    (
        "joints-flag-int",
        lambda _t: JointTargetConfig(level_hips=1),
        ValueError,
        r"JointTargetConfig\.level_hips=1 must be True or False",
    ),
    (
        "control-flag-str",
        lambda _t: ControlConfig(feedforward="no"),
        ValueError,
        r"ControlConfig\.feedforward='no' must be True or False",
    ),
    (
        "reward-weight-bool",
        lambda _t: RewardWeights(forward=True),
        ValueError,
        r"forward=True must be a finite number",
    ),
    (
        "terrain-min-gap-bool",
        lambda _t: TerrainConfig(min_gap=True),
        ValueError,
        r"min_gap=True is not a number",
    ),
    (
        "perception-follow-int",
        lambda _t: PerceptionConfig(follow_robot=1),
        ValueError,
        r"follow_robot=1 must be True or False",
    ),
    # ---- actions
    (
        "action-complex",
        _step(CROSS, np.full(8, 0.1 + 0.5j)),
        ValueError,
        r"action must be real numbers of shape \(8,\), got complex128",
    ),
    (
        "action-complex-list",
        _step(FOOTHOLD, [0.1j, 0.0, 0.0, 0.0]),
        ValueError,
        r"action must be real numbers of shape \(4,\), got complex128",
    ),
    ("action-bool", _step(AMPLITUDE, np.ones(8, dtype=bool)), ValueError, r"got bool values"),
    ("action-str", _step(CROSS, ["a"] * 8), ValueError, r"action must be real numbers.*<U1"),
    # ---- planner and perception arguments
    (
        "inflate-margin-str",
        lambda _t: intervals.inflate([[0.0, 1.0]], margin="a"),
        ValueError,
        r"margin='a' is not a number",
    ),
    (
        "inflate-margin-nan",
        lambda _t: intervals.inflate([[0.0, 1.0]], margin=math.nan),
        ValueError,
        r"margin=nan must be finite",
    ),
    (
        "inflate-margin-bool",
        lambda _t: intervals.inflate([[0.0, 1.0]], margin=True),
        ValueError,
        r"margin=True is not a number",
    ),
    (
        "inflate-margin-negative",
        lambda _t: intervals.inflate([[0.0, 1.0]], margin=-0.1),
        ValueError,
        r"margin=-0\.1 must be >= 0",
    ),
    (
        "fit-length-negative",
        lambda _t: intervals.fit_length([[0.0, 1.0]], -1.0, 0.1),
        ValueError,
        r"length=-1\.0 must be >= 0",
    ),
    (
        "gaps-cap-nan",
        lambda _t: intervals.gaps([[0.0, 1.0]], 2.0, math.nan),
        ValueError,
        r"cap=nan must be finite",
    ),
    (
        "gaps-x-str",
        lambda _t: intervals.gaps([[0.0, 1.0]], "a", 0.5),
        ValueError,
        r"x='a' is not a number",
    ),
    (
        "clip-lo-nan",
        lambda _t: intervals.clip([[0.0, 1.0]], math.nan, 1.0),
        ValueError,
        r"lo=nan must be finite",
    ),
    (
        "shift-offset-str",
        lambda _t: intervals.shift([[0.0, 1.0]], "a"),
        ValueError,
        r"offset='a' is not a number",
    ),
    (
        "intervals-complex",
        lambda _t: intervals.merge([[0.0, 1.0 + 2j]]),
        ValueError,
        r"intervals=.*must hold real numbers, not complex128",
    ),
    (
        "intervals-str",
        lambda _t: intervals.merge([["a", "b"]]),
        ValueError,
        r"intervals=.*must hold real numbers",
    ),
    (
        "plan-progress-str",
        lambda _t: plan_period(["a"] * 4, ORIGINS, FREE),
        ValueError,
        r"progress_prev=.*must hold real numbers",
    ),
    (
        "plan-trunk-floor-nan",
        lambda _t: plan_period(initial_progress(), ORIGINS, FREE, trunk_floor=math.nan),
        ValueError,
        r"trunk_floor=nan must be finite",
    ),
    (
        "plan-cfg-dict",
        lambda _t: plan_period(initial_progress(), ORIGINS, FREE, {}),
        ValueError,
        r"cfg=\{\} must be a PlannerConfig or None",
    ),
    (
        "lags-tolerance-str",
        lambda _t: lags(np.zeros(4), "a"),
        ValueError,
        r"tolerance='a' is not a number",
    ),
    (
        "perception-layout-dict",
        lambda _t: Perception({}),
        ValueError,
        r"layout=\{\} must be a Layout",
    ),
    (
        "perception-config-dict",
        lambda _t: Perception(Layout(8.0, "mark"), {}),
        ValueError,
        r"config=\{\} must be a PerceptionConfig",
    ),
    (
        "perception-track-y",
        lambda _t: Perception(Layout(8.0, "mark"), track_y=(0.3,)),
        ValueError,
        r"track_y=\(0\.3,\) must hold two numbers",
    ),
    (
        "perception-update-str",
        lambda _t: Perception(Layout(8.0, "mark")).update("a"),
        ValueError,
        r"trunk_x='a' is not a number",
    ),
    # ---- feasibility at exactly A_max
    ("feasible-exact-max-step", _exact_max_step_layouts, RESULT, {False}),
    (
        "feasible-max-step-bool",
        lambda _t: is_feasible(Layout(8.0, "mark"), max_step=True),
        ValueError,
        r"max_step=True is not a number",
    ),
    (
        "feasible-margin-str",
        lambda _t: is_feasible(Layout(8.0, "mark", (Obstacle(2.0, 2.1, 0.0, 0.5),)), margin="a"),
        ValueError,
        r"margin='a' is not a number",
    ),
]


@pytest.mark.parametrize(
    ("call", "kind", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_fault_matrix(tmp_path: Path, call: Case, kind: Any, expected: Any) -> None:
    if kind == RESULT:
        assert call(tmp_path) == expected
        return
    with pytest.raises(kind, match=expected) as info:
        call(tmp_path)
    message = str(info.value)
    assert "\n" not in message, message  # one line
    assert len(message) < 400, message


def test_every_case_id_is_unique() -> None:
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids))


def test_layout_file_over_max_layout_bytes_is_refused(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(terrain, "MAX_LAYOUT_BYTES", len(GOOD_TEXT) - 1)
    with pytest.raises(ValueError, match=r"layout\.json' is larger than MAX_LAYOUT_BYTES"):
        load_layout(_file(tmp_path, GOOD_TEXT))
    monkeypatch.setattr(terrain, "MAX_LAYOUT_BYTES", len(GOOD_TEXT))
    assert load_layout(_file(tmp_path, GOOD_TEXT)) == Layout.from_dict(GOOD)


@pytest.mark.parametrize("env_id", IDS)
def test_every_id_accepts_its_defaults_and_numpy_scalars(env_id: str) -> None:
    extra: dict[str, Any] = {}
    if env_id == FOOTHOLD:
        extra = {"step_residual_scale": np.float32(0.05), "record_trajectory": np.bool_(False)}
    elif env_id == AMPLITUDE:
        extra = {"amplitude_residual_scale": np.float64(0.02), "controller": ControllerConfig()}
    env = gym.make(env_id, frame_skip=np.int64(8), forward_reward_weight=np.float32(1.0), **extra)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()


def _kwargs_of(cls: type) -> dict[str, Any]:
    """Keyword arguments and defaults of an env class's ``__init__`` and its bases'."""
    out: dict[str, Any] = {}
    for klass in reversed(cls.__mro__):
        init = klass.__dict__.get("__init__")
        if init is None or klass is object:
            continue
        for name, p in inspect.signature(init).parameters.items():
            if p.default is not inspect.Parameter.empty:
                out[name] = p.default
    return out


def _bad_values(default: Any) -> list[Any]:
    """Values of the wrong kind for an argument whose default is ``default``."""
    if isinstance(default, bool):
        return ["no", 1, None]
    if isinstance(default, int | float):
        return [True, "1", 1 + 0j]
    return []


ENV_CLASSES = {
    CROSS: FrogCrossEnv,
    FOOTHOLD: FrogCrossFootholdEnv,
    AMPLITUDE: FrogCrossAmplitudeEnv,
}
KWARG_CASES = [
    pytest.param(env_id, name, bad, id=f"{env_id.split('/')[1]}-{name}-{bad!r}")
    for env_id, cls in ENV_CLASSES.items()
    for name, default in _kwargs_of(cls).items()
    for bad in _bad_values(default)
]


@pytest.mark.parametrize(("env_id", "name", "bad"), KWARG_CASES)
def test_every_number_and_flag_kwarg_of_every_id_refuses_the_wrong_kind(
    env_id: str, name: str, bad: Any
) -> None:
    with pytest.raises(ValueError, match=rf"{name}={re.escape(repr(bad))}") as info:
        gym.make(env_id, **{name: bad})
    assert "\n" not in str(info.value)


CONFIGS = (
    TerrainConfig,
    PerceptionConfig,
    ControllerConfig,
    GaitPlanConfig,
    HeadingConfig,
    TrunkConfig,
    StanceConfig,
    GroundSeekConfig,
    SwingConfig,
    ActuationConfig,
    PlannerConfig,
    AmplitudeConfig,
    CPGConfig,
    JointTargetConfig,
    ControlConfig,
    SequencerConfig,
    RewardWeights,
    PerturbationConfig,
    FeedbackConfig,
)
FIELD_CASES = [
    pytest.param(cls, f.name, bad, id=f"{cls.__name__}-{f.name}-{bad!r}")
    for cls in CONFIGS
    for f in dataclasses.fields(cls)
    for bad in _bad_values(getattr(cls(), f.name))
]


@pytest.mark.parametrize(("cls", "name", "bad"), FIELD_CASES)
def test_every_number_and_flag_field_of_every_config_refuses_the_wrong_kind(
    cls: type, name: str, bad: Any
) -> None:
    with pytest.raises(ValueError, match=rf"{name}={re.escape(repr(bad))}"):
        cls(**{name: bad})
