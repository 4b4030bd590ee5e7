"""The scripted controller: joint-target mapping, planning from reality, short physics runs."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import frog_env  # noqa: F401
from baselines.suites import get_suite
from frog_env import constants as C
from frog_env import robot
from frog_env.amplitude import AmplitudeConfig, Amplitudes
from frog_env.controller import HOLD_PHASE_MARGIN, ControllerConfig
from frog_env.joint_targets import JointTargetConfig, joint_targets, leg_angles
from frog_env.perception import ForbiddenMap
from frog_env.terrain import Layout, Obstacle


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
    progress = ctl._progress(u.data)
    on_ground = ctl.cpg.state[:, 1] >= 0
    where = ctl.origins + progress
    assert np.all(np.abs(where[on_ground] - feet[on_ground]) <= ctl.cfg.progress_tolerance + 1e-9)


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
    finish = ctl.finish
    before_halt: list[np.ndarray] = []

    def spy(data: mujoco.MjData) -> np.ndarray:
        q = ctl.last_q_des.copy()
        out = finish(data)
        if ctl.halted and not before_halt:
            before_halt.append(leg_angles(q))
        return out

    ctl.finish = spy  # type: ignore[method-assign]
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
        ControllerConfig(heading_gain=float("nan"))
    with pytest.raises(ValueError, match=r"stop_anchor_lag=-0\.1"):
        ControllerConfig(stop_anchor_lag=-0.1)
    with pytest.raises(ValueError, match="mode"):
        ControllerConfig(mode="teleport")  # type: ignore[arg-type]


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
    u, _, _ = run("frog_env/FrogCrossFoothold-v0", Layout(3.0, "mark", ()), 2)
    ctl = u.controller
    track = np.array([[1.0, 2.0]])
    ctl._fmap = ForbiddenMap((track, track))
    planner = ctl.cfg.planner
    ctl._liftoff_x[0] = 0.4  # lifted off behind the strip
    assert ctl._stop_foothold(0, 0.5) == 0.5  # free ground: under the hip
    edge = 1.0 - planner.margin - planner.edge_clearance
    assert ctl._stop_foothold(0, 1.5) == pytest.approx(edge)
    assert ctl._stop_foothold(0, 1.0 - planner.margin / 2) == pytest.approx(edge)


def test_a_stop_swing_never_carries_a_foot_back_across_a_zone() -> None:
    """A foot that lifted off beyond a zone (it had strided over it) steps in place when the
    stop would set it down under a hip still behind (or inside) that zone; without a zone in
    between it goes under its hip as before."""
    u, _, _ = run("frog_env/FrogCrossFoothold-v0", Layout(3.0, "mark", ()), 2)
    ctl = u.controller
    track = np.array([[1.0, 1.2]])
    ctl._fmap = ForbiddenMap((track, track))
    ctl._liftoff_x[0] = 1.5
    assert ctl._stop_foothold(0, 0.9) == 1.5  # hip behind the zone: in place
    assert ctl._stop_foothold(0, 1.1) == 1.5  # hip inside the zone: in place
    assert ctl._stop_foothold(0, 1.4) == 1.4  # nothing in between: under the hip
    assert ctl._stop_foothold(0, 1.7) == 1.7  # ahead of the foot: under the hip


@pytest.mark.parametrize("hold", [True, False])
def test_a_stance_foot_that_has_not_touched_yet_holds_its_world_x(hold: bool) -> None:
    """``hold_landing``: before its first contact a stance foot keeps the world x where its
    swing ended while the trunk moves on (without it, it keeps its angle and moves along)."""
    env = gym.make(
        "frog_env/FrogCrossFoothold-v0",
        controller=dataclasses.replace(ControllerConfig(), hold_landing=hold),
    )
    env.reset(seed=0, options={"layout": Layout(3.0, "mark", ())})
    u = env.unwrapped
    ctl, data = u.controller, u.data
    L = ctl.cfg.amplitude.leg_length
    data.qpos[2] += 0.10  # every foot in the air
    mujoco.mj_forward(u.model, data)
    ctl.cpg.state[:, 1] = np.abs(ctl.cpg.state[:, 1]) + 0.1  # all in stance
    ctl.vel_stance[:] = True
    ctl._had_contact[:] = False
    ctl._data = data
    ctl._hips = robot.hip_positions(data, u.sim.ids)[:, 0].copy()
    ctl._sweep_stances()
    world = ctl._hips + L * np.sin(ctl.stance_angle)
    angle0 = ctl.stance_angle.copy()
    data.qpos[0] += 0.05  # the trunk moves on
    mujoco.mj_forward(u.model, data)
    ctl._hips = robot.hip_positions(data, u.sim.ids)[:, 0].copy()
    ctl._sweep_stances()
    if hold:
        assert np.allclose(ctl._hips + L * np.sin(ctl.stance_angle), world, atol=1e-9)
    else:
        assert np.array_equal(ctl.stance_angle, angle0)
    env.close()


def test_two_legs_crossing_lift_off_in_one_step_do_not_both_lift_off() -> None:
    """The walk gates let one leg go at a time: if LF (last in turn) and RF (the next
    period's first) cross lift-off in the same control step, RF waits for LF's swing."""
    u, _, _ = run("frog_env/FrogCrossFoothold-v0", Layout(3.0, "mark", ()), 2)
    ctl, data = u.controller, u.data
    LF, RF = C.LEG_INDEX["LF"], C.LEG_INDEX["RF"]
    ctl.walk_period = True
    ctl.cpg.set_gait(ctl.cfg.walk_gait)
    ctl.stopping = False
    ctl.period_order = (RF, C.LEG_INDEX["RH"], C.LEG_INDEX["LH"], LF)
    ctl.swung[:] = True
    ctl.swung[LF] = False  # LF's turn; RF's lift-off would start the next period
    ctl._rf_pending = False
    ctl.planned_footholds = robot.foot_positions(data, u.sim.ids)[:, 0].copy()
    crossing = np.zeros(C.N_LEGS, dtype=bool)
    crossing[[LF, RF]] = True
    state = ctl.cpg.state.copy()
    state[:, 1] = np.where(crossing, -0.01, np.abs(state[:, 1]) + 0.1)
    ctl.cpg.state = state
    ctl._events = (np.zeros(C.N_LEGS, dtype=bool), crossing.copy())
    assert ctl._gating()
    ctl._gate_lift_offs(data)
    released = ctl._events[1]
    assert released[LF] and not released[RF]
    assert ctl.cpg.state[RF, 1] >= 0.0  # held in stance, just before lift-off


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
        weak = ControllerConfig(trot_heading_gain=1.0, trot_max_heading_step=0.04)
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
    u, _, _ = run("frog_env/FrogCrossFoothold-v0", Layout(3.0, "mark", ()), 2)
    ctl = u.controller
    track = np.array([[1.0, 1.5]])
    ctl._fmap = ForbiddenMap((track, track))
    ctl._hips = np.array([0.9, 0.9, 0.2, 0.2])
    ctl.anchor = np.array([0.95, 0.95, 1.2, 0.1])
    offset = np.array([0.12, 0.05, 0.05, 0.0])  # LF's command 1.02 is in [0.98, 1.52]
    held = np.array([True, True, True, False])
    out = ctl._keep_out_of_zones(held, offset)
    lo = 1.0 - ctl.cfg.zone_clamp
    assert out[0] == pytest.approx(lo - 0.9)
    assert out[1] == offset[1]  # 0.95 is free
    assert out[2] == offset[2]  # anchored inside: left alone
    assert out[3] == offset[3]  # not held
    ctl._hips[0] = 1.6
    ctl.anchor[0] = 1.6
    assert ctl._keep_out_of_zones(held, np.array([-0.1, 0, 0, 0]))[0] == pytest.approx(
        1.5 + ctl.cfg.zone_clamp - 1.6
    )
    with pytest.raises(ValueError, match="zone_clamp"):
        ControllerConfig(zone_clamp=-0.01)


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
    finish = ctl.finish

    def logged(data: mujoco.MjData) -> np.ndarray:
        out = finish(data)
        if ctl.stopping and not ctl.halted and ctl.cpg.gait != "trot":
            in_air.append(int(np.sum(ctl.cpg.state[:, 1] < 0.0)))
        return out

    ctl.finish = logged
    info = run_to_end(env)
    assert in_air and max(in_air) == 1
    assert info["stopped"] and not info["fell"] and env.unwrapped.violations == 0


def test_a_foot_past_a_mark_stays_planted_in_a_stop() -> None:
    """Impassable test layout 10: RF strides over a small mark just before the stop plan.
    Its stop swing would carry it back across the mark (under its hip, or behind the mark):
    it stays planted instead, and no foot lands in a zone."""
    env = impassable_episode(10)
    ctl = env.unwrapped.controller
    planted: set[int] = set()
    crosses_back = ctl._crosses_back

    def logged(leg: int, target: float, foot: float) -> bool:
        out = crosses_back(leg, target, foot)
        if out and ctl.stopping:
            planted.add(leg)
        return out

    ctl._crosses_back = logged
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
        controller=dataclasses.replace(ControllerConfig(), hold_landing_trot=True),
    )
    env.reset(seed=suite.episode_seed(2, "train"), options={"layout": suite.layout(2, "train")})
    u = env.unwrapped
    ctl = u.controller
    lh = C.LEG_INDEX["LH"]
    swing_end: list[float] = []
    start_stance = ctl._start_stance

    def logged(i: int, data: mujoco.MjData) -> None:
        if i == lh and 8.5 < data.time < 9.5:
            swing_end.append(float(robot.foot_positions(data, u.sim.ids)[lh, 0]))
        start_stance(i, data)

    ctl._start_stance = logged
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
    ctl.walk_period = True
    ctl.cpg.set_gait(ctl.cfg.walk_gait)
    ctl.stopping = stopping
    assert ctl._gating() != stopping
    state = ctl.cpg.state.copy()
    radius = np.hypot(state[:, 0], state[:, 1])
    phi = np.full(C.N_LEGS, np.pi / 2)
    phi[RH] = np.pi - HOLD_PHASE_MARGIN
    ctl.cpg.state = np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])
    ahead = ctl.cpg.peek(ctl.dt)
    assert ahead[RH, 1] < 0.0 and np.all(np.delete(ahead[:, 1], RH) > 0.0)
    history = list(ctl._q_hist)
    base = ctl.cfg

    def command(held: bool, quiet: bool) -> np.ndarray:
        ctl.cfg = dataclasses.replace(base, quiet_gated_lift_off=quiet)
        ctl._deferred = np.zeros(C.N_LEGS, dtype=bool)
        ctl._deferred[RH] = held
        ctl._q_hist = list(history)
        return ctl._torques(data)

    held = command(True, False)
    np.testing.assert_array_equal(command(False, True), held)
    assert not np.allclose(command(False, False), held)
