"""Unit and property tests of the gait planner (paper Algorithm 1), hand-computed cases."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from frog_env import intervals
from frog_env.constants import HIP_X, LEG_INDEX, LEG_TRACK, LEGS
from frog_env.planner import (
    SQUEEZE_SLACK,
    Plan,
    PlannerConfig,
    blind_plan,
    edge_steps,
    initial_progress,
    lags,
    nearest_available_sq,
    plan_period,
    planning_intervals,
    stride_step,
)

ORIGINS = np.array(HIP_X)
EMPTY = np.zeros((0, 2))
FREE = (EMPTY, EMPTY)
CFG = PlannerConfig(
    support_spread=None,
    edge_clearance=0.0,
    early_stop=False,
    split_long_posture=False,
    squeeze_margin=None,
)
"""Algorithm 1 as the paper states it: the hand-computed cases below check exactly that. The
five planner extensions (on by default) are tested on their own further down."""
DEFAULT = PlannerConfig()
LF, RF, LH, RH = (LEG_INDEX[leg] for leg in ("LF", "RF", "LH", "RH"))


def left(*strips: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """A map with forbidden strips (world x, m) on the left track only."""
    return intervals.merge(np.array(strips)), EMPTY


def run_plans(forbidden: tuple[np.ndarray, np.ndarray], periods: int) -> list[Plan]:
    """Plan ``periods`` periods from the initial stance, feeding each plan's progress back."""
    progress = initial_progress()
    plans = []
    for _ in range(periods):
        plan = plan_period(progress, ORIGINS, forbidden, CFG)
        plans.append(plan)
        if plan.stop:
            break
        progress = plan.progress
    return plans


# --- configuration ------------------------------------------------------------------------


def test_default_config_matches_paper() -> None:
    assert DEFAULT.support_spread is not None and DEFAULT.edge_clearance > 0  # extensions on
    assert DEFAULT.early_stop and DEFAULT.split_long_posture
    assert DEFAULT.squeeze_margin is not None
    paper = dataclasses.replace(
        DEFAULT,
        support_spread=None,
        edge_clearance=0.0,
        early_stop=False,
        split_long_posture=False,
        squeeze_margin=None,
    )
    assert paper == CFG
    assert (CFG.step_length, CFG.max_step, CFG.leg_length) == (0.20, 0.45, 0.75)
    assert CFG.max_hip_amplitude == 0.4 and CFG.search_factor == 1.2
    assert CFG.max_reach == pytest.approx(2 * 0.75 * math.sin(0.4))
    assert CFG.max_reach > CFG.max_step  # the hip bound never binds with the defaults
    assert CFG.unreachable_step == pytest.approx(0.54)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"step_length": 0.0}, "step_length"),
        ({"max_step": math.nan}, "max_step"),
        ({"leg_length": -1.0}, "leg_length"),
        ({"margin": -0.01}, "margin"),
        ({"squeeze_margin": -0.01}, "squeeze_margin"),
        ({"squeeze_margin": 0.06}, "squeeze_margin"),
        ({"squeeze_margin": math.nan}, "squeeze_margin"),
        ({"search_factor": 1.0}, "search_factor"),
        ({"max_hip_amplitude": 2.0}, "max_hip_amplitude"),
        ({"step_length": 0.45}, "step_length"),
        ({"max_step": 0.6}, "max_step"),
        ({"max_hip_amplitude": 0.2}, "max_step"),
    ],
)
def test_config_validation(changes: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(CFG, **changes)


def test_input_validation() -> None:
    with pytest.raises(ValueError, match="progress_prev"):
        plan_period(np.zeros(3), ORIGINS, FREE, CFG)
    with pytest.raises(ValueError, match="origins"):
        plan_period(initial_progress(), [0, 0, 0, math.inf], FREE, CFG)
    with pytest.raises(ValueError, match="per track"):
        plan_period(initial_progress(), ORIGINS, (EMPTY,), CFG)  # type: ignore[arg-type]


# --- helpers of lines 13-14 and 24-30 ------------------------------------------------------


def test_lags_line_13() -> None:
    np.testing.assert_allclose(lags([0.1, 0.4, 0.0, 0.4]), [0.3, 0.0, 0.4, 0.0])


def test_lags_ignore_rounding() -> None:
    """(R - L) + L may differ from R by an ulp; such feet are still level (trot next)."""
    progress = np.array([0.1 + 0.2, 0.3, 0.3 + 1e-12, 0.3])
    np.testing.assert_array_equal(lags(progress), 0.0)
    assert plan_period(progress, ORIGINS, FREE, CFG).gait == "trot"


def test_nearest_available_sq_line_14() -> None:
    blocked = np.array([[0.1, 0.3]])
    assert nearest_available_sq(blocked, 0.0, 0.3, CFG) == 0.0  # edge is free
    assert nearest_available_sq(blocked, 0.0, 0.5, CFG) == 0.0
    assert nearest_available_sq(blocked, 0.0, 0.25, CFG) == pytest.approx(0.05**2)
    assert nearest_available_sq(np.array([[-1.0, 2.0]]), 0.0, 0.2, CFG) == math.inf


def test_edge_steps_clamp_and_full_map() -> None:
    assert edge_steps(np.array([[0.05, 0.35]]), 0.0, 0.2) == pytest.approx((0.05, 0.35))
    # Foot inside the inflated interval: O1 clamped to 0; far edge beyond the search area.
    assert edge_steps(np.array([[-0.02, 1.5]]), 0.0, 0.2) == pytest.approx((0.0, 1.5))


@pytest.mark.parametrize(
    ("o1", "o2", "step"),
    [
        (0.05, 0.35, 0.35),  # line 28: both reachable, stride over
        (0.0, 0.30, 0.30),  # line 28: foot at the near edge, stride over
        (0.05, 0.80, 0.05),  # line 26: A_max between the edges, stop short
        (0.0, 0.80, 0.54),  # line 30: at the edge of a long strip, unreachable
        (0.50, 0.90, 0.54),  # line 30: near edge already beyond A_max
        (0.10, 0.45, 0.10),  # line 26: (A_max - O2) = 0 counts as "between"
    ],
)
def test_stride_step_lines_25_30(o1: float, o2: float, step: float) -> None:
    assert stride_step(o1, o2, CFG) == pytest.approx(step)


# --- hand-computed periods ----------------------------------------------------------------


def test_trots_on_free_ground() -> None:
    plan = plan_period(initial_progress(), ORIGINS, FREE, CFG)
    assert plan.gait == "trot" and not plan.stop
    np.testing.assert_allclose(plan.steps, 0.2)
    assert plan.hip_displacement == pytest.approx(0.2)
    np.testing.assert_allclose(plan.progress, 0.2)
    np.testing.assert_allclose(plan.footholds, ORIGINS + 0.2)
    np.testing.assert_array_equal(plan.N, 0.0)
    np.testing.assert_array_equal(plan.M, 0.0)


def test_trots_when_an_obstacle_does_not_impede() -> None:
    """An obstacle between the feet and the trot footholds does not force a walk."""
    plan = plan_period(initial_progress(), ORIGINS, left((0.51, 0.55)), CFG)
    # inflated [0.46, 0.60]; LF trot foothold 0.65 is free.
    assert plan.gait == "trot"


def test_walk_takes_far_boundary_of_strip() -> None:
    """Strip [0.55, 0.75] ahead of LF (origin 0.45): inflated [0.50, 0.80], O = (0.05, 0.35)."""
    plan = plan_period(initial_progress(), ORIGINS, left((0.55, 0.75)), CFG)
    assert plan.gait == "walk" and not plan.stop
    assert plan.steps[LF] == pytest.approx(0.75 + CFG.margin - 0.45)
    assert plan.footholds[LF] == pytest.approx(0.80)
    np.testing.assert_array_equal(plan.steps[[RF, LH, RH]], 0.0)  # line 21 with N = 0
    assert plan.hip_displacement == pytest.approx(0.35 / 4)
    assert plan.M[LF] == pytest.approx(0.15**2)  # ideal 0.2, nearest free 0.05 and 0.35
    assert "LF" in plan.reason


def test_posture_adjustment_after_stride_then_trot() -> None:
    plans = run_plans(left((0.55, 0.75)), 3)
    assert [p.gait for p in plans] == ["walk", "walk", "trot"]
    adjust = plans[1]
    np.testing.assert_allclose(adjust.N, [0.0, 0.35, 0.35, 0.35])
    np.testing.assert_allclose(adjust.steps, adjust.N)  # line 21: lagging legs step N_i
    np.testing.assert_allclose(adjust.progress, 0.35)  # feet level again
    assert "posture" in adjust.reason
    np.testing.assert_allclose(plans[2].steps, 0.2)


def test_hind_leg_strides_ditch_later() -> None:
    """The paper's sequence: walk (fore), walk (posture), trot, then LH strides the ditch."""
    plans = run_plans(left((0.55, 0.75)), 8)
    gaits = [p.gait for p in plans]
    assert gaits == ["walk", "walk", "trot", "trot", "trot", "walk", "walk", "trot"]
    # LH reaches the inflated edge 0.50 by trotting, then strides to the far edge 0.80.
    assert plans[4].footholds[LH] == pytest.approx(0.50)
    assert plans[5].steps[LH] == pytest.approx(0.30)
    assert plans[5].footholds[LH] == pytest.approx(0.80)


def test_stops_before_strip_longer_than_max_step() -> None:
    """Strip [0.55, 1.2]: inflated [0.50, 1.25]; LF steps to its near edge, then stops."""
    plans = run_plans(left((0.55, 1.20)), 5)
    assert [p.gait for p in plans] == ["walk", "stop"]
    assert plans[0].steps[LF] == pytest.approx(0.05)
    stop = plans[1]
    assert stop.stop
    np.testing.assert_array_equal(stop.steps, 0.0)
    assert stop.hip_displacement == 0.0
    np.testing.assert_array_equal(stop.progress, plans[0].progress)
    assert "LF" in stop.reason and "[0.500, 1.250]" in stop.reason


def test_stops_at_once_when_foot_is_at_long_strip() -> None:
    plan = plan_period(initial_progress(), ORIGINS, left((0.50, 1.50)), CFG)
    assert plan.stop and plan.gait == "stop"
    np.testing.assert_allclose(plan.footholds, ORIGINS)


def test_posture_target_forbidden_uses_stride_rule() -> None:
    """Interpretation: LH lags 0.3 m; L + N (world -0.15) is forbidden, L + A + N is free.

    Forbidden [-0.25, -0.10] -> inflated [-0.30, -0.05] -> LH frame [0.15, 0.40]:
    O = (0.15, 0.40), both < A_max, so LH strides to the far edge (world -0.05).
    """
    progress = np.array([0.3, 0.3, 0.0, 0.3])
    plan = plan_period(progress, ORIGINS, left((-0.25, -0.10)), CFG)
    assert plan.gait == "walk"
    assert plan.M[LH] == 0.0  # the literal line 21 would step LH into the strip
    assert plan.steps[LH] == pytest.approx(0.40)
    assert plan.footholds[LH] == pytest.approx(-0.05)
    np.testing.assert_array_equal(plan.steps[[LF, RF, RH]], 0.0)


def test_posture_ideal_beyond_search_area_counts_as_free() -> None:
    """N = 0.4: ideal L + A + N = 0.6 > L + 1.2 A_max = 0.54, free -> step N."""
    plan = plan_period(np.array([0.4, 0.4, 0.0, 0.0]), ORIGINS, FREE, CFG)
    assert plan.gait == "walk"
    np.testing.assert_allclose(plan.steps, [0.0, 0.0, 0.4, 0.4])


def test_stops_when_lag_exceeds_max_step() -> None:
    plan = plan_period(np.array([0.5, 0.5, 0.0, 0.0]), ORIGINS, FREE, CFG)
    assert plan.stop
    assert plan.reason.startswith("stop: LH")  # LH is visited before RH (PAPER_SEQUENCE)


def test_margin_moves_the_boundary_foothold() -> None:
    plan = plan_period(
        initial_progress(), ORIGINS, left((0.55, 0.75)), dataclasses.replace(CFG, margin=0.0)
    )
    assert plan.footholds[LF] == pytest.approx(0.75)


def test_right_track_is_used_for_right_legs() -> None:
    plan = plan_period(initial_progress(), ORIGINS, (EMPTY, np.array([[0.55, 0.75]])), CFG)
    assert plan.steps[RF] == pytest.approx(0.35)
    assert plan.steps[LF] == 0.0


def test_blind_plan_always_trots() -> None:
    plan = blind_plan(initial_progress(), ORIGINS, CFG)
    assert plan.gait == "trot"
    np.testing.assert_allclose(plan.steps, CFG.step_length)
    assert plan.hip_displacement == pytest.approx(CFG.step_length)
    np.testing.assert_allclose(blind_plan(plan.progress, ORIGINS).footholds, ORIGINS + 0.4)


def test_plan_arrays_are_read_only() -> None:
    plan = plan_period(initial_progress(), ORIGINS, FREE, CFG)
    for arr in (plan.steps, plan.progress, plan.footholds, plan.N, plan.M):
        with pytest.raises(ValueError):
            arr[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.gait = "walk"  # type: ignore[misc]


# --- properties on random maps ------------------------------------------------------------

strips = st.lists(
    st.tuples(st.floats(-1.0, 3.0), st.floats(0.02, 0.8)), min_size=0, max_size=5
).map(lambda rows: intervals.merge([(lo, lo + w) for lo, w in rows]))
maps = st.tuples(strips, strips)
progresses = st.lists(st.floats(0.0, 0.6), min_size=4, max_size=4).map(np.array)


def strictly_inside(
    forbidden: tuple[np.ndarray, np.ndarray], leg: int, x: float, margin: float = CFG.margin
) -> bool:
    """``x`` (world) inside an interval of the leg's track inflated by ``margin``, beyond
    rounding."""
    inflated = intervals.inflate(forbidden[LEG_TRACK[leg]], margin)
    return bool(np.any((inflated[:, 0] + 1e-9 < x) & (x < inflated[:, 1] - 1e-9)))


def feet_free(
    forbidden: tuple[np.ndarray, np.ndarray], world: np.ndarray, margin: float = CFG.margin
) -> bool:
    return not any(strictly_inside(forbidden, i, world[i], margin) for i in range(len(LEGS)))


def kept_margin(cfg: PlannerConfig) -> float:
    """The least clearance (m) ``cfg`` keeps from a forbidden interval: its margin, or the
    squeeze margin with the squeeze on."""
    return cfg.margin if cfg.squeeze_margin is None else cfg.squeeze_margin


@pytest.mark.parametrize("cfg", [CFG, DEFAULT], ids=["paper", "default"])
@settings(max_examples=300, deadline=None)
@given(forbidden=maps, progress=progresses)
def test_plan_properties(
    cfg: PlannerConfig, forbidden: tuple[np.ndarray, np.ndarray], progress: np.ndarray
) -> None:
    assume(feet_free(forbidden, ORIGINS + progress, kept_margin(cfg)))
    plan = plan_period(progress, ORIGINS, forbidden, cfg)
    again = plan_period(progress.copy(), ORIGINS, forbidden, cfg)
    for field in ("steps", "progress", "footholds", "N", "M"):
        np.testing.assert_array_equal(getattr(plan, field), getattr(again, field))
    assert (plan.gait, plan.reason, plan.hip_displacement) == (
        again.gait,
        again.reason,
        again.hip_displacement,
    )
    assert np.all(plan.steps >= 0)
    assert plan.hip_displacement == pytest.approx(float(np.mean(plan.steps)))
    np.testing.assert_allclose(plan.progress, progress + plan.steps)
    if plan.stop:
        np.testing.assert_array_equal(plan.steps, 0.0)
        return
    assert np.all(plan.steps <= cfg.max_step + 1e-9)  # LEVEL_TOLERANCE: rounding
    assert feet_free(forbidden, plan.footholds, kept_margin(cfg)), (plan.footholds, plan.reason)
    if plan.gait == "trot":
        np.testing.assert_allclose(plan.steps, cfg.step_length)


@settings(max_examples=100, deadline=None)
@given(progresses)
def test_posture_adjustment_levels_feet_on_free_ground(progress: np.ndarray) -> None:
    """Lines 19-21 then 16-18: after one posture walk (lags <= A_max) the robot trots."""
    first = plan_period(progress, ORIGINS, FREE, CFG)
    assume(not first.stop)
    second = plan_period(first.progress, ORIGINS, FREE, CFG)
    assert second.gait == "trot"


@settings(max_examples=60, deadline=None)
@given(maps)
def test_repeated_planning_never_lands_inside(forbidden: tuple[np.ndarray, np.ndarray]) -> None:
    """From the initial stance, every period's footholds are free until the plan stops."""
    assume(feet_free(forbidden, ORIGINS))
    progress = initial_progress()
    for _ in range(25):
        plan = plan_period(progress, ORIGINS, forbidden, CFG)
        if plan.stop:
            break
        assert feet_free(forbidden, plan.footholds), (plan.footholds, plan.reason)
        assert np.all(plan.progress >= progress)
        progress = plan.progress


# --- extensions ----------------------------------------------------------------------------

EARLY = dataclasses.replace(CFG, early_stop=True)


def same_plan_if_crossable(
    forbidden: tuple[np.ndarray, np.ndarray],
    plan: Plan,
    paper: Plan,
    limit: float = CFG.max_step,
) -> bool:
    """If every inflated interval of ``forbidden`` is shorter than ``limit`` (crossable:
    A_max by default), assert that an extension's ``plan`` is the paper's and return True;
    else return False."""
    longest = max(intervals.longest(intervals.inflate(t, CFG.margin)) for t in forbidden)
    if longest >= limit:
        return False
    assert (plan.gait, plan.reason) == (paper.gait, paper.reason)
    np.testing.assert_array_equal(plan.steps, paper.steps)
    return True


def test_early_stop_when_ideal_foothold_is_in_long_strip() -> None:
    """Strip [0.55, 1.2], inflated [0.50, 1.25]: LF's ideal foothold 0.65 is inside it and no
    stride crosses 0.75 m, so the robot stops now instead of stepping LF to the edge first
    (the paper's walk -> stop of ``test_stops_before_strip_longer_than_max_step``)."""
    plan = plan_period(initial_progress(), ORIGINS, left((0.55, 1.20)), EARLY)
    assert plan.stop and plan.gait == "stop"
    np.testing.assert_array_equal(plan.steps, 0.0)
    assert plan.reason.startswith("stop: LF") and "[0.500, 1.250]" in plan.reason


def test_early_stop_ignores_crossable_and_distant_strips() -> None:
    # Crossable (inflated 0.30 m < A_max): the paper's plan, a walk that strides it later.
    crossable = left((0.55, 0.75))
    plan = plan_period(initial_progress(), ORIGINS, crossable, EARLY)
    paper = plan_period(initial_progress(), ORIGINS, crossable, CFG)
    assert plan.gait == paper.gait == "walk"
    np.testing.assert_array_equal(plan.steps, paper.steps)
    # A long strip beyond every ideal foothold: trot on towards it.
    assert plan_period(initial_progress(), ORIGINS, left((0.80, 1.50)), EARLY).gait == "trot"


@settings(max_examples=200, deadline=None)
@given(forbidden=maps, progress=progresses)
def test_early_stop_only_changes_plans_at_uncrossable_strips(
    forbidden: tuple[np.ndarray, np.ndarray], progress: np.ndarray
) -> None:
    """On a map whose every inflated interval is crossable the early stop never acts; where
    it acts, the paper's plan would have walked a foot towards (or stopped at) that strip."""
    plan = plan_period(progress, ORIGINS, forbidden, EARLY)
    paper = plan_period(progress, ORIGINS, forbidden, CFG)
    if same_plan_if_crossable(forbidden, plan, paper):
        return
    if plan.stop and not paper.stop:
        assert paper.gait == "walk" and "cannot stride" in plan.reason


SPLIT = dataclasses.replace(CFG, split_long_posture=True)


def test_split_posture_steps_a_max_instead_of_stopping() -> None:
    """The hind feet lag 0.5 m > A_max on free ground: the paper stops
    (``test_stops_when_lag_exceeds_max_step``); split, they step A_max, then the 0.05 m
    left, then the robot trots."""
    plans = []
    progress = np.array([0.5, 0.5, 0.0, 0.0])
    for _ in range(3):
        plans.append(plan_period(progress, ORIGINS, FREE, SPLIT))
        progress = plans[-1].progress
    assert [p.gait for p in plans] == ["walk", "walk", "trot"]
    np.testing.assert_allclose(plans[0].steps, [0.0, 0.0, 0.45, 0.45])
    np.testing.assert_allclose(plans[1].steps, [0.0, 0.0, 0.05, 0.05])
    assert "posture" in plans[0].reason


def test_split_posture_stops_at_a_near_edge() -> None:
    """LH (origin -0.45) lags 0.5 m: its level foothold 0.05 and its ideal one 0.25 are free,
    its A_max foothold 0.0 lies in the strip [-0.06, -0.04], inflated [-0.11, 0.01]. It
    steps to the near edge, never into the strip."""
    plan = plan_period(np.array([0.5, 0.5, 0.0, 0.5]), ORIGINS, left((-0.06, -0.04)), SPLIT)
    assert plan.gait == "walk" and plan.M[LH] == 0.0
    assert plan.footholds[LH] == pytest.approx(-0.11)


@settings(max_examples=100, deadline=None)
@given(progresses)
# Found by hypothesis: RH is left 0.6 - 0.57 = 0.02999... behind (level), two periods
# later 0.8 - 0.77 = 0.03000...03 (not level) -- the same lag, classified by rounding.
@example(np.array([0.0, 0.0, 0.6, 0.12]))
def test_split_posture_never_stops_on_free_ground(progress: np.ndarray) -> None:
    """Whatever the lags, free ground never stops the split plan, every step is <= A_max,
    and the feet are level (a trot) within a few periods."""
    gaits = []
    for _ in range(4):
        plan = plan_period(progress, ORIGINS, FREE, SPLIT)
        assert not plan.stop and np.all(plan.steps <= CFG.max_step + 1e-9)
        gaits.append(plan.gait)
        progress = plan.progress
    assert gaits[-1] == "trot"


def test_support_steps_bring_the_other_feet_within_the_spread() -> None:
    """LF at the near edge of a strip strides 0.43 m; with the paper's steps (the others
    step their lag, 0.05 m) it lands 0.43 m ahead of them in trunk terms (foothold minus hip
    offset); the extension raises their steps so the spread is 0.41 m."""
    progress = np.array([0.05, 0.0, 0.0, 0.0])
    strip = left((0.55, 0.88))  # inflated [0.50, 0.93]
    paper = plan_period(progress, ORIGINS, strip, CFG)
    ext = plan_period(progress, ORIGINS, strip, dataclasses.replace(CFG, support_spread=0.41))
    assert paper.gait == ext.gait == "walk"
    assert ext.steps[LF] == paper.steps[LF] == pytest.approx(0.43)  # the blocked leg: edge
    np.testing.assert_allclose(paper.steps[[RF, LH, RH]], 0.05)
    p = ext.footholds - np.asarray(HIP_X)
    assert np.max(p) - np.min(p) == pytest.approx(0.41)
    np.testing.assert_allclose(ext.steps[[RF, LH, RH]], 0.07)


def test_support_steps_respect_a_trunk_floor_and_forbidden_areas() -> None:
    cfg = dataclasses.replace(CFG, support_spread=0.41)
    plan = plan_period(initial_progress(), ORIGINS, left((0.55, 0.75)), cfg, trunk_floor=0.1)
    p = plan.footholds - np.asarray(HIP_X)
    free = [i for i in range(4) if i != LF]
    assert np.all(p[free] >= 0.1 - 1e-12)
    # A raised foothold that would land in a forbidden area stops at its near edge.
    plan = plan_period(initial_progress(), ORIGINS, left((0.55, 0.75), (-0.40, -0.30)), cfg, 0.1)
    assert plan.footholds[LH] == pytest.approx(-0.40 - CFG.margin)


def test_edge_clearance_moves_edge_footholds_into_free_ground() -> None:
    cfg = dataclasses.replace(CFG, edge_clearance=0.04)
    paper = plan_period(initial_progress(), ORIGINS, left((0.55, 0.70)), CFG)
    ext = plan_period(initial_progress(), ORIGINS, left((0.55, 0.70)), cfg)
    assert ext.steps[LF] == pytest.approx(paper.steps[LF] + 0.04)  # past the far edge
    # Never beyond A_max, and a foot within the clearance of a long strip still stops.
    assert np.all(ext.steps <= CFG.max_step)
    assert plan_period(np.array([0.02, 0, 0, 0]), ORIGINS, left((0.52, 1.5)), cfg).stop


SQUEEZE = dataclasses.replace(CFG, squeeze_margin=0.02)


def test_squeeze_strides_a_gap_the_full_margin_makes_too_long() -> None:
    """Strip [0.55, 0.92] (0.37 m): inflated [0.50, 0.97], 0.47 m >= A_max, so the paper's
    planner walks LF to the near edge and stops. Squeezed to A_max - 0.005 = 0.445 m, i.e.
    0.0125 m off each end (margins 0.0375 m >= 0.02), it is strided instead."""
    strip = left((0.55, 0.92))
    np.testing.assert_allclose(planning_intervals(strip[0], SQUEEZE), [[0.5125, 0.9575]])
    assert [p.gait for p in run_plans(strip, 5)] == ["walk", "stop"]
    plans = []
    progress = initial_progress()
    for _ in range(4):
        plans.append(plan_period(progress, ORIGINS, strip, SQUEEZE))
        progress = plans[-1].progress
    assert not any(p.stop for p in plans)
    lf = [p.footholds[LF] for p in plans]
    assert np.isclose(lf, 0.5125).any() and np.isclose(lf, 0.9575).any()  # both edges
    assert all(not 0.5125 + 1e-9 < x < 0.9575 - 1e-9 for x in lf)


def test_squeeze_never_goes_below_its_margin() -> None:
    """Strip [0.55, 0.97] (0.42 m): fitting 0.445 m would leave 0.0125 m < 0.02 at each end,
    so it keeps the full margin and the robot stops before it; an impassable strip (>= 0.5
    m) is never squeezed."""
    for strip in ((0.55, 0.97), (0.55, 1.05)):
        inflated = intervals.inflate([strip], CFG.margin)
        np.testing.assert_array_equal(planning_intervals([strip], SQUEEZE), inflated)
        assert run_plans(left(strip), 5)[-1].stop
        plan = plan_period(initial_progress(), ORIGINS, left(strip), SQUEEZE)
        assert plan.gait == "walk" and plan.steps[LF] == pytest.approx(0.05)
        nxt = plan_period(plan.progress, ORIGINS, left(strip), SQUEEZE)
        assert nxt.stop


@settings(max_examples=200, deadline=None)
@given(forbidden=maps, progress=progresses)
def test_squeeze_only_changes_plans_at_uncrossable_intervals(
    forbidden: tuple[np.ndarray, np.ndarray], progress: np.ndarray
) -> None:
    """Where every inflated interval is crossable with ``SQUEEZE_SLACK`` to spare (shorter
    than A_max - 5 mm, the length the squeeze shrinks to) the squeeze changes nothing;
    where it acts, the footholds keep at least the squeeze margin from every strip.
    (Hypothesis found an inflated 0.4477 m interval, crossable with 2.3 mm to spare, that
    the squeeze shrinks to 0.445 m: intervals within 5 mm of A_max are squeezed too.)"""
    plan = plan_period(progress, ORIGINS, forbidden, SQUEEZE)
    paper = plan_period(progress, ORIGINS, forbidden, CFG)
    if same_plan_if_crossable(forbidden, plan, paper, CFG.max_step - SQUEEZE_SLACK):
        return
    kept = kept_margin(SQUEEZE)
    if feet_free(forbidden, ORIGINS + progress, kept):
        assert plan.stop or feet_free(forbidden, plan.footholds, kept - 1e-9)
