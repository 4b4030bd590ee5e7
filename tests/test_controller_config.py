"""``ControllerConfig`` nested by concern, and ``ControllerConfig.paper()`` (issue 24, section 2).

Every group refuses bad values with a one-line ValueError naming the field and the value;
``paper()`` differs from the default in exactly the extension switches that
docs/paper-mapping.md (section 5, "ControllerConfig.paper()") lists; the paper's controller
runs; and each switch is live: turning it off changes the physical trajectory of an
episode in which it acts (no dead branch, no switch without an effect).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import frog_env  # noqa: F401
from baselines.suites import get_suite
from frog_env.checks import show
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

GROUPS: tuple[type, ...] = (
    GaitPlanConfig,
    HeadingConfig,
    TrunkConfig,
    StanceConfig,
    GroundSeekConfig,
    SwingConfig,
    ActuationConfig,
)
"""The nested configs of the controller's extensions."""
PAPER_MAPPING = Path(__file__).resolve().parents[1] / "docs" / "paper-mapping.md"

PAPER_OFF: dict[str, object] = {
    "planner.support_spread": None,
    "planner.edge_clearance": 0.0,
    "planner.early_stop": False,
    "planner.split_long_posture": False,
    "planner.squeeze_margin": None,
    "joints.stance_profile": "cosine",
    "joints.level_hips": False,
    "joints.swing_reach": 1.0,
    "walk_gait": "walk",
    "sequencer.enabled": False,
    "gait_plan.trot_stagger": False,
    "gait_plan.progress_tolerance": 0.0,
    "gait_plan.follow_trunk": 0.0,
    "gait_plan.pre_walk_step_scale": 1.0,
    "heading.heading_gain": 0.0,
    "heading.trot_heading_gain": 0.0,
    "trunk.max_trunk_accel": 0.0,
    "stance.stance_mode": "planned",
    "stance.stop_anchor_lag": 0.06,
    "stance.hold_landing": False,
    "stance.hold_landing_trot": False,
    "stance.stance_brake": 0.0,
    "stance.zone_clamp": 0.0,
    "seek.ground_seek": False,
    "swing.foothold_feedback": False,
    "swing.stop_clear_of_zones": False,
    "actuation.start_ramp": 0.0,
    "actuation.quiet_gated_lift_off": False,
}
"""Where ``paper()`` differs from ``ControllerConfig()``, and its value there."""


def leaves(obj: object, prefix: str = "") -> dict[str, object]:
    """Every non-dataclass field of the dataclass ``obj``, by its dotted path."""
    out: dict[str, object] = {}
    for f in dataclasses.fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out.update(leaves(value, f"{prefix}{f.name}."))
        else:
            out[prefix + f.name] = value
    return out


def with_path(cfg: Any, path: str, value: object) -> Any:
    """``cfg`` with the field at dotted ``path`` replaced by ``value``."""
    head, _, rest = path.partition(".")
    new = with_path(getattr(cfg, head), rest, value) if rest else value
    return dataclasses.replace(cfg, **{head: new})


# ---- validation ---------------------------------------------------------------------------
BAD_VALUES = [
    (HeadingConfig, "heading_gain", -1.0, "must be >= 0"),
    (HeadingConfig, "trot_max_heading_step", math.nan, "must be finite"),
    (HeadingConfig, "lateral_gain", True, "is not a number"),
    (TrunkConfig, "velocity_time_constant", -0.4, "must be >= 0"),
    (TrunkConfig, "max_trunk_accel", math.inf, "must be finite"),
    (StanceConfig, "anchor_lag", -0.06, "must be >= 0"),
    (StanceConfig, "stance_mode", "velocity", "must be one of ('planned', 'walk_velocity')"),
    (StanceConfig, "hold_landing", 1, "must be True or False"),
    (GroundSeekConfig, "max_extension", -0.04, "must be >= 0"),
    (GroundSeekConfig, "ground_seek", "yes", "must be True or False"),
    (SwingConfig, "max_foothold_correction", -0.05, "must be >= 0"),
    (SwingConfig, "stop_clear_of_zones", None, "must be True or False"),
    (GaitPlanConfig, "pre_walk_step_scale", 0.0, "must be in (0, 1]"),
    (GaitPlanConfig, "pre_walk_step_scale", 1.5, "must be in (0, 1]"),
    (GaitPlanConfig, "follow_trunk", True, "is not a number"),
    (GaitPlanConfig, "progress_tolerance", -0.12, "must be >= 0"),
    (ActuationConfig, "start_ramp", -0.15, "must be >= 0"),
    (ActuationConfig, "quiet_gated_lift_off", "no", "must be True or False"),
    (ControllerConfig, "cpg_substeps", 0, "must be >= 1"),
    (ControllerConfig, "cpg_substeps", 4.0, "must be an integer"),
    (ControllerConfig, "stance", {}, "must be a StanceConfig"),
    (ControllerConfig, "heading", StanceConfig(), "must be a HeadingConfig"),
]


@pytest.mark.parametrize(
    ("cls", "name", "bad", "why"),
    BAD_VALUES,
    ids=[f"{c.__name__}-{n}-{b!r}" for c, n, b, _ in BAD_VALUES],
)
def test_a_bad_value_is_refused_in_one_line_naming_field_and_value(
    cls: type, name: str, bad: object, why: str
) -> None:
    with pytest.raises(ValueError) as info:
        cls(**{name: bad})
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{cls.__name__}.{name}={show(bad)} "), message
    assert message.endswith(why), message


FLOAT_FIELDS = [
    (cls, f.name) for cls in GROUPS for f in dataclasses.fields(cls) if f.type == "float"
]


@pytest.mark.parametrize(
    ("cls", "name"), FLOAT_FIELDS, ids=[f"{c.__name__}-{n}" for c, n in FLOAT_FIELDS]
)
def test_every_length_gain_and_rate_of_the_groups_refuses_a_negative(cls: type, name: str) -> None:
    """All of them are distances, times, rates, gains or fractions: none may be < 0."""
    with pytest.raises(ValueError, match=rf"^{cls.__name__}\.{name}=-1\.0 must be"):
        cls(**{name: -1.0})


def test_the_defaults_are_valid_and_the_groups_nest() -> None:
    cfg = ControllerConfig()
    for cls in GROUPS:
        (f,) = (f for f in dataclasses.fields(cfg) if f.type == cls.__name__)
        assert getattr(cfg, f.name) == cls()
        assert getattr(ControllerConfig.paper(), f.name) == cls.paper()  # type: ignore[attr-defined]


# ---- paper() ------------------------------------------------------------------------------
def test_paper_differs_from_the_default_in_exactly_the_documented_switches() -> None:
    default, paper = leaves(ControllerConfig()), leaves(ControllerConfig.paper())
    assert default.keys() == paper.keys()
    changed = {k: v for k, v in paper.items() if v != default[k]}
    assert changed == PAPER_OFF
    doc = ControllerConfig.paper.__doc__ or ""
    mapping = PAPER_MAPPING.read_text()
    for path in PAPER_OFF:
        assert path.rsplit(".", 1)[-1] in doc, f"{path} is not in paper()'s docstring"
        assert f"`{path}`" in mapping, f"{path} is not in docs/paper-mapping.md"


def test_paper_is_the_default_with_each_group_off() -> None:
    """Turning each switch of ``PAPER_OFF`` off, one after another, gives ``paper()``."""
    cfg = ControllerConfig()
    for path, value in PAPER_OFF.items():
        cfg = with_path(cfg, path, value)
    assert cfg == ControllerConfig.paper()


def test_an_episode_of_the_paper_controller_runs() -> None:
    """300 control steps (6 s) of sparse test layout 0: trots, then walks with the paper's
    diagonal rhythm and the planned eq. 6 stance, without falling."""
    suite = get_suite("sparse")
    cfg = ControllerConfig.paper()
    env = gym.make("frog_env/FrogCrossAmplitude-v0", controller=cfg, **suite.env_kwargs)
    env.reset(seed=suite.episode_seed(0), options={"layout": suite.layout(0)})
    u = env.unwrapped
    ctl = u.controller
    assert ctl.cfg == cfg
    rhythms: set[str] = set()
    for _ in range(300):
        _, _, terminated, truncated, _ = env.step(np.zeros(8, np.float32))
        assert not (terminated or truncated)
        rhythms.add(ctl.cpg.gait)
        assert not ctl.stance.velocity.any() and not ctl.stance.extension.any()
        assert not ctl.gates.deferred.any()
    assert rhythms == {"trot", "walk"}
    assert {p.gait for p in ctl.periods} == {"trot", "walk"}
    assert u.data.qpos[0] > 0.8
    env.close()


# ---- every switch is live -----------------------------------------------------------------
EPISODES: dict[str, tuple[str, int, float]] = {
    "dense-0": ("dense", 0, 13.0),
    "dense-2": ("dense", 2, 14.6),
    "dense-5": ("dense", 5, 17.6),
    "ditch-0": ("ditch", 0, 13.6),
    "impassable-10": ("impassable", 10, 10.1),
    "impassable-175": ("impassable", 175, 12.6),
}
"""Test episodes (suite, layout, simulated seconds) in which the switches act: dense
layout 0 for most; the others where one acts only later or only in a stop."""
WHERE = {
    "planner.split_long_posture": "dense-2",
    "stance.stance_brake": "dense-5",
    "stance.zone_clamp": "ditch-0",
    "planner.early_stop": "impassable-10",
    "swing.stop_clear_of_zones": "impassable-10",
    "stance.stop_anchor_lag": "impassable-175",
}
"""The episode of each switch that does not act in dense layout 0 in time."""
NOT_TRAJECTORY = {"planner.squeeze_margin": "tests/test_planner.py (test_squeeze_*)"}
"""Settings of ``paper()`` that act in none of ``EPISODES``; their own tests are named."""
SWITCHES = [path for path in PAPER_OFF if path not in NOT_TRAJECTORY]


@functools.cache
def default_qpos(episode: str) -> tuple[np.ndarray, ...]:
    """``qpos`` after each control step of ``episode`` under the default config."""
    return tuple(episode_qpos(ControllerConfig(), episode))


def episode_qpos(
    cfg: ControllerConfig, episode: str, reference: tuple[np.ndarray, ...] | None = None
) -> list[np.ndarray]:
    """``qpos`` after each control step of ``FrogCrossAmplitude-v0`` (zero action) on
    ``episode``; with ``reference``, only up to the first step that differs from it."""
    name, index, horizon = EPISODES[episode]
    suite = get_suite(name)
    env = gym.make("frog_env/FrogCrossAmplitude-v0", controller=cfg, **suite.env_kwargs)
    env.reset(seed=suite.episode_seed(index), options={"layout": suite.layout(index)})
    u = env.unwrapped
    out: list[np.ndarray] = []
    while u.data.time < horizon:
        _, _, terminated, truncated, _ = env.step(np.zeros(8, np.float32))
        out.append(u.data.qpos.copy())
        if reference is not None and (
            len(out) > len(reference) or not np.array_equal(out[-1], reference[len(out) - 1])
        ):
            break
        if terminated or truncated:
            break
    env.close()
    return out


@pytest.mark.parametrize("path", SWITCHES)
def test_switching_an_extension_off_changes_the_trajectory(path: str) -> None:
    """The switch's off branch runs and moves the robot differently (no dead branch)."""
    episode = WHERE.get(path, "dense-0")
    reference = default_qpos(episode)
    run = episode_qpos(with_path(ControllerConfig(), path, PAPER_OFF[path]), episode, reference)
    n = len(run)
    assert n <= len(reference)
    assert not np.array_equal(run[-1], reference[n - 1]), (
        f"{path}={PAPER_OFF[path]!r} changes nothing in {episode}"
    )


def test_every_boolean_switch_has_a_trajectory_test() -> None:
    """Every bool (and choice) field of the groups is switched off by ``paper()`` and so
    tested above; the numeric ones left to other tests are named."""
    for cls in GROUPS:
        for f in dataclasses.fields(cls):
            if f.type == "bool" or f.type.startswith("Literal"):
                prefix = next(
                    g.name for g in dataclasses.fields(ControllerConfig) if g.type == cls.__name__
                )
                assert f"{prefix}.{f.name}" in SWITCHES
    assert set(NOT_TRAJECTORY) <= set(PAPER_OFF)
    assert all(re.match(r"tests/test_\w+\.py", where) for where in NOT_TRAJECTORY.values())
