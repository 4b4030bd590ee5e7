"""The walk sequencer (frog_env.sequencer): orders, gates and trunk targets, pure numpy."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frog_env import sequencer as sq
from frog_env.constants import HIP_X, LEG_INDEX
from frog_env.cpg import GAIT_OFFSETS

LF, RF, LH, RH = (LEG_INDEX[leg] for leg in ("LF", "RF", "LH", "RH"))
CFG = sq.SequencerConfig()
LEVEL = np.asarray(HIP_X, dtype=np.float64)  # every foot under its hip, trunk at x = 0


def test_orders_of_the_walk_gaits() -> None:
    assert sq.walk_order(GAIT_OFFSETS["walk"]) == (RF, LH, RH, LF)  # the paper's
    assert sq.walk_order(GAIT_OFFSETS["crawl"]) == (RF, LH, LF, RH)
    assert sq.WALK_ORDER == (RF, LH, RH, LF)


def test_next_in_turn_and_support() -> None:
    swung = np.array([False, True, False, False])  # RF has swung
    assert sq.next_in_turn(swung, (RF, LH, LF, RH)) == LH
    assert sq.next_in_turn(np.ones(4, dtype=bool)) is None
    down = np.ones(4, dtype=bool)
    none = np.zeros(4, dtype=bool)
    assert sq.support_ready(LH, none, down)
    assert not sq.support_ready(LH, np.array([False, True, False, False]), down)
    assert not sq.support_ready(LH, none, np.array([True, True, True, False]))
    assert sq.support_ready(LH, none, np.array([True, True, False, True]))  # its own foot


def test_support_line_is_the_other_diagonal() -> None:
    feet = np.array([1.0, 0.8, -0.2, -0.4])
    assert sq.support_line(LH, feet) == pytest.approx(0.5 * (1.0 - 0.4))  # LF-RH edge
    assert sq.support_line(RF, feet) == pytest.approx(0.3)
    assert sq.support_line(LF, feet) == pytest.approx(0.5 * (0.8 - 0.2))  # RF-LH edge
    assert sq.backward_shift(RH, LF) and sq.backward_shift(LH, RF)
    assert not sq.backward_shift(LF, RH) and not sq.backward_shift(LH, LF)


def test_trunk_target_for_a_hind_and_a_fore_swing() -> None:
    bearing = np.ones(4, dtype=bool)
    needed = np.full(4, -1.0)  # no reach requirement
    target, cap = sq.trunk_target(LH, 0.0, 0.0, LEVEL, needed, bearing, CFG)
    assert target == pytest.approx(CFG.stability_margin) and cap == pytest.approx(CFG.back_reach)
    target, cap = sq.trunk_target(LF, 0.0, 0.0, LEVEL, needed, bearing, CFG)
    assert target == -1.0 and cap == pytest.approx(-CFG.stability_margin)
    # A stride needs the trunk forward: reach wins over the fore-leg cap ...
    needed[LF] = 0.15
    target, cap = sq.trunk_target(LF, 0.0, 0.0, LEVEL, needed, bearing, CFG)
    assert target == pytest.approx(0.15) and cap == pytest.approx(0.15)
    # ... but never beyond what the bearing feet allow.
    needed[LF] = 0.5
    target, _ = sq.trunk_target(LF, 0.0, 0.0, LEVEL, needed, bearing, CFG)
    assert target == pytest.approx(CFG.back_reach)


def test_trunk_speed_closes_the_gap_and_halts_at_the_cap() -> None:
    assert sq.walk_trunk_speed(0.05, 0.0, 0.1, 1.0, CFG) == pytest.approx(0.2)
    assert sq.walk_trunk_speed(0.3, 0.0, 0.0, 1.0, CFG) == pytest.approx(0.3)  # nominal
    assert sq.walk_trunk_speed(0.3, 0.0, 0.0, -0.01, CFG) == 0.0
    assert sq.trunk_speed(0.0, 5.0, CFG) == CFG.max_trunk_speed


def test_choose_order_prefers_the_crawl_and_puts_a_long_stride_last() -> None:
    # Level feet, every leg steps 0.1: the crawl order has no excess and no backward shift.
    assert sq.choose_order(LEVEL, LEVEL + 0.1, (RF, LH, LF, RH), None, CFG) == (RF, LH, LF, RH)
    # LF, 5 cm ahead, strides 0.45 m while the others step 0.2 m: swinging before RH it
    # would land 0.5 m ahead of RH's foot in trunk terms (the limit is 0.45 m), so LF goes
    # after RH has come forward.
    feet = LEVEL.copy()
    feet[LF] += 0.05
    new = LEVEL + 0.2
    new[LF] = feet[LF] + 0.45
    order = sq.choose_order(feet, new, (RF, LH, LF, RH), None, CFG)
    assert order.index(LF) == 3
    assert sq.spread_excess(order, feet - LEVEL, new - LEVEL, CFG) == 0.0


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.floats(-0.2, 0.2), min_size=4, max_size=4),
    st.lists(st.floats(0.0, 0.45), min_size=4, max_size=4),
)
def test_choose_order_is_a_permutation_no_worse_than_the_crawl(
    offsets: list[float], steps: list[float]
) -> None:
    feet = LEVEL + np.array(offsets)
    new = feet + np.array(steps)
    crawl = (RF, LH, LF, RH)
    order = sq.choose_order(feet, new, crawl, None, CFG)
    assert sorted(order) == [0, 1, 2, 3]
    p_old, p_new = feet - LEVEL, new - LEVEL
    assert round(sq.spread_excess(order, p_old, p_new, CFG), 2) <= round(
        sq.spread_excess(crawl, p_old, p_new, CFG), 2
    )


def test_config_validation() -> None:
    with pytest.raises(ValueError, match="landing_reach"):
        dataclasses.replace(CFG, landing_reach=-0.1)
    with pytest.raises(ValueError, match="max_hold"):
        dataclasses.replace(CFG, max_hold=float("nan"))
