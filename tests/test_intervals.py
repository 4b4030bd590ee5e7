"""Property tests of frog_env.intervals (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frog_env import intervals as iv

coord = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
length = st.floats(1e-3, 3.0, allow_nan=False, allow_infinity=False)
margins = st.floats(0.0, 1.0, allow_nan=False, allow_infinity=False)


@st.composite
def interval_sets(draw: st.DrawFn, max_size: int = 8) -> np.ndarray:
    """Unsorted, possibly overlapping interval sets of shape (n, 2)."""
    rows = draw(st.lists(st.tuples(coord, length), max_size=max_size))
    return np.array([(lo, lo + ln) for lo, ln in rows], dtype=np.float64).reshape(-1, 2)


def probes(sets: np.ndarray, extra: list[float]) -> np.ndarray:
    """Sample points: every edge, midpoints between sorted edges, and some extra points."""
    edges = np.sort(np.concatenate([sets.ravel(), extra]))
    mids = 0.5 * (edges[1:] + edges[:-1]) if len(edges) > 1 else np.zeros(0)
    return np.concatenate([edges, mids])


def in_union(sets: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """Brute-force closed membership of ``xs`` in the union of the rows of ``sets``."""
    if len(sets) == 0:
        return np.zeros(xs.shape, dtype=bool)
    return ((sets[:, 0][None] <= xs[:, None]) & (xs[:, None] <= sets[:, 1][None])).any(axis=1)


SETTINGS = settings(max_examples=100, deadline=None)


@SETTINGS
@given(interval_sets())
def test_merge_is_sorted_and_disjoint(sets: np.ndarray) -> None:
    out = iv.merge(sets)
    assert out.shape[1] == 2
    assert np.all(out[:, 0] < out[:, 1])
    assert np.all(out[1:, 0] > out[:-1, 1])  # strictly: touching intervals are merged


@SETTINGS
@given(interval_sets(), st.lists(coord, max_size=10))
def test_merge_covers_exactly_the_union(sets: np.ndarray, extra: list[float]) -> None:
    xs = probes(sets, extra)
    out = iv.merge(sets)
    np.testing.assert_array_equal(in_union(out, xs), in_union(sets, xs))
    np.testing.assert_array_equal(iv.sample(out, xs), in_union(sets, xs).astype(np.float32))


@SETTINGS
@given(interval_sets())
def test_merge_is_idempotent(sets: np.ndarray) -> None:
    once = iv.merge(sets)
    np.testing.assert_array_equal(iv.merge(once), once)


@SETTINGS
@given(interval_sets(), coord, length)
def test_clip_and_complement_partition_the_window(
    sets: np.ndarray, lo: float, width: float
) -> None:
    hi = lo + width
    inside, outside = iv.clip(sets, lo, hi), iv.complement(sets, lo, hi)
    assert np.all((inside >= lo) & (inside <= hi))
    assert np.all((outside >= lo) & (outside <= hi))
    pieces = np.vstack([inside, outside[outside[:, 0] < outside[:, 1]]])
    np.testing.assert_array_equal(iv.merge(pieces), [[lo, hi]])
    xs = probes(np.vstack([inside, outside]), [lo, hi])
    xs = xs[(xs > lo) & (xs < hi)]
    both = np.array([iv.contains(inside, x) and iv.contains(outside, x) for x in xs], dtype=bool)
    assert not both.any(), "clip and complement interiors overlap"


@SETTINGS
@given(interval_sets(), margins, margins, st.lists(coord, max_size=10))
def test_inflate_is_monotone(sets: np.ndarray, m1: float, m2: float, extra: list[float]) -> None:
    small, large = sorted((m1, m2))
    a, b = iv.inflate(sets, small), iv.inflate(sets, large)
    xs = probes(np.vstack([sets, a, b]), extra)
    assert np.all(iv.sample(sets, xs) <= iv.sample(a, xs))
    assert np.all(iv.sample(a, xs) <= iv.sample(b, xs))
    assert iv.longest(a) <= iv.longest(b)
    np.testing.assert_array_equal(iv.inflate(sets, 0.0), iv.merge(sets))


@pytest.mark.parametrize("margin", [-0.1, float("nan"), float("inf")])
def test_inflate_rejects_bad_margin(margin: float) -> None:
    with pytest.raises(ValueError, match="margin"):
        iv.inflate([[0.0, 1.0]], margin)


def test_gaps_measure_free_distance_to_the_set_on_each_side() -> None:
    track = np.array([[1.0, 1.3], [2.0, 2.2]])
    assert iv.gaps(track, 1.6, 0.5) == pytest.approx((0.4, 0.3))
    assert iv.gaps(track, 0.2, 0.5) == pytest.approx((0.5, 0.5))  # capped
    assert iv.gaps(track, 1.1, 0.5) == (0.0, 0.0)  # inside
    assert iv.gaps(track, 1.3, 0.5) == pytest.approx((0.5, 0.0))  # an edge is free
    assert iv.gaps(np.zeros((0, 2)), 1.0, 0.5) == (0.5, 0.5)
    with pytest.raises(ValueError, match="cap"):
        iv.gaps(track, 1.0, -1.0)


@given(raw=interval_sets(), x=coord, cap=st.floats(0.0, 2.0))
def test_gaps_never_reach_into_the_set(raw: np.ndarray, x: float, cap: float) -> None:
    track = iv.merge(raw)
    ahead, behind = iv.gaps(track, x, cap)
    assert 0.0 <= ahead <= cap and 0.0 <= behind <= cap
    if iv.contains(track, x):
        assert ahead == behind == 0.0
    else:
        # Every point strictly between x - behind and x + ahead is free, and a gap below
        # the cap ends on an edge of the set.
        inner = np.linspace(x - behind, x + ahead, 11)[1:-1]
        assert not any(iv.contains(track, float(y)) for y in inner)
        if ahead < cap:
            assert np.isclose(track[:, 0], x + ahead).any()
        if behind < cap:
            assert np.isclose(track[:, 1], x - behind).any()


def test_fit_length_shrinks_only_what_fits() -> None:
    sets = [[0.0, 0.5], [1.0, 1.3], [2.0, 2.6]]
    out = iv.fit_length(sets, 0.45, 0.05)
    # 0.5 m: 0.025 off each end; 0.3 m: shorter, unchanged; 0.6 m: would need 0.075 > 0.05.
    np.testing.assert_allclose(out, [[0.025, 0.475], [1.0, 1.3], [2.0, 2.6]])
    np.testing.assert_array_equal(iv.fit_length(sets, 0.45, 0.0), iv.merge(sets))
    with pytest.raises(ValueError, match="max_shrink"):
        iv.fit_length(sets, 0.45, -0.01)
    with pytest.raises(ValueError, match="length"):
        iv.fit_length(sets, float("nan"), 0.01)


@SETTINGS
@given(interval_sets(), st.floats(0.01, 2.0), st.floats(0.0, 0.5))
def test_fit_length_gives_a_subset_with_bounded_shrink(
    sets: np.ndarray, target: float, max_shrink: float
) -> None:
    merged = iv.merge(sets)
    out = iv.fit_length(sets, target, max_shrink)
    assert out.shape == merged.shape
    np.testing.assert_array_equal(iv.merge(out), out)  # normalised
    moved = np.any(out != merged, axis=1)
    np.testing.assert_array_less(merged[:, 0] - 1e-12, out[:, 0])  # a subset, row by row
    np.testing.assert_array_less(out[:, 1], merged[:, 1] + 1e-12)
    assert np.all(out[:, 0] - merged[:, 0] <= max_shrink + 1e-12)
    np.testing.assert_allclose(out[moved, 1] - out[moved, 0], target)
    assert np.all(merged[moved, 1] - merged[moved, 0] >= target)
