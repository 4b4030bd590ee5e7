"""The scripted controller: joint-target mapping, planning from reality, short physics runs."""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Generator
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import frog_env  # noqa: F401
from baselines.suites import get_suite
from frog_env import constants as C
from frog_env import intervals, robot
from frog_env.amplitude import AmplitudeConfig, Amplitudes
from frog_env.controller import HOLD_PHASE_MARGIN, ControllerConfig, HeadingConfig, StanceConfig
from frog_env.controller.actuation import Actuation
from frog_env.controller.map_view import MapView, keep_out_edges
from frog_env.controller.oscillator import GaitCPG
from frog_env.controller.sensors import Sensors
from frog_env.controller.stance import StanceSweep
from frog_env.controller.swing import SwingRetarget
from frog_env.joint_targets import JointTargetConfig, joint_targets, leg_angles
from frog_env.lockstep import run_alone
from frog_env.perception import ForbiddenMap
from frog_env.terrain import Layout, Obstacle

DT = 0.02
"""Control step (s) of the stage objects built in these tests."""


def test_knee_flexes_only_in_swing_and_hip_keeps_the_leg_angle() -> None:
    cfg = JointTargetConfig(level_hips=False)
    amps = Amplitudes(np.full(4, 0.1), np.full(4, 0.1))
    stance = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, 1.0]])
    swing = np.array([[0.0, -1.0]] * 4)
    q_st = joint_targets(stance, amps, AmplitudeConfig(), cfg)
    q_sw = joint_targets(swing, amps, AmplitudeConfig(), cfg)
    assert np.allclose(q_st[1::2], cfg.knee_stance)
    assert np.allclose(q_sw[1::2], cfg.knee_stance + cfg.knee_lift)
    assert np.allclose(q_st[0::2] - q_st[1::2] / 2, leg_angles(q_st))
    assert leg_angles(q_st)[0] == pytest.approx(0.1, abs=1e-6)  # x = +1: forward amplitude


def run(env_id: str, layout: Layout, max_steps: int, **kwargs: object) -> tuple:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0, options={"layout": layout})
    info: dict = {}
    terminated = truncated = False
    for _ in range(max_steps):
        _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
        if terminated or truncated:
            break
    return env.unwrapped, info, terminated


def test_flat_ground_trots_after_the_first_period_and_lands_on_its_footholds() -> None:
    u, info, _ = run("frog_env/FrogCrossFoothold-v0", Layout(3.0, "mark", ()), 40)
    gaits = [p.gait for p in u.controller.periods]
    assert set(gaits[1:]) == {"trot"}
    assert info["goal_reached"] and not info["fell"]
    err = np.abs([f.error for f in u.controller.footholds[4:]])
    assert err.mean() < 0.03


def test_plans_start_from_realised_footholds() -> None:
    """k-1_L_i is where the feet are (within the progress tolerance), not the plan."""
    u, _, _ = run("frog_env/FrogCrossFoothold-v0", Layout(3.0, "mark", ()), 5)
    ctl = u.controller
    feet = u.data.site_xpos[u.sim.ids.foot_sites][:, 0]
    progress = ctl.planner.realised_progress(feet, ctl.swing.targets, ctl.cpg.in_swing())
    on_ground = ctl.cpg.in_stance()
    where = ctl.planner.origins + progress
    tolerance = ctl.cfg.gait_plan.progress_tolerance
    assert np.all(np.abs(where[on_ground] - feet[on_ground]) <= tolerance + 1e-9)


def test_impassable_strip_makes_the_robot_stop_before_it() -> None:
    layout = Layout(6.0, "mark", (Obstacle(2.0, 2.7, -0.8, 0.8),))
    u, info, terminated = run("frog_env/FrogCrossFoothold-v0", layout, 80)
    assert terminated and info["stopped"], info
    assert u.violations == 0 and not info["fell"]
    feet = u.data.site_xpos[u.sim.ids.foot_sites][:, 0]
    assert np.all(feet < 2.0)


def test_after_a_stop_the_legs_hold_where_they_stand() -> None:
    """The halt holds each leg at the angle commanded just before it, not vertical: a foot
    left behind its hip is not dragged forward (towards the strip) when it unloads."""
    layout = Layout(6.0, "mark", (Obstacle(2.0, 2.7, -0.8, 0.8),))
    env = gym.make("frog_env/FrogCrossFoothold-v0")
    env.reset(seed=0, options={"layout": layout})
    ctl = env.unwrapped.controller
    finish_steps = ctl.finish_steps  # what the env's control step runs
    before_halt: list[np.ndarray] = []

    def spy(data: mujoco.MjData) -> Generator[Any, Any, np.ndarray]:
        q = ctl.last_q_des.copy()
        out = yield from finish_steps(data)
        if ctl.halted and not before_halt:
            before_halt.append(leg_angles(q))
        return out

    ctl.finish_steps = spy  # type: ignore[method-assign]
    terminated = False
    for _ in range(80):
        _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
        if terminated:
            break
    assert terminated and info["stopped"], info
    assert before_halt, "the robot never halted"
    assert np.allclose(ctl.hold_angle, before_halt[0])
    assert np.allclose(leg_angles(ctl.last_q_des), ctl.hold_angle)
    assert np.max(np.abs(ctl.hold_angle)) > 0.01  # not the vertical pose (0.03 rad here)


def test_baseline_crosses_a_simple_layout() -> None:
    layout = Layout(4.0, "mark", (Obstacle(1.9, 2.05, 0.1, 0.5),))
    u, info, _ = run("frog_env/FrogCrossFoothold-v0", layout, 80)
    assert info["goal_reached"], info
    assert u.violations == 0 and not info["fell"]
    assert "walk" in [p.gait for p in u.controller.periods]
    walks, velocity = _walk_periods_in_velocity_stance(layout, ControllerConfig())
    assert walks == velocity > 0  # the default stance mode: the velocity stance in walks


def test_blind_mode_never_walks() -> None:
    u, _, _ = run(
        "frog_env/FrogCrossFoothold-v0", Layout(2.5, "mark", ()), 20, planner_mode="blind"
    )
    assert {p.gait for p in u.controller.periods} == {"trot"}
    with pytest.raises(ValueError, match="planner_mode"):
        gym.make("frog_env/FrogCrossFoothold-v0", planner_mode="nope")


def test_blind_mode_does_not_read_the_map() -> None:
    """The blind entry's trajectory is the same with and without zones on its tracks (no
    map-reading extension, e.g. ``hold_landing_trot``, acts in it)."""
    zones = Layout(3.0, "mark", (Obstacle(0.9, 1.1, -0.8, 0.8), Obstacle(1.5, 1.7, -0.8, 0.8)))
    runs = [
        run(
            "frog_env/FrogCrossFoothold-v0",
            layout,
            8,
            planner_mode="blind",
            terminate_on_violation=False,
        )[0]
        for layout in (zones, Layout(3.0, "mark", ()))
    ]
    assert runs[0].violations > 0
    assert np.array_equal(runs[0].data.qpos, runs[1].data.qpos)


def test_controller_config_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="heading_gain"):
        HeadingConfig(heading_gain=float("nan"))
    with pytest.raises(ValueError, match=r"stop_anchor_lag=-0\.1"):
        StanceConfig(stop_anchor_lag=-0.1)
    with pytest.raises(ValueError, match="mode"):
        ControllerConfig(mode="teleport")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"stance_mode='velocity' must be one of"):
        StanceConfig(stance_mode="velocity")  # type: ignore[arg-type]


def test_the_stance_mode_picks_the_velocity_stance_in_walk_periods_only() -> None:
    """ "walk_velocity" (default): the velocity stance in walk periods, the planned one in
    trot periods; "planned" (the paper): the planned one everywhere."""
    default, paper = StanceConfig(), StanceConfig(stance_mode="planned")
    assert default.velocity_stance(True) and not default.velocity_stance(False)
    assert not paper.velocity_stance(True) and not paper.velocity_stance(False)


def test_a_planned_stance_walk_takes_no_velocity_stance() -> None:
    """The paper's planned stance (``stance_mode="planned"``) in the walk periods too: no
    leg takes the velocity stance in them on this layout (no zone near an airborne foot);
    with the default every walk period has one (``test_baseline_crosses_a_simple_layout``)."""
    layout = Layout(4.0, "mark", (Obstacle(1.9, 2.05, 0.1, 0.5),))
    cfg = ControllerConfig(stance=StanceConfig(stance_mode="planned"))
    walks, velocity = _walk_periods_in_velocity_stance(layout, cfg)
    assert walks > 0 and velocity == 0


def _walk_periods_in_velocity_stance(layout: Layout, cfg: ControllerConfig) -> tuple[int, int]:
    """(env steps in a walk period, those with a leg in the velocity stance) of an episode
    of ``FrogCrossFoothold-v0`` (at most 80 periods)."""
    env = gym.make("frog_env/FrogCrossFoothold-v0", controller=cfg)
    env.reset(seed=0, options={"layout": layout})
    ctl = env.unwrapped.controller
    walks = velocity = 0
    for _ in range(80):
        _, _, terminated, truncated, _ = env.step(np.zeros(4, np.float32))
        if ctl.walk_period:
            walks += 1
            velocity += bool(ctl.stance.velocity.any())
        if terminated or truncated:
            break
    env.close()
    return walks, velocity


def test_legs_in_stance_share_the_trunk_weight() -> None:
    """The stance sub-model's knee torques carry the trunk: they grow with the load share."""
    u, _, _ = run("frog_env/FrogCrossFoothold-v0", Layout(2.0, "mark", ()), 2)
    ctl = u.controller
    stance = np.ones(C.N_LEGS, dtype=bool)
    tau4 = ctl.id_model.torques(u.data, np.zeros(8), stance)
    two = np.array([True, False, False, True])
    tau2 = ctl.id_model.torques(u.data, np.zeros(8), two)
    assert abs(tau2[1]) > 1.5 * abs(tau4[1])


def test_a_swing_caught_by_a_stop_lands_behind_the_strip_not_under_its_hip() -> None:
    """A stop retargets a swing under its hip; if that ground is forbidden the foot goes to
    ``edge_clearance`` behind the (inflated) strip instead."""
    cfg = ControllerConfig()
    swing, view = _swing_lifted_off_at(0.4, cfg, np.array([[1.0, 2.0]]))  # behind the strip
    planner = cfg.planner
    assert swing.stop_foothold(0, 0.5, view) == 0.5  # free ground: under the hip
    edge = 1.0 - planner.margin - planner.edge_clearance
    assert swing.stop_foothold(0, 1.5, view) == pytest.approx(edge)
    assert swing.stop_foothold(0, 1.0 - planner.margin / 2, view) == pytest.approx(edge)
    assert swing.stop_foothold(0, 1.5, None) == 1.5  # no map yet: under the hip


def _swing_lifted_off_at(
    x: float, cfg: ControllerConfig, track: np.ndarray
) -> tuple[SwingRetarget, MapView]:
    """A swing stage whose LF lifted off at world ``x``, and a view of ``track`` on both
    tracks."""
    swing = SwingRetarget(cfg, DT)
    feet = np.array(C.HIP_X, dtype=np.float64)
    feet[0] = x
    swing.lift_off(np.array([True, False, False, False]), feet, stopping=True)
    assert swing.lift_off_x[0] == x and swing.stop_swings[0]
    return swing, MapView(ForbiddenMap((track, track)), cfg.planner, cfg.stance.zone_clamp)


def test_a_stop_swing_never_carries_a_foot_back_across_a_zone() -> None:
    """A foot that lifted off beyond a zone (it had strided over it) steps in place when the
    stop would set it down under a hip still behind (or inside) that zone; without a zone in
    between it goes under its hip as before."""
    swing, view = _swing_lifted_off_at(1.5, ControllerConfig(), np.array([[1.0, 1.2]]))
    assert swing.stop_foothold(0, 0.9, view) == 1.5  # hip behind the zone: in place
    assert swing.stop_foothold(0, 1.1, view) == 1.5  # hip inside the zone: in place
    assert swing.stop_foothold(0, 1.4, view) == 1.4  # nothing in between: under the hip
    assert swing.stop_foothold(0, 1.7, view) == 1.7  # ahead of the foot: under the hip
    assert view.crosses_back(0, 0.9, 1.5) and not view.crosses_back(0, 1.4, 1.5)


@pytest.mark.parametrize("hold", [True, False])
def test_a_stance_foot_that_has_not_touched_yet_holds_its_world_x(hold: bool) -> None:
    """``hold_landing``: before its first contact a stance foot keeps the world x where its
    swing ended while the trunk moves on (without it, it keeps its angle and moves along)."""
    env = gym.make(
        "frog_env/FrogCrossFoothold-v0",
        controller=ControllerConfig(stance=StanceConfig(hold_landing=hold)),
    )
    env.reset(seed=0, options={"layout": Layout(3.0, "mark", ())})
    u = env.unwrapped
    ctl, data = u.controller, u.data
    L = ctl.cfg.amplitude.leg_length
    data.qpos[2] += 0.10  # every foot in the air
    mujoco.mj_forward(u.model, data)
    cpg = GaitCPG(ctl.cfg.trot)
    cpg.state[:, 1] = np.abs(cpg.state[:, 1]) + 0.1  # all in stance
    stance = StanceSweep(ctl.cfg, DT)
    stance.follow_from(np.ones(C.N_LEGS, dtype=bool), np.zeros(C.N_LEGS))  # never touched
    no_steer = np.zeros(C.N_LEGS)
    before = Sensors.read(data, u.sim.ids)
    assert not before.loaded.any()
    stance.sweep(cpg, before, None, no_steer, 0.0, stopping=False)
    world = before.hips_x + L * np.sin(stance.angle)
    angle0 = stance.angle.copy()
    data.qpos[0] += 0.05  # the trunk moves on
    mujoco.mj_forward(u.model, data)
    after = Sensors.read(data, u.sim.ids)
    stance.sweep(cpg, after, None, no_steer, 0.0, stopping=False)
    if hold:
        assert np.allclose(after.hips_x + L * np.sin(stance.angle), world, atol=1e-9)
    else:
        assert np.array_equal(stance.angle, angle0)
    env.close()


_coords = st.floats(-1.0, 3.0, allow_nan=False).map(lambda v: round(v, 2))


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(_coords, _coords), max_size=4),
    st.lists(st.tuples(_coords, _coords), max_size=4),
    st.lists(_coords, min_size=4, max_size=4),
    st.lists(_coords, min_size=4, max_size=4),
)
def test_keep_out_edges_are_the_interval_rule_leg_by_leg(
    front: list[tuple[float, float]],
    hind: list[tuple[float, float]],
    anchors: list[float],
    commands: list[float],
) -> None:
    """The vectorised zone clamp (all legs, NaN-padded tracks) against the rule stated leg
    by leg with ``intervals.covering``: the interval whose open interior holds the command,
    its edge on the anchor's side, none if the anchor lies strictly inside it. Rounded
    coordinates put commands and anchors exactly on edges often."""

    def track(pairs: list[tuple[float, float]]) -> np.ndarray:
        arr = np.sort(np.array(pairs).reshape(-1, 2), axis=1)
        return intervals.merge(arr[arr[:, 0] < arr[:, 1]])

    tracks = (track(front), track(hind))
    view = MapView(ForbiddenMap(tracks), ControllerConfig().planner, 0.0)
    anchor, command = np.array(anchors), np.array(commands)
    got = view.keep_out(anchor, command)
    for leg in range(C.N_LEGS):
        track = view.clamped[C.LEG_TRACK[leg]]
        k = intervals.covering(track, command[leg])
        want = None
        if k >= 0:
            lo, hi = track[k]
            want = lo if anchor[leg] <= lo else hi if anchor[leg] >= hi else None
        assert np.isnan(got[leg]) if want is None else got[leg] == want, (leg, got, want)
    batch = keep_out_edges(
        np.stack([view.clamped_legs] * 2), np.stack([anchor] * 2), np.stack([command] * 2)
    )
    assert np.array_equal(batch[1], got, equal_nan=True)


def test_two_legs_crossing_lift_off_in_one_step_do_not_both_lift_off() -> None:
    """The walk gates let one leg go at a time: if LF (last in turn) and RF (the next
    period's first) cross lift-off in the same control step, RF waits for LF's swing."""
    u, _, _ = run("frog_env/FrogCrossFoothold-v0", Layout(3.0, "mark", ()), 2)
    ctl, data = u.controller, u.data
    LF, RF = C.LEG_INDEX["LF"], C.LEG_INDEX["RF"]
    gates, cpg = ctl.gates, ctl.cpg
    cpg.set_gait(ctl.cfg.walk_gait)
    gates.order = (RF, C.LEG_INDEX["RH"], C.LEG_INDEX["LH"], LF)
    gates.swung[:] = True
    gates.swung[LF] = False  # LF's turn; RF's lift-off would start the next period
    gates.rf_pending = False
    assert gates.next_in_turn() == LF
    sensors = Sensors.read(data, u.sim.ids)
    footholds = sensors.feet_x.copy()
    crossing = np.zeros(C.N_LEGS, dtype=bool)
    crossing[[LF, RF]] = True
    state = cpg.state.copy()
    state[:, 1] = np.where(crossing, -0.01, np.abs(state[:, 1]) + 0.1)
    cpg.state = state
    defer = gates.gate(cpg, crossing, sensors, footholds, ctl.trunk.v_cmd)
    released = crossing & ~defer
    assert released[LF] and not released[RF]
    assert gates.swung[LF] and gates.last_swung == LF
    cpg.hold_before_lift_off(defer, HOLD_PHASE_MARGIN)
    assert cpg.state[RF, 1] >= 0.0  # held in stance, just before lift-off
    assert cpg.phases()[RF] == pytest.approx(np.pi - HOLD_PHASE_MARGIN)


def _trot_on_free_ground(
    cfg: ControllerConfig, seconds: float, *, y0: float = 0.0, yaw_deg: float = 0.0
) -> tuple[list[str], float, float]:
    """Run the controller on free ground for ``seconds`` from a start ``y0`` (m) off the
    centre line and ``yaw_deg`` off its heading: (period gaits, ground y (m), yaw (deg))."""
    from frog_env.controller import ScriptedController
    from frog_env.perception import Perception, PerceptionConfig
    from frog_env.sim import FrogSim

    layout = Layout(8.0, "mark", ())
    sim = FrogSim()
    sim.load(layout)
    rng = np.random.default_rng(0)
    sim.reset(rng, 0.0)
    half = np.radians(yaw_deg) / 2
    sim.data.qpos[1] += y0
    sim.data.qpos[3:7] = [np.cos(half), 0.0, 0.0, np.sin(half)]
    mujoco.mj_forward(sim.model, sim.data)
    perception = Perception(layout, PerceptionConfig(), rng)
    perception.update(0.0, y0, ground_y=y0)
    ctl = ScriptedController(sim.model, sim.ids, sim.dt, cfg)
    ctl.reset(sim.data)
    while sim.data.time < seconds:
        sim.step(ctl.command(sim.data, perception.map))
    yaw, _, _ = robot.yaw_pitch_roll(sim.data.qpos[3:7])
    gaits = [p.gait for p in ctl.periods]
    return gaits, robot.ground_y(sim.data.qpos), float(np.degrees(yaw))


@pytest.mark.parametrize("y0", [0.15, -0.15])
def test_a_trot_off_its_line_steers_back_within_a_few_metres(y0: float) -> None:
    """``trot_heading_gain``: 15 cm off the centre line, the trot is back within 3 cm after
    12 s (about 3 m) with its yaw under 5 deg; at the walk's gains it is still 5 cm off
    (measured 6.7 cm)."""
    gaits, y, yaw = _trot_on_free_ground(ControllerConfig(), 12.0, y0=y0)
    assert set(gaits) == {"trot"}
    assert abs(y) < 0.03 and abs(yaw) < 5.0
    if y0 > 0:
        weak = ControllerConfig(
            heading=HeadingConfig(trot_heading_gain=1.0, trot_max_heading_step=0.04)
        )
        gaits, y, _ = _trot_on_free_ground(weak, 12.0, y0=y0)
        assert set(gaits) == {"trot"}
        assert y > 0.05


@pytest.mark.parametrize("yaw_deg", [10.0, -10.0])
def test_the_heading_correction_turns_a_yawed_trot_back(yaw_deg: float) -> None:
    """A pitch-only robot yaws only by slipping; the side-to-side stance-sweep difference
    (``heading_gain``) must act in trot periods too. Without it a trot started 10 deg off
    keeps exactly that yaw (measured: 10.0 deg after 20 periods)."""
    gaits, _, yaw = _trot_on_free_ground(ControllerConfig(), 16.0, yaw_deg=yaw_deg)
    assert set(gaits[1:]) == {"trot"}
    assert abs(yaw) < 0.8 * abs(yaw_deg)


def test_an_anchored_foot_is_not_commanded_into_a_zone() -> None:
    """``zone_clamp``: a held foot whose command (hip + offset) lies in an inflated zone is
    put at the zone's edge on its anchor's side; free commands and feet anchored inside a
    zone are unchanged."""
    cfg = ControllerConfig()
    track = np.array([[1.0, 1.5]])
    view = MapView(ForbiddenMap((track, track)), cfg.planner, cfg.stance.zone_clamp)
    stance = StanceSweep(cfg, DT)
    hips = np.array([0.9, 0.9, 0.2, 0.2])
    stance.anchor = np.array([0.95, 0.95, 1.2, 0.1])
    offset = np.array([0.12, 0.05, 0.05, 0.0])  # LF's command 1.02 is in [0.98, 1.52]
    held = np.array([True, True, True, False])
    out = stance.keep_out_of_zones(held, offset, hips, view)
    lo = 1.0 - cfg.stance.zone_clamp
    assert out[0] == pytest.approx(lo - 0.9)
    assert out[1] == offset[1]  # 0.95 is free
    assert out[2] == offset[2]  # anchored inside: left alone
    assert out[3] == offset[3]  # not held
    assert stance.keep_out_of_zones(held, offset, hips, None) is offset  # no map yet
    hips[0] = 1.6
    stance.anchor[0] = 1.6
    out = stance.keep_out_of_zones(held, np.array([-0.1, 0, 0, 0]), hips, view)
    assert out[0] == pytest.approx(1.5 + cfg.stance.zone_clamp - 1.6)
    with pytest.raises(ValueError, match="zone_clamp"):
        StanceConfig(zone_clamp=-0.01)


def impassable_episode(index: int) -> gym.Env:
    """``FrogCrossFoothold-v0`` reset on test layout ``index`` of the impassable suite."""
    suite = get_suite("impassable")
    env = gym.make("frog_env/FrogCrossFoothold-v0", **suite.env_kwargs)
    layout = suite.layout(index, "test")
    env.reset(seed=suite.episode_seed(index, "test"), options={"layout": layout})
    return env


def run_to_end(env: gym.Env, max_steps: int = 40) -> dict:
    """Zero actions until the episode ends (or ``max_steps`` periods); the last info."""
    info: dict = {}
    for _ in range(max_steps):
        _, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        if terminated or truncated:
            break
    return info


def test_a_stop_after_a_walk_lifts_one_leg_at_a_time_and_comes_to_rest() -> None:
    """Impassable test layout 179: the stop plan comes after a walk. Without the stop gate
    all four legs the walk's sequencer had held at lift-off went at once (the trunk dropped
    13 cm and the robot fell); with it at most one foot is in the air while stopping, and
    the robot comes to rest before the strip."""
    env = impassable_episode(179)
    ctl = env.unwrapped.controller
    in_air: list[int] = []
    finish_steps = ctl.finish_steps  # what the env's control step runs

    def logged(data: mujoco.MjData) -> Generator[Any, Any, np.ndarray]:
        out = yield from finish_steps(data)
        if ctl.stopping and not ctl.halted and ctl.cpg.gait != "trot":
            in_air.append(int(np.sum(ctl.cpg.state[:, 1] < 0.0)))
        return out

    ctl.finish_steps = logged
    info = run_to_end(env)
    assert in_air and max(in_air) == 1
    assert info["stopped"] and not info["fell"] and env.unwrapped.violations == 0


def test_a_foot_past_a_mark_stays_planted_in_a_stop(monkeypatch: pytest.MonkeyPatch) -> None:
    """Impassable test layout 10: RF strides over a small mark just before the stop plan.
    Its stop swing would carry it back across the mark (under its hip, or behind the mark):
    it stays planted instead, and no foot lands in a zone."""
    env = impassable_episode(10)
    ctl = env.unwrapped.controller
    planted: set[int] = set()
    crosses_back = MapView.crosses_back

    def logged(view: MapView, leg: int, target: float, foot: float) -> bool:
        out = crosses_back(view, leg, target, foot)
        if out and ctl.stopping:
            planted.add(leg)
        return out

    monkeypatch.setattr(MapView, "crosses_back", logged)
    info = run_to_end(env)
    assert C.LEG_INDEX["RF"] in planted
    assert info["stopped"] and not info["fell"] and env.unwrapped.violations == 0


def test_a_trot_foot_whose_swing_ends_in_the_air_lands_where_the_swing_ended() -> None:
    """``hold_landing_trot``, dense train layout 2: the trot period before a walk plans LH at
    1.527 m, before a zone that starts at 1.662 m. LH's swing ends above the ground short of
    the zone. Holding its world x it lands there, short of the zone. With the foot contact
    of before session 14 (MuJoCo's default damping ratio 1), keeping its leg angle (the
    paper's planned stance, ``hold_landing_trot=False``) carried it on into the zone, which
    this test also asserted; with the overdamped contact (``frog.xml``) it lands at 1.607 m
    without it too, short of the zone, so that counterfactual no longer holds on this layout
    and is not asserted. With the foot friction 1.5 of session 15 (a softer contact under
    the pyramidal cone) it lands 2.5 cm past where the swing ended, still 10 cm short of
    the zone."""
    suite = get_suite("dense")
    env = gym.make(
        "frog_env/FrogCrossFoothold-v0",
        **suite.env_kwargs,
        controller=ControllerConfig(stance=StanceConfig(hold_landing_trot=True)),
    )
    env.reset(seed=suite.episode_seed(2, "train"), options={"layout": suite.layout(2, "train")})
    u = env.unwrapped
    ctl = u.controller
    lh = C.LEG_INDEX["LH"]
    swing_end: list[float] = []
    start_stance = ctl.stance.start

    def logged(leg: int, sensors: Sensors, *args: object) -> None:
        if leg == lh and 8.5 < sensors.time < 9.5:
            swing_end.append(float(sensors.feet_x[lh]))
        start_stance(leg, sensors, *args)  # type: ignore[arg-type]

    ctl.stance.start = logged  # type: ignore[method-assign]
    while u.data.time < 10.0:
        env.step(np.zeros(4, np.float32))
    log = next(f for f in ctl.footholds if f.leg == lh and abs(f.planned_x - 1.527) < 0.005)
    (x_end,) = swing_end
    zone_start = 1.662
    assert x_end < zone_start
    assert abs(log.actual_x - x_end) < 0.03 and log.actual_x < zone_start - 0.05
    env.close()


@pytest.mark.parametrize("stopping", [False, True])
def test_a_leg_reaching_a_gated_lift_off_gets_no_swing_feed_forward(stopping: bool) -> None:
    """While the gates decide (a walk period or a stop), a stance leg whose look-ahead
    crosses lift-off is commanded like a leg the gate holds there: the swing's velocity and
    acceleration would kick off a foot that may have to stay on the ground."""
    u, _, _ = run("frog_env/FrogCrossFoothold-v0", Layout(3.0, "mark", ()), 2)
    ctl, data = u.controller, u.data
    RH = C.LEG_INDEX["RH"]
    assert not ctl.quiet_lift_offs  # a trot period
    ctl.walk_period = True
    ctl.cpg.set_gait(ctl.cfg.walk_gait)
    ctl.stopping = stopping
    assert ctl.gating != stopping
    assert ctl.quiet_lift_offs
    ctl.cfg = dataclasses.replace(
        ctl.cfg, actuation=dataclasses.replace(ctl.cfg.actuation, quiet_gated_lift_off=False)
    )
    assert not ctl.quiet_lift_offs
    state = ctl.cpg.state.copy()
    radius = np.hypot(state[:, 0], state[:, 1])
    phi = np.full(C.N_LEGS, np.pi / 2)
    phi[RH] = np.pi - HOLD_PHASE_MARGIN
    ctl.cpg.state = np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])
    ahead = ctl.cpg.peek(ctl.dt)
    assert ahead[RH, 1] < 0.0 and np.all(np.delete(ahead[:, 1], RH) > 0.0)
    sensors = Sensors.read(data, u.sim.ids)
    v = ctl.trunk.v_cmd
    angles = ctl.stance.angle_pair(v)

    def command(held: bool, quiet: bool) -> np.ndarray:
        deferred = np.zeros(C.N_LEGS, dtype=bool)
        deferred[RH] = held
        act = Actuation(ctl.model, ctl.ids, ctl.cfg, ctl.dt)  # the same (empty) history
        return run_alone(
            act.command_steps(
                ctl.cpg, ctl.amps, 1.0, angles, ctl.stance.extension, deferred, quiet, sensors
            )
        )

    held = command(True, False)
    np.testing.assert_array_equal(command(False, True), held)
    assert not np.allclose(command(False, False), held)


def test_the_sensors_are_read_once_per_control_step() -> None:
    """The snapshot holds what the stages read, as read-only copies; the driver reads it in
    ``advance`` and its ``commit`` and ``finish`` use that reading."""
    env = gym.make("frog_env/FrogCrossFoothold-v0")
    env.reset(seed=0, options={"layout": Layout(3.0, "mark", ())})
    u = env.unwrapped
    ctl, data, ids = u.controller, u.data, u.sim.ids
    s = Sensors.read(data, ids)
    assert s.is_of(data) and s.trunk_x == data.qpos[0] and s.trunk_vx == data.qvel[0]
    np.testing.assert_array_equal(s.feet, robot.foot_positions(data, ids))
    np.testing.assert_array_equal(s.hips_x, robot.hip_positions(data, ids)[:, 0])
    np.testing.assert_array_equal(s.forces, robot.foot_forces(data, ids))
    assert s.com_x == data.subtree_com[ids.trunk, 0]
    assert s.yaw == robot.yaw_pitch_roll(data.qpos[3:7])[0]
    with pytest.raises(ValueError, match="read-only"):
        s.feet[0, 0] = 1.0
    reads: list[float] = []
    read = Sensors.read

    def counted(data: mujoco.MjData, ids: robot.RobotIds) -> Sensors:
        reads.append(float(data.time))
        return read(data, ids)

    Sensors.read = counted  # type: ignore[method-assign]
    try:
        for _ in range(3):
            env.step(np.zeros(4, np.float32))
    finally:
        Sensors.read = read  # type: ignore[method-assign]
    assert len(reads) == len(set(reads)) > 50  # one reading per control step
    assert ctl.periods
    env.close()


def test_the_map_view_is_built_once_per_map() -> None:
    """A new view only when the perceived map is a new one (once a period); its tracks are
    computed once per view."""
    env = gym.make("frog_env/FrogCrossFoothold-v0")
    env.reset(seed=0, options={"layout": Layout(4.0, "mark", (Obstacle(1.9, 2.05, 0.1, 0.5),))})
    ctl = env.unwrapped.controller
    views = []
    for _ in range(4):
        env.step(np.zeros(4, np.float32))
        view = ctl.map_view
        assert view is not None and view.map is ctl.forbidden_map
        assert view.planning is view.planning and view.clamped is view.clamped
        views.append(view)
    maps = [v.map for v in views]
    for a, b in itertools.pairwise(views):
        assert (a is b) == (a.map is b.map)
    assert len({id(m) for m in maps}) > 1  # the map changed between periods
    env.close()


def test_the_cpg_holds_a_leg_before_lift_off_and_aligns_the_trot() -> None:
    """The controller's CPG interventions keep each oscillator's radius: a held leg sits at
    phi = pi - margin; the trot alignment puts LH on RF's state and LF, RH half a cycle
    behind."""
    cpg = GaitCPG(ControllerConfig().walk, gait="crawl", phase0=1.0)
    r0 = np.hypot(cpg.state[:, 0], cpg.state[:, 1])
    legs = np.array([True, False, True, False])
    other = cpg.state[~legs].copy()
    cpg.hold_before_lift_off(legs, HOLD_PHASE_MARGIN)
    np.testing.assert_allclose(np.hypot(cpg.state[:, 0], cpg.state[:, 1]), r0)
    np.testing.assert_allclose(cpg.phases()[legs], np.pi - HOLD_PHASE_MARGIN)
    np.testing.assert_array_equal(cpg.state[~legs], other)
    RF, LH, LF, RH = (C.LEG_INDEX[k] for k in ("RF", "LH", "LF", "RH"))
    state = cpg.state.copy()
    state[[LF, LH, RH], 1] = np.abs(state[[LF, LH, RH], 1]) + 0.1  # in stance
    cpg.state = state
    duty = ControllerConfig().trot.duty_factor
    assert cpg.align_trot(duty)
    np.testing.assert_array_equal(cpg.state[LH], cpg.state[RF])
    assert cpg.phases()[LF] == pytest.approx(cpg.phases()[RH])
    assert cpg.in_stance()[[LF, RH]].all()
    state = cpg.state.copy()
    state[LF, 1] = -0.1  # LF swings: no alignment
    cpg.state = state
    assert not cpg.align_trot(duty)
    np.testing.assert_array_equal(cpg.state, state)


def test_commit_without_a_residual_is_a_zero_residual() -> None:
    """``commit(data)`` (what ``command`` does) and ``commit(data, zeros)`` use the planner's
    steps unchanged; a residual is added to them."""
    env = gym.make("frog_env/FrogCrossFoothold-v0")
    env.reset(seed=0, options={"layout": Layout(3.0, "mark", ())})
    u = env.unwrapped
    ctl = u.controller
    env.step(np.zeros(4, np.float32))
    assert ctl.new_period and ctl.plan is not None
    steps = np.asarray(ctl.plan.steps)
    state = [ctl.planner.count, len(ctl.periods)]
    np.testing.assert_array_equal(ctl.commit(u.data), steps)
    np.testing.assert_array_equal(ctl.commit(u.data, np.zeros(4)), steps)
    np.testing.assert_allclose(ctl.commit(u.data, np.full(4, 0.01)), steps + 0.01)
    assert [ctl.planner.count, len(ctl.periods)] == [state[0] + 3, state[1] + 3]
    env.close()


def test_the_stance_brake_slows_the_trunk_near_the_amplitude_bound() -> None:
    """``stance_brake``: the commanded speed's factor falls from 1 to 0 as the most swept-back
    velocity-stance leg comes within ``stance_brake`` of -max_amplitude; the leg about to
    lift off does not count."""
    cfg = ControllerConfig()
    bound, brake = cfg.amplitude.max_amplitude, cfg.stance.stance_brake
    cpg = GaitCPG(cfg.walk, gait=cfg.walk_gait)
    state = cpg.state.copy()
    state[:, 1] = np.abs(state[:, 1]) + 0.1  # all in stance
    cpg.state = state
    stance = StanceSweep(cfg, DT)
    assert stance.brake(cpg, None) == 1.0  # no velocity stance
    angles = np.array([-0.1, -0.1, -(bound - brake / 2), -0.1])
    stance.follow_from(np.ones(C.N_LEGS, dtype=bool), angles)
    assert stance.brake(cpg, None) == pytest.approx(0.5)
    assert stance.brake(cpg, 2) == 1.0  # that leg lifts off next
    stance.follow_from(np.ones(C.N_LEGS, dtype=bool), np.full(C.N_LEGS, -bound))
    assert stance.brake(cpg, None) == 0.0
