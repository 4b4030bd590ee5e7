"""Feedback observations, the near-miss and foothold reward terms, the hand-written entry
(issue 25): each is off by default and leaves the trajectory of the physics unchanged."""

from __future__ import annotations

import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given
from hypothesis import strategies as st

import frog_env  # noqa: F401
from baselines.handwritten import LEG_LENGTH, MAX_CORRECTION, AmplitudeFeedback, FootholdFeedback
from frog_env import rewards
from frog_env.envs.base import REWARD_KEYS
from frog_env.envs.residual_v0 import AMPLITUDE_RESIDUAL_SCALE, STEP_RESIDUAL_SCALE
from frog_env.feedback import FEEDBACK_PARTS, FEEDBACK_SIZE, Feedback, FeedbackConfig, pitch_of
from frog_env.terrain import Layout, Obstacle

FOOTHOLD = "frog_env/FrogCrossFoothold-v0"
AMPLITUDE = "frog_env/FrogCrossAmplitude-v0"
CROSS = "frog_env/FrogCross-v0"
LAYOUT = Layout(
    goal_x=8.0,
    mode="mark",
    obstacles=(Obstacle(1.0, 1.2, 0.05, 0.6), Obstacle(1.5, 1.7, -0.6, -0.05)),
)
PERIODS = 8


@dataclass(frozen=True)
class Rec:
    leg: int
    error: float


def test_foothold_errors_start_at_the_first_touchdown_then_average() -> None:
    fb = Feedback(0.02, FeedbackConfig(foothold_weight=0.5))
    fb.on_footholds([Rec(1, -0.04)])
    assert fb.vector[1] == -0.04 and fb.vector[4 + 1] == -0.04
    fb.on_footholds([Rec(1, 0.0), Rec(2, 0.02)])
    assert fb.vector[1] == 0.0 and fb.vector[4 + 1] == pytest.approx(-0.02)
    assert fb.vector[2] == 0.02 and fb.vector[4 + 2] == 0.02
    assert fb.vector[0] == 0.0 and fb.vector[3] == 0.0
    fb.reset()
    assert not fb.vector.any()
    fb.on_footholds([Rec(1, 0.01)])
    assert fb.vector[4 + 1] == 0.01


def test_control_step_averages_follow_their_time_constant() -> None:
    fb = Feedback(0.1, FeedbackConfig(time_constant=0.5))
    q, q_des = np.full(8, 0.2), np.zeros(8)
    fb.on_control_step(q, q_des, 0.7, 0.1, 0.3)
    assert np.array_equal(fb.vector[8:16], q) and list(fb.vector[16:]) == [0.7, 0.1, 0.3]
    fb.on_control_step(np.zeros(8), q_des, 0.7, 0.1, 0.8)
    assert fb.vector[8] == pytest.approx(0.2 * (1 - 0.2)) and fb.vector[18] == pytest.approx(0.4)


def test_pitch_of_a_rotation_about_y() -> None:
    a = 0.3
    assert pitch_of([math.cos(a / 2), 0.0, math.sin(a / 2), 0.0]) == pytest.approx(a)
    assert pitch_of([1.0, 0.0, 0.0, 0.0]) == 0.0


rects = st.lists(
    st.tuples(st.floats(-2, 2), st.floats(0.01, 0.5), st.floats(-1, 1), st.floats(0.01, 0.5)).map(
        lambda r: (r[0], r[0] + r[1], r[2], r[2] + r[3])
    ),
    max_size=5,
)


@given(rects, st.floats(-3, 3), st.floats(-2, 2), st.floats(0.01, 0.5))
def test_near_miss_is_zero_inside_and_far_away_and_at_most_one(
    zones: list[tuple[float, float, float, float]], x: float, y: float, margin: float
) -> None:
    c = rewards.near_miss(x, y, zones, margin)
    assert 0.0 <= c <= 1.0
    inside = any(a <= x <= b and c0 <= y <= d for a, b, c0, d in zones)
    far = all(
        math.hypot(max(a - x, 0.0, x - b), max(c0 - y, 0.0, y - d)) >= margin
        for a, b, c0, d in zones
    )
    if inside or far:
        assert c == 0.0


@given(st.floats(1e-6, 0.2), st.floats(1e-6, 0.2), st.floats(0.01, 0.3))
def test_near_miss_grows_towards_the_edge(d1: float, d2: float, margin: float) -> None:
    zone = [(0.0, 1.0, -1.0, 1.0)]
    near, far = sorted((d1, d2))
    assert rewards.near_miss(-near, 0.0, zone, margin) >= rewards.near_miss(-far, 0.0, zone, margin)
    if 0.0 < near < margin:
        assert rewards.near_miss(-near, 0.0, zone, margin) == pytest.approx(1.0 - near / margin)


def _run(env_id: str, steps: int, **kwargs: object) -> tuple[list[np.ndarray], list[dict], gym.Env]:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=5, options={"layout": LAYOUT})
    zero = np.zeros(env.action_space.shape, np.float32)
    qpos, infos = [], []
    for _ in range(steps):
        _, reward, term, trunc, info = env.step(zero)
        assert reward == rewards.total({k: info[k] for k in REWARD_KEYS})
        qpos.append(env.unwrapped.data.qpos.copy())
        infos.append(info)
        if term or trunc:
            break
    return qpos, infos, env


def test_feedback_and_shaping_leave_the_foothold_trajectory_unchanged() -> None:
    plain, plain_infos, _ = _run(FOOTHOLD, PERIODS)
    shaped, infos, env = _run(
        FOOTHOLD, PERIODS, feedback_obs=True, near_miss_penalty=5.0, foothold_penalty=20.0
    )
    assert len(plain) == len(shaped) and all(map(np.array_equal, plain, shaped))
    assert all(i["reward_near_miss"] == 0.0 and i["reward_foothold"] == 0.0 for i in plain_infos)
    errors = sum(abs(f.error) for f in env.unwrapped.controller.footholds)
    charged = -sum(i["reward_foothold"] for i in infos)
    assert errors > 0.0 and charged == pytest.approx(20.0 * errors, abs=1e-6)


def test_feedback_observation_is_appended_and_reports_the_foothold_errors() -> None:
    env = gym.make(FOOTHOLD, feedback_obs=True)
    u = env.unwrapped
    assert list(u.observation_structure)[-len(FEEDBACK_PARTS) :] == list(FEEDBACK_PARTS)
    assert env.observation_space.shape == (gym.make(FOOTHOLD).observation_space.shape[0] + 19,)
    obs, _ = env.reset(seed=5, options={"layout": LAYOUT})
    for _ in range(PERIODS):
        obs, *_ = env.step(np.zeros(4, np.float32))
    last = {}
    for f in u.controller.footholds:
        last[f.leg] = f.error
    tail = obs[-FEEDBACK_SIZE:]
    for leg, err in last.items():
        assert tail[leg] == np.float32(err)
    assert tail[16] == pytest.approx(u.data.qpos[2], abs=0.05)


def test_amplitude_id_trajectory_unchanged_with_feedback() -> None:
    plain, _, _ = _run(AMPLITUDE, 60)
    fed, _, env = _run(AMPLITUDE, 60, feedback_obs=True, near_miss_penalty=1.0)
    assert all(map(np.array_equal, plain, fed))
    assert env.observation_space.shape[0] == gym.make(AMPLITUDE).observation_space.shape[0] + 19


@pytest.mark.parametrize("env_id", [FOOTHOLD, AMPLITUDE])
def test_env_checkers_with_feedback(env_id: str) -> None:
    check_env(gym.make(env_id, feedback_obs=True).unwrapped, skip_render_check=True)


def test_near_miss_charges_a_touchdown_just_short_of_a_zone() -> None:
    # a zone across both tracks; the robot walks blind into its edge region
    layout = Layout(goal_x=8.0, mode="mark", obstacles=(Obstacle(0.9, 1.3, -0.8, 0.8),))
    env = gym.make(
        FOOTHOLD,
        planner_mode="blind",
        near_miss_penalty=1.0,
        near_miss_margin=0.3,
        terminate_on_violation=False,
    )
    env.reset(seed=1, options={"layout": layout})
    charged = 0.0
    for _ in range(12):
        *_, info = env.step(np.zeros(4, np.float32))
        charged += info["reward_near_miss"]
    assert charged < 0.0


def test_footholdfeedback_aims_against_the_bias_and_is_capped() -> None:
    pol = FootholdFeedback()
    assert pol.env_kwargs == {"feedback_obs": True}
    obs = np.zeros(120, np.float32)
    assert not pol.act(obs).any()
    start = 120 - FEEDBACK_SIZE + 4
    obs[start : start + 4] = [-0.02, 0.01, -0.5, 0.5]
    act = pol.act(obs)
    expected = np.array([0.02, -0.01, MAX_CORRECTION, -MAX_CORRECTION]) / STEP_RESIDUAL_SCALE
    assert np.allclose(act, expected)
    with pytest.raises(ValueError, match=r"gain=-1 must be >= 0"):
        FootholdFeedback(gain=-1)


def test_footholdfeedback_runs_through_the_evaluation_path() -> None:
    from baselines.policies import load_policy
    from baselines.rollout import make_env, run_episode
    from baselines.suites import get_suite

    pol = load_policy("baselines.handwritten:FootholdFeedback")
    suite = get_suite("payload")
    env = make_env(pol, suite)
    assert env.unwrapped.feedback_obs
    out = run_episode(env, pol, suite, 0, "train")
    assert out["steps"] > 0 and "payload_mass" in out["perturbation"]


def test_amplitudefeedback_turns_the_bias_into_forward_amplitude_only() -> None:
    pol = AmplitudeFeedback()
    obs = np.zeros(146, np.float32)
    assert not pol.act(obs).any()
    start = 146 - FEEDBACK_SIZE + 4
    obs[start : start + 4] = [-0.01, 0.01, -0.5, 0.0]
    act = pol.act(obs).reshape(4, 2)
    assert not act[:, 1].any()
    expected = np.array([0.01, -0.01, 1.0e9, 0.0]) / LEG_LENGTH / AMPLITUDE_RESIDUAL_SCALE
    assert np.allclose(act[:, 0], np.clip(expected, -1.0, 1.0))
    env = gym.make(AMPLITUDE, **pol.env_kwargs)
    assert env.observation_space.shape == (146,)
    obs, _ = env.reset(seed=5, options={"layout": LAYOUT})
    for _ in range(80):
        obs, *_ = env.step(pol.act(obs))
    assert env.unwrapped.controller.amplitude_residual[:, 0].any()


def test_overspeed_brake_shortens_every_push_off_in_proportion_to_the_overspeed() -> None:
    from baselines.handwritten import OverspeedBrake

    pol = OverspeedBrake()
    env = gym.make(AMPLITUDE, **pol.env_kwargs)
    obs, _ = env.reset(seed=5, options={"layout": LAYOUT})
    parts = env.unwrapped.observation_structure  # the rule reads trunk_linvel[0]
    assert list(parts)[:3] == ["trunk_height", "trunk_quat", "trunk_linvel"]
    assert not pol.act(obs).any()  # at rest: the paper's controller
    obs = np.zeros(127, np.float32)
    obs[5] = 0.35  # 5 cm/s over 0.3 m/s
    act = pol.act(obs).reshape(4, 2)
    assert not act[:, 0].any()  # the landing (theta+) is the planner's
    assert np.allclose(act[:, 1], -0.4 * 0.05 / AMPLITUDE_RESIDUAL_SCALE)
    obs[5] = 2.0
    assert pol.act(obs).reshape(4, 2)[:, 1].tolist() == [-1.0] * 4  # one action unit at most
    assert pol.spec == "baselines.handwritten:OverspeedBrake"
    assert OverspeedBrake(gain=0.8).spec is None  # workers get the object, not the defaults
    with pytest.raises(ValueError, match="gain"):
        OverspeedBrake(gain=-1.0)
