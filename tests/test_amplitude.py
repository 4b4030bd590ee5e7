"""Motion amplitude adjustment (eqs 5-8) against hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frog_env.amplitude import (
    AmplitudeConfig,
    Amplitudes,
    adjust,
    adjust_hip_displacement,
    hip_displacement,
    hip_signal,
    saturate,
    step_length,
    switched_amplitude,
)

CFG = AmplitudeConfig(leg_length=0.75)


def test_eq5_switches_between_the_two_amplitudes() -> None:
    # x = +1 selects theta+, x = -1 selects theta-, x = 0 is their mean.
    assert switched_amplitude(1.0, 0.3, 0.1, 200.0) == pytest.approx(0.3)
    assert switched_amplitude(-1.0, 0.3, 0.1, 200.0) == pytest.approx(0.1)
    assert switched_amplitude(0.0, 0.3, 0.1, 200.0) == pytest.approx(0.2)


def test_hip_signal_reaches_plus_and_minus_amplitudes() -> None:
    amps = Amplitudes(np.full(4, 0.2), np.full(4, 0.1))
    assert hip_signal(np.ones(4), amps, CFG) == pytest.approx(np.full(4, 0.2), abs=1e-6)
    assert hip_signal(-np.ones(4), amps, CFG) == pytest.approx(np.full(4, -0.1), abs=1e-6)


def test_eqs_6_7_reproduce_planned_S_and_H() -> None:
    prev = Amplitudes(np.full(4, 0.12), np.full(4, 0.12))
    S = np.array([0.20, 0.25, 0.15, 0.20])
    amps = adjust(0.18, S, prev, CFG)
    # eq. 6: every leg's hip displacement equals the (rule-adjusted) H.
    assert hip_displacement(amps, prev, CFG) == pytest.approx(np.full(4, 0.18))
    # eq. 7: each leg's swing covers its planned step.
    assert step_length(amps, CFG) == pytest.approx(S)
    assert not amps.clipped.any()


def test_H_rules() -> None:
    standstill = Amplitudes.zeros()
    assert adjust_hip_displacement(0.2, standstill, CFG) == pytest.approx(0.1)
    prev = Amplitudes(np.array([0.3, 0.1, 0.1, 0.1]), np.zeros(4))
    floor = 0.75 * np.sin(0.3)
    assert adjust_hip_displacement(0.05, prev, CFG) == pytest.approx(floor)
    assert adjust_hip_displacement(0.5, prev, CFG) == pytest.approx(0.5)


def test_short_step_sets_theta_plus_zero_and_u() -> None:
    prev = Amplitudes(np.full(4, 0.12), np.full(4, 0.12))
    S = np.array([0.2, 0.2, 0.2, 0.01])
    amps = adjust(0.18, S, prev, CFG)
    assert amps.theta_plus[3] == 0.0
    assert amps.u[3] == pytest.approx(0.75 * np.sin(amps.theta_minus[3]) - 0.01)
    assert step_length(amps, CFG)[3] == pytest.approx(0.01)


def test_eq8_is_a_ceiling_at_minus_u() -> None:
    x = np.linspace(-0.3, 0.3, 61)
    out = saturate(x, 0.1, 400.0)
    assert np.all(out <= -0.1 + 1e-3)
    assert out[0] == pytest.approx(-0.3, abs=1e-6)


def test_large_requests_are_clipped_and_reported() -> None:
    amps = adjust(0.6, np.full(4, 0.9), Amplitudes.zeros(), CFG)
    assert amps.clipped.all()
    assert np.all(amps.theta_plus <= 0.4 + 1e-12)
    assert np.all(amps.theta_minus <= 0.4 + 1e-12)


def test_bad_config_names_the_field() -> None:
    with pytest.raises(ValueError, match="leg_length"):
        AmplitudeConfig(leg_length=float("nan"))


@settings(max_examples=60, deadline=None)
@given(
    H=st.floats(0.02, 0.25),
    S=st.lists(st.floats(0.0, 0.3), min_size=4, max_size=4),
    prev=st.floats(0.0, 0.2),
)
def test_eq7_holds_whenever_nothing_is_clipped(H: float, S: list[float], prev: float) -> None:
    p = Amplitudes(np.full(4, prev), np.full(4, prev))
    amps = adjust(H, np.array(S), p, CFG)
    ok = ~amps.clipped
    assert step_length(amps, CFG)[ok] == pytest.approx(np.array(S)[ok], abs=1e-9)
