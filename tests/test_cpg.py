"""Unit and property tests of the Hopf-oscillator CPG (paper eqs 1-4)."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frog_env.constants import LEG_INDEX, LEGS
from frog_env.cpg import (
    CPG,
    GAIT_OFFSETS,
    CPGConfig,
    crossings,
    derivative,
    frequency,
    integrate,
    limit_cycle_state,
    locked_radius,
    normalised,
    peek_together,
    phase_differences,
    phases,
    radius,
    rk4_step,
    step_together,
)

DT = 0.002


def rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def reference_derivative(state: np.ndarray, theta: np.ndarray, cfg: CPGConfig) -> np.ndarray:
    """Eqs 1-4 written out leg by leg, as in the paper."""
    out = np.zeros_like(state)
    for i in range(4):
        x, y = state[i]
        r2 = x * x + y * y
        omega = cfg.omega_stance / (math.exp(-cfg.b * y) + 1) + cfg.omega_swing / (
            math.exp(cfg.b * y) + 1
        )
        cx = sum(
            cfg.coupling
            * (math.cos(theta[i, j]) * state[j, 0] - math.sin(theta[i, j]) * state[j, 1])
            for j in range(4)
            if j != i
        )
        cy = sum(
            cfg.coupling
            * (math.sin(theta[i, j]) * state[j, 0] + math.cos(theta[i, j]) * state[j, 1])
            for j in range(4)
            if j != i
        )
        out[i] = (
            cfg.alpha * (cfg.mu - r2) * x - omega * y + cx,
            cfg.alpha * (cfg.mu - r2) * y + omega * x + cy,
        )
    return out


def run(cpg: CPG, duration: float, dt: float = DT) -> tuple[list[list[float]], list[list[float]]]:
    """Step ``cpg`` for ``duration`` s; times (s) of stance-start and swing-start events per leg."""
    stance: list[list[float]] = [[] for _ in LEGS]
    swing: list[list[float]] = [[] for _ in LEGS]
    for _ in range(round(duration / dt)):
        cpg.step(dt)
        for i in np.flatnonzero(cpg.last_events[0]):
            stance[i].append(cpg.time)
        for i in np.flatnonzero(cpg.last_events[1]):
            swing[i].append(cpg.time)
    return stance, swing


def measured_offsets(stance: list[list[float]]) -> np.ndarray:
    """Time offsets (cycles of RF's measured period) of each leg's last touchdown behind RF's."""
    rf = stance[LEG_INDEX["RF"]]
    period = rf[-1] - rf[-2]
    return np.array([((ev[-1] - rf[-1]) / period) % 1.0 for ev in stance])


def circular_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = np.mod(np.asarray(a) - np.asarray(b), 1.0)
    return np.minimum(d, 1.0 - d)


def perturbed(gait: str, seed: int) -> np.ndarray:
    """An off-cycle state far from ``gait``'s lock: random radii and phases."""
    rng = np.random.default_rng(seed)
    phi = rng.uniform(0, 2 * np.pi, 4)
    r = rng.uniform(0.3, 1.8, 4)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi)])


# --- configuration ------------------------------------------------------------------------


def test_default_config_timing() -> None:
    cfg = CPGConfig()
    assert cfg.period == pytest.approx(0.8)
    assert cfg.duty_factor == pytest.approx(0.75)
    assert cfg.mu == 1.0


def test_from_timing_inverts_period_and_duty() -> None:
    cfg = CPGConfig.from_timing(1.2, 0.6, coupling=1.0)
    assert cfg.period == pytest.approx(1.2)
    assert cfg.duty_factor == pytest.approx(0.6)
    assert cfg.coupling == 1.0
    with pytest.raises(ValueError, match="duty_factor"):
        CPGConfig.from_timing(1.0, 1.0)


@pytest.mark.parametrize("field", ["alpha", "mu", "b", "omega_stance", "omega_swing", "coupling"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_config_rejects_bad_values(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        CPGConfig(**{field: value})


def test_config_is_frozen_and_replaceable() -> None:
    cfg = CPGConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.alpha = 1.0  # type: ignore[misc]
    assert dataclasses.replace(cfg, omega_swing=10.0).omega_swing == 10.0


# --- gaits and phase convention -----------------------------------------------------------


def test_gait_offsets_follow_the_paper() -> None:
    walk = dict(zip(LEGS, GAIT_OFFSETS["walk"], strict=True))
    assert [walk[leg] for leg in ("RF", "LH", "RH", "LF")] == [0.0, 0.25, 0.5, 0.75]
    trot = dict(zip(LEGS, GAIT_OFFSETS["trot"], strict=True))
    assert trot["RF"] == trot["LH"] == 0.0 and trot["RH"] == trot["LF"] == 0.5
    assert set(GAIT_OFFSETS) == {"walk", "crawl", "trot", "pace", "bound"}
    # Extension: the lateral-sequence walk RF -> LH -> LF -> RH.
    crawl = dict(zip(LEGS, GAIT_OFFSETS["crawl"], strict=True))
    assert [crawl[leg] for leg in ("RF", "LH", "LF", "RH")] == [0.0, 0.25, 0.5, 0.75]


@pytest.mark.parametrize("gait", sorted(GAIT_OFFSETS))
def test_limit_cycle_state_satisfies_theta(gait: str) -> None:
    offsets = GAIT_OFFSETS[gait]
    theta = phase_differences(offsets)
    state = limit_cycle_state(offsets, phase0=0.3)
    np.testing.assert_allclose(radius(state), 1.0)
    np.testing.assert_allclose(np.diag(theta), 0.0)
    np.testing.assert_allclose(theta, -theta.T)
    for i in range(4):
        for j in range(4):
            np.testing.assert_allclose(state[i], rotation(theta[i, j]) @ state[j], atol=1e-12)


def test_later_leg_has_smaller_phase() -> None:
    state = limit_cycle_state(GAIT_OFFSETS["walk"], phase0=2.0)
    phi = phases(state)
    rf, lh = LEG_INDEX["RF"], LEG_INDEX["LH"]
    assert phi[rf] - phi[lh] == pytest.approx(np.pi / 2)


def test_phases_range_and_zero_at_touchdown() -> None:
    state = limit_cycle_state((0.0, 0.25, 0.5, 0.75))
    phi = phases(state)
    assert np.all((phi >= 0) & (phi < 2 * np.pi))
    np.testing.assert_allclose(phi, [0.0, 1.5 * np.pi, np.pi, 0.5 * np.pi], atol=1e-12)


# --- eqs 1-4 ------------------------------------------------------------------------------


def test_frequency_switches_between_stance_and_swing() -> None:
    cfg = CPGConfig()
    w = frequency(np.array([1.0, -1.0, 0.0, 1e6, -1e6]), cfg)
    assert np.all(np.isfinite(w))
    assert w[0] == pytest.approx(cfg.omega_stance, rel=1e-9)
    assert w[1] == pytest.approx(cfg.omega_swing, rel=1e-9)
    assert w[2] == pytest.approx(0.5 * (cfg.omega_stance + cfg.omega_swing))
    assert w[3] == cfg.omega_stance and w[4] == cfg.omega_swing


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(-2, 2), min_size=8, max_size=8),
    st.sampled_from(sorted(GAIT_OFFSETS)),
    st.floats(0.1, 5.0),
)
def test_derivative_matches_equations(values: list[float], gait: str, coupling: float) -> None:
    cfg = CPGConfig(coupling=coupling)
    state = np.array(values).reshape(4, 2)
    theta = phase_differences(GAIT_OFFSETS[gait])
    np.testing.assert_allclose(
        derivative(state, theta, cfg), reference_derivative(state, theta, cfg), atol=1e-9
    )


def separate_equations(state: np.ndarray, theta: np.ndarray, cfg: CPGConfig) -> np.ndarray:
    """Eqs 1 and 2 vectorised one at a time (the implementation before the stacked one)."""
    x, y = state[:, 0], state[:, 1]
    growth = cfg.alpha * (cfg.mu - (x * x + y * y))
    omega = frequency(y, cfg)
    gain = cfg.coupling * (1.0 - np.eye(4))
    cos, sin = np.cos(theta), np.sin(theta)
    couple_x = np.sum(gain * (cos * x[None, :] - sin * y[None, :]), axis=1)
    couple_y = np.sum(gain * (sin * x[None, :] + cos * y[None, :]), axis=1)
    return np.column_stack([growth * x - omega * y + couple_x, growth * y + omega * x + couple_y])


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.floats(-2, 2), min_size=8, max_size=8),
    st.sampled_from(sorted(GAIT_OFFSETS)),
    st.floats(0.1, 5.0),
)
def test_derivative_is_bit_identical_to_the_separate_equations(
    values: list[float], gait: str, coupling: float
) -> None:
    """The stacked derivative does each element's floating-point operations in the same
    order: results (published figures) do not move by a rounding error, which in this
    chaotic system would flip episode outcomes."""
    cfg = CPGConfig(coupling=coupling)
    state = np.array(values).reshape(4, 2)
    theta = phase_differences(GAIT_OFFSETS[gait])
    np.testing.assert_array_equal(
        derivative(state, theta, cfg), separate_equations(state, theta, cfg)
    )


def test_uncoupled_unit_circle_turns_counter_clockwise() -> None:
    cfg = CPGConfig(coupling=1e-12)
    state = limit_cycle_state((0.0, 0.25, 0.5, 0.75))
    d = derivative(state, np.zeros((4, 4)), cfg)
    omega = frequency(state[:, 1], cfg)
    expected = omega[:, None] * np.column_stack([-state[:, 1], state[:, 0]])
    np.testing.assert_allclose(d, expected, atol=1e-9)
    # Stance (y > 0): x decreases, the hip sweeps back.
    stance = state[:, 1] > 0.5
    assert np.all(d[stance, 0] < 0)


def test_integrate_equals_repeated_rk4() -> None:
    cfg = CPGConfig()
    theta = phase_differences(GAIT_OFFSETS["walk"])
    s0 = perturbed("walk", 1)
    s = s0
    for _ in range(5):
        s = rk4_step(s, theta, cfg, 0.001)
    np.testing.assert_allclose(integrate(s0, theta, cfg, 0.005, substeps=5), s, rtol=1e-12)
    with pytest.raises(ValueError, match="substeps"):
        integrate(s0, theta, cfg, 0.005, substeps=0)


@pytest.mark.parametrize("r0", [0.2, 0.6, 1.5, 2.5])
def test_amplitude_converges_to_unit_circle(r0: float) -> None:
    """Eqs 1-3 with mu = 1: r -> 1 from off-cycle starts (uncoupled: exactly sqrt(mu))."""
    theta = phase_differences(GAIT_OFFSETS["trot"])
    state = r0 * limit_cycle_state(GAIT_OFFSETS["trot"])
    uncoupled = integrate(state, theta, CPGConfig(coupling=1e-12), 2.0, substeps=1000)
    np.testing.assert_allclose(radius(uncoupled), 1.0, atol=1e-6)
    cfg = CPGConfig()
    coupled = integrate(state, theta, cfg, 2.0, substeps=1000)
    np.testing.assert_allclose(radius(coupled), locked_radius(cfg), rtol=0.01)
    np.testing.assert_allclose(radius(coupled), 1.0, rtol=0.02)
    np.testing.assert_allclose(radius(normalised(coupled)), 1.0)


# --- gaits, period and events -------------------------------------------------------------


@pytest.mark.parametrize("gait", ["trot", "walk"])
@pytest.mark.parametrize("seed", [0, 1])
def test_converges_to_commanded_offsets(gait: str, seed: int) -> None:
    """From a random off-cycle start the touchdown times lock to the gait's offsets.

    The commanded time offsets are a symmetric solution of eqs 1-2 even with
    omega_stance != omega_swing; 0.01 cycle allows for the 2 ms event resolution.
    """
    cpg = CPG(CPGConfig(), gait)
    cpg.state = perturbed(gait, seed)
    stance, _ = run(cpg, 8.0)
    err = circular_error(measured_offsets(stance), GAIT_OFFSETS[gait])
    assert np.all(err < 0.01), err


@pytest.mark.parametrize("gait", sorted(GAIT_OFFSETS))
def test_equal_omegas_lock_phase_differences_exactly(gait: str) -> None:
    cfg = CPGConfig(omega_stance=2 * np.pi / 0.8, omega_swing=2 * np.pi / 0.8)
    theta = phase_differences(GAIT_OFFSETS[gait])
    state = integrate(perturbed(gait, 3), theta, cfg, 6.0, substeps=1200)
    phi = phases(state)
    diff = np.mod(phi[:, None] - phi[None, :] - theta + np.pi, 2 * np.pi) - np.pi
    np.testing.assert_allclose(diff, 0.0, atol=1e-3)


@pytest.mark.parametrize(
    "cfg",
    [CPGConfig(), CPGConfig.from_timing(1.0, 0.6), CPGConfig.from_timing(0.6, 0.5)],
    ids=["default", "T1.0-beta0.6", "T0.6-beta0.5"],
)
def test_period_matches_formula(cfg: CPGConfig) -> None:
    """T = pi/omega_swing + pi/omega_stance (paper sec. II-A), within 2 %."""
    cpg = CPG(cfg, "trot")
    stance, swing = run(cpg, 4.0 + 4 * cfg.period)
    for leg in range(4):
        periods = np.diff(stance[leg][-4:])
        np.testing.assert_allclose(periods, cfg.period, rtol=0.02)
        # Stance lasts from touchdown to the next lift-off: duty factor within 3 %.
        lift = next(t for t in swing[leg] if t > stance[leg][-2])
        assert (lift - stance[leg][-2]) / cfg.period == pytest.approx(cfg.duty_factor, rel=0.03)


def test_events_once_per_cycle_and_alternating() -> None:
    cpg = CPG(CPGConfig(), "walk")
    duration = 10 * cpg.cfg.period
    stance, swing = run(cpg, duration, dt=0.01)
    for leg in range(4):
        assert len(stance[leg]) in (9, 10, 11) and len(swing[leg]) in (9, 10, 11)
        merged = sorted([(t, "st") for t in stance[leg]] + [(t, "sw") for t in swing[leg]])
        kinds = [k for _, k in merged]
        assert all(a != b for a, b in itertools.pairwise(kinds)), leg


def test_crossings_detect_sign_changes_only_at_the_right_side() -> None:
    before = np.array([[0.99, -0.05], [-0.99, 0.05], [-0.99, -0.05], [0.99, 0.05]])
    after = np.array([[0.99, 0.05], [-0.99, -0.05], [-0.99, 0.05], [0.99, -0.05]])
    stance, swing = crossings(before, after)
    assert stance.tolist() == [True, False, False, False]
    assert swing.tolist() == [False, True, False, False]


def test_initial_state_raises_no_event() -> None:
    cpg = CPG(CPGConfig(), "trot")
    cpg.step(0.001)
    assert not cpg.last_events[0].any() and not cpg.last_events[1].any()


def test_gait_switch_is_smooth_and_converges() -> None:
    """set_gait changes theta only; the state moves continuously to the new lock."""
    cpg = CPG(CPGConfig(), "trot")
    run(cpg, 2.0)
    before = cpg.state.copy()
    cpg.set_gait("walk")
    assert cpg.gait == "walk"
    np.testing.assert_array_equal(cpg.state, before)
    dt = 0.005
    bound = (cpg.cfg.omega_swing + 3 * cpg.cfg.coupling) * dt * 1.1
    jumps = []
    for _ in range(round(1.0 / dt)):
        old = cpg.state.copy()
        cpg.step(dt)
        jumps.append(np.max(np.linalg.norm(cpg.state - old, axis=1)))
    assert max(jumps) < bound
    stance, _ = run(cpg, 6.0)
    err = circular_error(measured_offsets(stance), GAIT_OFFSETS["walk"])
    assert np.all(err < 0.01), err


def test_set_config_changes_frequency() -> None:
    cpg = CPG(CPGConfig(), "trot")
    run(cpg, 1.0)
    # Coupling scaled with the frequency (K T constant), as docs/paper-mapping recommends.
    slow = CPGConfig.from_timing(1.2, 0.75, coupling=0.5 * 0.8 / 1.2)
    cpg.set_config(slow)
    stance, _ = run(cpg, 6.0)
    np.testing.assert_allclose(np.diff(stance[0][-3:]), 1.2, rtol=0.02)


def test_cpg_rejects_unknown_gait_and_bad_dt() -> None:
    with pytest.raises(ValueError, match="gallop"):
        CPG(CPGConfig(), "gallop")
    cpg = CPG()
    with pytest.raises(ValueError, match="gallop"):
        cpg.set_gait("gallop")
    assert cpg.gait == "trot"
    with pytest.raises(ValueError, match="dt"):
        cpg.step(0.0)


def test_substeps_record_events_of_every_substep() -> None:
    """A leg one substep before touchdown: the event is reported for the whole step."""
    a, b = CPG(CPGConfig(), "trot", phase0=-0.01), CPG(CPGConfig(), "trot", phase0=-0.01)
    a.step(0.02, substeps=4)
    b.step(0.02)
    np.testing.assert_array_equal(a.last_events[0], b.last_events[0])
    assert a.last_events[0][LEG_INDEX["RF"]]


def test_cpg_step_and_peek_follow_gait_and_config_changes() -> None:
    """The cached coupling terms are those of the current theta and cfg: after set_gait and
    set_config, step and peek equal the free functions on the new values, bit for bit."""
    cpg = CPG(CPGConfig(), gait="trot", phase0=0.3)
    with pytest.raises(ValueError):
        cpg.theta[0, 1] = 1.0  # read-only: the cache cannot go stale in place
    for change in (
        lambda: None,
        lambda: cpg.set_gait("walk"),
        lambda: cpg.set_config(CPGConfig(coupling=2.0)),
    ):
        change()
        before = cpg.state.copy()
        np.testing.assert_array_equal(cpg.peek(0.002), rk4_step(before, cpg.theta, cpg.cfg, 0.002))
        np.testing.assert_array_equal(cpg.state, before)  # peek changes nothing
        after = cpg.step(0.01, substeps=5)
        np.testing.assert_array_equal(after, integrate(before, cpg.theta, cpg.cfg, 0.01, 5))


cpg_specs = st.lists(
    st.tuples(
        st.sampled_from(sorted(GAIT_OFFSETS)),
        st.sampled_from([0.6, 0.8, 1.2]),  # period (s): a few configs, shared by some CPGs
        st.sampled_from([0.5, 2.0]),  # coupling gain K (1/s)
        st.floats(0.0, 2 * math.pi),
        st.floats(0.7, 1.3),
        st.lists(st.sampled_from([0.0, 0.0, 1.5, -2.0]), min_size=4, max_size=4),
    ),
    min_size=1,
    max_size=9,
)


def _cpgs(specs: list) -> list[CPG]:
    out = []
    configs = {
        (p, k): CPGConfig.from_timing(p, 0.75, coupling=k)
        for p in (0.6, 0.8, 1.2)
        for k in (0.5, 2.0)
    }
    for gait, period, coupling, phase0, scale, rate in specs:
        cpg = CPG(configs[period, coupling], gait, phase0=phase0)
        cpg.state = cpg.state * scale
        cpg.phase_rate = np.array(rate)
        out.append(cpg)
    return out


@settings(max_examples=40, deadline=None)
@given(cpg_specs, st.integers(1, 5))
def test_stepping_together_is_stepping_alone_bit_for_bit(specs: list, substeps: int) -> None:
    """CPGs of mixed gaits, configs, radii and phase rates stepped (and peeked) as one batch
    end in exactly the states and events each has stepped on its own."""
    together, alone = _cpgs(specs), _cpgs(specs)
    for _ in range(12):
        step_together(together, 0.02, substeps)
        for cpg in alone:
            cpg.step(0.02, substeps)
        ahead = peek_together(together, 0.02)
        for a, b, p in zip(together, alone, ahead, strict=True):
            assert a.state.tobytes() == b.state.tobytes()
            assert p.tobytes() == b.peek(0.02).tobytes()
            for got, want in zip(a.last_events, b.last_events, strict=True):
                np.testing.assert_array_equal(got, want)
            assert a.time == b.time


def test_no_cpgs_step_and_peek_to_nothing() -> None:
    step_together([], 0.02, 4)
    assert peek_together([], 0.02) == []


def test_step_together_checks_its_arguments_once() -> None:
    cpgs = [CPG(), CPG()]
    with pytest.raises(ValueError, match="dt must be finite and > 0, got nan"):
        step_together(cpgs, float("nan"))
    with pytest.raises(ValueError, match="substeps must be >= 1, got 0"):
        step_together(cpgs, 0.02, 0)
    assert all(c.time == 0.0 for c in cpgs)
