"""Robots in lockstep (frog_env.lockstep): batched CPG work, every robot bit for bit alone."""

from __future__ import annotations

import functools
import hashlib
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
from frog_env.amplitude import AmplitudeConfig, Amplitudes
from frog_env.control import ControlConfig, actuator_command
from frog_env.cpg import CPG, normalised
from frog_env.joint_targets import JointTargetConfig, joint_targets
from frog_env.lockstep import (
    Command,
    CPGPeek,
    CPGStep,
    JointTargets,
    run_alone,
    run_queue,
    run_together,
    serve,
    wrapped_step_requests,
)

SUITES = ("dense", "payload", "slippery", "weak", "pushed", "miscalibrated", "robust")


def _counting(cpg: CPG, steps: int, peek_every: int) -> Generator[Any, Any, list[bytes]]:
    """Steps ``cpg`` ``steps`` times, peeking after every ``peek_every``-th; returns what it saw."""
    seen: list[bytes] = []
    for k in range(steps):
        yield CPGStep(cpg, 0.02, 4)
        seen.append(cpg.state.tobytes())
        if k % peek_every == 0:
            ahead = yield CPGPeek(cpg, 0.01)
            seen.append(ahead.tobytes())
    return seen


def test_run_together_gives_each_generator_the_replies_it_gets_alone() -> None:
    """Generators of different lengths, one that never yields, and mixed step/peek rounds."""
    specs = [(0, 1), (3, 1), (7, 2), (1, 5), (12, 3)]
    alone = [run_alone(_counting(CPG(phase0=0.1 * i), n, p)) for i, (n, p) in enumerate(specs)]
    together = run_together(
        [_counting(CPG(phase0=0.1 * i), n, p) for i, (n, p) in enumerate(specs)]
    )
    assert together == alone
    assert together[0] == []


def test_serve_answers_each_request_in_order() -> None:
    a, b = CPG(phase0=0.2), CPG(gait="walk", phase0=1.0)
    want = b.peek(0.02)
    replies = serve([CPGStep(a, 0.02, 4), CPGPeek(b, 0.02)])
    assert replies[0] is None and replies[1].tobytes() == want.tobytes()
    assert a.time == pytest.approx(0.02) and b.time == 0.0


def _digest(env: gym.Env) -> str:
    return hashlib.sha256(env.unwrapped.data.qpos.tobytes()).hexdigest()


def _robots(env_id: str) -> list[gym.Env]:
    """One robot per suite of :data:`SUITES`, each with its suite's env settings, test layout
    0 and episode seed (the perturbations differ per robot)."""
    envs = []
    for name in SUITES:
        suite = get_suite(name)
        env = gym.make(env_id, **suite.env_kwargs)
        env.reset(seed=suite.episode_seed(0, "test"), options={"layout": suite.layout(0, "test")})
        envs.append(env.unwrapped)
    return envs


@pytest.mark.parametrize(
    ("env_id", "steps"),
    [("frog_env/FrogCrossFoothold-v0", 6), ("frog_env/FrogCrossAmplitude-v0", 60)],
)
def test_seven_robots_in_lockstep_are_seven_single_runs(env_id: str, steps: int) -> None:
    """Seven robots on seven suites (payload, friction, weak motors, pushes, miscalibration:
    different models and controller configs) stepped in lockstep with seeded actions: obs,
    rewards, flags, infos' times and qpos bits equal those of the same envs stepped alone."""
    together, alone = _robots(env_id), _robots(env_id)
    rng = np.random.default_rng(5)
    live = [True] * len(SUITES)
    for _ in range(steps):
        actions = rng.uniform(-0.3, 0.3, (len(SUITES), *together[0].action_space.shape))
        actions = actions.astype(np.float32)
        idx = [i for i in range(len(SUITES)) if live[i]]
        got = run_together([together[i].step_requests(actions[i]) for i in idx])
        for i, g in zip(idx, got, strict=True):
            want = alone[i].step(actions[i])
            assert g[0].tobytes() == want[0].tobytes(), SUITES[i]
            assert g[1:4] == want[1:4], SUITES[i]
            assert g[4]["time"] == want[4]["time"]
            assert _digest(together[i]) == _digest(alone[i]), SUITES[i]
            if g[2] or g[3]:
                live[i] = False
    assert any(live)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 6),
    st.integers(0, 2**32 - 1),
    st.sampled_from(["affine", "linear", "cosine"]),
)
def test_joint_targets_of_a_batch_are_each_robots_alone(k: int, seed: int, profile: str) -> None:
    """Rows of k robots (states now and ahead, amplitudes with and without eq. 8's u, stance
    angles some None, extensions some zero, knee fade-ins) batched in one request set give
    each robot's targets of the single-robot call with None for NaN and zero entries."""
    rng = np.random.default_rng(seed)
    amp_cfg, cfg = AmplitudeConfig(), JointTargetConfig(stance_profile=profile)
    reqs, want = [], []
    for _ in range(k):
        phi = rng.uniform(0, 2 * np.pi, (2, 4))
        states = np.stack([np.cos(phi), np.sin(phi)], axis=-1) * rng.uniform(0.9, 1.1, (2, 4, 1))
        u = np.where(rng.random(4) < 0.5, rng.uniform(0, 0.1, 4), 0.0)
        amps = Amplitudes(rng.uniform(0, 0.4, 4), rng.uniform(0, 0.4, 4), u)
        stance = [None if rng.random() < 0.5 else rng.uniform(-0.3, 0.3, 4) for _ in range(2)]
        extension = np.where(rng.random(4) < 0.5, 0.0, rng.uniform(0, 0.03, 4))
        scale = float(rng.choice([1.0, rng.uniform(0, 1)]))
        arr = np.array([np.full(4, np.nan) if a is None else a for a in stance])
        reqs.append(JointTargets(states, amps, amp_cfg, cfg, scale, arr, extension))
        ext = extension if extension.any() else None
        want.append(
            [
                joint_targets(normalised(s), amps, amp_cfg, cfg, scale, a, ext)
                for s, a in zip(states, stance, strict=True)
            ]
        )
    for got, rows in zip(serve(reqs), want, strict=True):
        assert got.shape == (2, 8)
        for g, w in zip(got, rows, strict=True):
            assert g.tobytes() == w.tobytes()


def _leg_by_leg_torques(idm: Any, data: Any, qdd: np.ndarray, stance: np.ndarray) -> np.ndarray:
    """The feed-forward written per leg with its own 2x2 and 2x3 products (the module
    docstring of frog_env.control)."""
    m, nv = idm.model, idm.model.nv
    M = np.zeros((nv, nv))
    mujoco.mj_fullM(m, data, M)
    share = idm.trunk_mass / max(int(stance.sum()), 1)
    tau = np.empty(8)
    for i in range(4):
        a, b = idm.dofs[i]
        t = M[a : b + 1, a : b + 1] @ qdd[2 * i : 2 * i + 2] + data.qfrc_bias[a : b + 1]
        if stance[i]:
            jac = np.zeros((3, nv))
            mujoco.mj_jacSite(m, data, jac, None, idm.sites[i])
            t = t - jac[:, a : b + 1].T @ (share * np.array([0.0, 0.0, 9.81]))
        tau[2 * i : 2 * i + 2] = t
    return tau


@functools.cache
def _command_env(suite: str, slot: int) -> Any:
    """One env per (suite, slot), made once: a batch never holds one MjData twice."""
    return gym.make("frog_env/FrogCrossFoothold-v0", **get_suite(suite).env_kwargs).unwrapped


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6), st.integers(0, 2**32 - 1))
def test_commands_of_a_batch_are_each_robots_alone(k: int, seed: int) -> None:
    """k robots (other payloads: other models; other poses, stance legs, targets, control
    switches) served as one batch of Command requests: each gets the ctrl of its request
    alone, which is the per-leg feed-forward folded into the PD command."""
    rng = np.random.default_rng(seed)
    reqs = []
    for j in range(k):
        env = _command_env(("dense", "payload", "weak")[j % 3], j)
        env.reset(seed=int(rng.integers(1000)))
        data = env.data
        data.qpos[7:] += rng.uniform(-0.3, 0.3, 8)
        data.qvel[:] = rng.uniform(-1.0, 1.0, data.qvel.shape)
        mujoco.mj_forward(env.sim.model, data)
        cfg = ControlConfig(
            feedforward=bool(rng.random() < 0.8), velocity_feedforward=bool(rng.random() < 0.8)
        )
        stance = rng.random(4) < 0.6
        targets = rng.uniform(-0.8, 0.8, (3, 8))
        reqs.append(Command(env.controller.id_model, data, *targets, 0.02, stance, cfg))
    got = serve(reqs)
    for req, ctrl in zip(reqs, got, strict=True):
        assert ctrl.tobytes() == serve([req])[0].tobytes()
        q_prev, q_des, q_next = req.q_prev, req.q_des, req.q_next
        qdd = (q_next - 2 * q_des + q_prev) / (req.dt * req.dt)
        tau = (
            _leg_by_leg_torques(req.id_model, req.data, qdd, req.stance)
            if req.cfg.feedforward
            else np.zeros(8)
        )
        qd = (q_next - q_prev) / (2 * req.dt)
        want = actuator_command(q_des, qd, tau, req.id_model.ids, req.cfg)
        assert ctrl.tobytes() == want.tobytes()


def test_run_queue_reuses_slots_and_returns_in_job_order() -> None:
    """Seven jobs in two slots: each job's result is what it gets alone, in job order; a
    slot holds one job at a time; on_result sees every job as it ends."""
    specs = [(2, 1), (0, 1), (5, 2), (1, 1), (3, 3), (0, 1), (4, 1)]
    alone = [run_alone(_counting(CPG(phase0=0.1 * j), n, p)) for j, (n, p) in enumerate(specs)]
    busy: dict[int, int] = {}
    ended: list[int] = []

    def job(j: int) -> Any:
        def start(slot: int) -> Generator[Any, Any, list[bytes]]:
            assert slot in (0, 1) and slot not in busy
            busy[slot] = j
            out = yield from _counting(CPG(phase0=0.1 * j), *specs[j])
            del busy[slot]
            return out

        return start

    got = run_queue([job(j) for j in range(len(specs))], 2, lambda j, _: ended.append(j))
    assert got == alone and sorted(ended) == list(range(len(specs)))
    assert run_queue([], 3) == []
    for bad in (0, True, 1.5):
        with pytest.raises(ValueError, match=f"slots={bad!r} must be an int >= 1"):
            run_queue([job(0)], bad)  # type: ignore[arg-type]


def test_wrapped_steps_run_the_wrappers_own_step_logic() -> None:
    """Through gym.make's wrappers (TimeLimit of 3 steps here, the checkers) the lockstep
    step is env.step bit for bit: the TimeLimit truncates the third step, and the inner env
    is back in its wrapper afterwards. An env without step_requests is a plain env.step."""
    a = gym.make("frog_env/FrogCrossFoothold-v0", max_episode_steps=3)
    b = gym.make("frog_env/FrogCrossFoothold-v0", max_episode_steps=3)
    for env in (a, b):
        env.reset(seed=3)
    inner = a.unwrapped
    zero = np.zeros(4, np.float32)
    for k in range(3):
        got, want = run_alone(wrapped_step_requests(a, zero)), b.step(zero)
        assert got[0].tobytes() == want[0].tobytes() and got[1:4] == want[1:4]
        assert got[3] is (k == 2)
    assert a.unwrapped is inner and _digest(a) == _digest(b)
    plain = gym.make("frog_env/FrogCross-v0")
    plain.reset(seed=0)
    out = run_alone(wrapped_step_requests(plain, np.zeros(8, np.float32)))
    assert len(out) == 5 and out[0].shape == plain.observation_space.shape


def _stance_request(rng: np.random.Generator) -> Any:
    """A stance request of a robot with a random config, state and sensor snapshot: the
    ground seeking on or off, its own leg length, ``hold_landing``, zones or none, stopping
    or not, a trot or walk CPG (its stance time), some robots with no velocity-stance leg."""
    from dataclasses import replace

    from frog_env.controller import ControllerConfig
    from frog_env.controller.map_view import MapView
    from frog_env.controller.oscillator import GaitCPG
    from frog_env.controller.sensors import Sensors
    from frog_env.controller.stance import StanceStep, StanceSweep
    from frog_env.perception import ForbiddenMap

    base = ControllerConfig()
    cfg = replace(
        base,
        amplitude=replace(
            base.amplitude, leg_length=base.amplitude.leg_length * rng.uniform(0.8, 1.1)
        ),
        stance=replace(base.stance, hold_landing=bool(rng.random() < 0.7)),
        seek=replace(base.seek, ground_seek=bool(rng.random() < 0.7)),
    )
    stance = StanceSweep(cfg, 0.01 * rng.choice([1.0, 0.5]))
    legs = 4
    stance.velocity = rng.random(legs) < (0.0 if rng.random() < 0.2 else 0.7)
    stance._had_contact = rng.random(legs) < 0.5
    stance._anchored = rng.random(legs) < 0.5
    stance._pending = rng.random(legs) < 0.3
    stance._steer_acc = rng.normal(0.0, 0.01, legs)
    stance.angle = rng.uniform(-0.6, 0.6, legs)
    stance.theta_minus = rng.uniform(0.0, 0.5, legs)
    stance.extension = rng.uniform(0.0, 0.04, legs)
    stance.x_des = float(rng.uniform(0.0, 1.0))
    cpg = GaitCPG(cfg.trot if rng.random() < 0.5 else cfg.walk)
    cpg.state = rng.normal(0.0, 1.0, (legs, 2))
    trunk_x = float(rng.uniform(0.0, 1.0))
    feet = np.column_stack(
        [
            trunk_x + rng.uniform(-0.5, 0.5, legs),
            rng.normal(0, 0.2, legs),
            rng.uniform(0.02, 0.08, legs),
        ]
    )
    stance.anchor = trunk_x + np.array([0.4, 0.4, -0.4, -0.4]) + rng.uniform(-0.25, 0.1, legs)
    sensors = Sensors(
        data=None, time=0.0, trunk_x=trunk_x, trunk_y=0.0, trunk_vx=0.2,
        quat=np.array([1.0, 0, 0, 0]), com_x=trunk_x, feet=feet,
        hips_x=trunk_x + np.array([0.4, 0.4, -0.4, -0.4]) + rng.normal(0, 0.01, legs),
        forces=rng.choice([0.0, 50.0, 300.0], legs),
    )  # fmt: skip
    view = None
    if rng.random() < 0.6:
        lo = trunk_x + rng.uniform(0.2, 0.45)  # across the front feet's commands
        track = np.array([[lo, lo + rng.uniform(0.05, 0.3)]])
        view = MapView(ForbiddenMap((track, track)), cfg.planner, cfg.stance.zone_clamp)
    steer = rng.normal(0.0, 0.01, legs)
    v_cmd = float(rng.uniform(-0.05, 0.4))
    return StanceStep(stance, cpg, sensors, view, steer, v_cmd, bool(rng.random() < 0.3))


def _stance_bits(stance: Any) -> bytes:
    fields = ("velocity", "_had_contact", "_anchored", "_pending", "anchor", "_steer_acc")
    fields += ("angle", "theta_minus", "extension")
    out = b"".join(np.ascontiguousarray(getattr(stance, f)).tobytes() for f in fields)
    return out + np.float64(stance.x_des).tobytes() + str(stance.clip_events).encode()


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 7), st.integers(0, 2**32 - 1))
def test_stance_requests_in_a_batch_change_each_robot_as_alone(k: int, seed: int) -> None:
    """``StanceStep.serve_batch`` of k robots with other configs, states, maps and CPGs:
    every robot's stance state and the angles it is answered with get the bits that serving
    it alone gives, over three steps."""
    import copy

    rng = np.random.default_rng(seed)
    reqs = [_stance_request(rng) for _ in range(k)]
    alone = copy.deepcopy(reqs)

    def bits(pair: Any) -> list[bytes | None]:
        return [None if a is None else a.tobytes() for a in pair]

    for _ in range(3):
        together = serve(reqs)
        single = [serve([r])[0] for r in alone]
        assert [_stance_bits(r.stance) for r in reqs] == [_stance_bits(r.stance) for r in alone]
        assert [bits(p) for p in together] == [bits(p) for p in single]  # angles now, ahead
