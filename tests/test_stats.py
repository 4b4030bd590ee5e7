"""Tests of baselines/stats.py: simulated coverage of every interval the leaderboard prints,
edge cases, properties (hypothesis) and input errors."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from baselines import stats  # noqa: E402

RATES = (0.5, 0.9, 0.95, 1.0)
SIZES = (20, 100)
REPLICATES = 4000
MIN_COVERAGE = 0.93
"""Every nominal-95 % interval must cover the truth in at least this share of replicates."""


# --------------------------------------------------------------------------- simulation


def simulate(
    rng: np.random.Generator, rates: Sequence[float], coupling: float, n: int
) -> np.ndarray:
    """0/1 outcomes ``[policy, replicate, episode]`` of policies of the given success rates
    on the same n episodes: each episode has a difficulty u ~ U(0, 1) and a policy succeeds
    when u (with probability ``coupling``, the shared part) or a draw of its own is below
    its rate. Each policy's marginal rate is exact; coupling 1 makes them agree as much as
    their rates allow (flips all one way), coupling 0 makes them independent."""
    u = rng.random((REPLICATES, n))
    out = []
    for p in rates:
        shared = rng.random((REPLICATES, n)) < coupling
        out.append(np.where(shared, u, rng.random((REPLICATES, n))) < p)
    return np.stack(out)


def coverage(truth: float, intervals: Sequence[tuple[float, float, float]]) -> float:
    return float(np.mean([lo <= truth <= hi for _, lo, hi in intervals]))


@cache
def _success(k: int, n: int) -> tuple[float, float, float]:
    return stats.success_interval(k, n)


@cache
def _paired(x12: int, x21: int, n: int) -> tuple[float, float, float]:
    a = np.r_[np.ones(x12), np.zeros(x21), np.ones(n - x12 - x21)]
    b = np.r_[np.zeros(x12), np.ones(x21), np.ones(n - x12 - x21)]
    return stats.paired_difference_interval(a, b)


@cache
def _pooled(total: int, k: int, n: int) -> tuple[float, float, float]:
    """The pooled interval of k seeds with ``total`` successes in all (it depends on the
    total only), spread as evenly as possible over the seeds."""
    ks = [total // k + (i < total % k) for i in range(k)]
    return stats.pooled_success_interval(ks, [n] * k)


@cache
def _pooled_paired(x12: int, x21: int, k: int, n: int) -> tuple[float, float, float]:
    """The pooled interval of k seeds with ``x12`` wins and ``x21`` losses in all against
    one baseline (the interval depends on the totals only), spread as evenly as possible
    over the seeds: a seed's wins fall on the baseline's failures, its losses on its
    successes (the totals of a real draw always fit)."""
    ups = [x12 // k + (i < x12 % k) for i in range(k)]
    downs = [x21 // k + (i < x21 % k) for i in range(k)]
    fails = max(ups)
    b = np.r_[np.zeros(fails), np.ones(n - fails)]
    pairs = []
    for up, down in zip(ups, downs, strict=True):
        a = np.r_[np.ones(up), np.zeros(fails - up), np.zeros(down), np.ones(n - fails - down)]
        pairs.append((a, b))
    return stats.pooled_paired_interval(pairs)


def _check_cells(cells: list[tuple[str, float]]) -> None:
    bad = [f"{name}: {c:.3f}" for name, c in cells if c < MIN_COVERAGE]
    assert not bad, f"coverage below {MIN_COVERAGE}: " + "; ".join(bad)


def success_cells(seed: int = 0) -> list[tuple[str, float]]:
    """Coverage of :func:`stats.success_interval` per (rate, n)."""
    rng = np.random.default_rng(seed)
    cells = []
    for n in SIZES:
        for p in RATES:
            ks = simulate(rng, [p], 0.0, n)[0].sum(axis=1)
            cells.append((f"p={p} n={n}", coverage(p, [_success(int(k), n) for k in ks])))
    return cells


def paired_cells(seed: int = 1) -> list[tuple[str, float]]:
    """Coverage of :func:`stats.paired_difference_interval` per (rate a, rate b, coupling,
    n): true differences 0 (equal rates, including no flip at all) to +-0.5."""
    rng = np.random.default_rng(seed)
    cells = []
    for n in SIZES:
        for pa in RATES:
            for pb in RATES:
                for coupling in (0.0, 0.9):
                    a, b = simulate(rng, [pa, pb], coupling, n)
                    x12, x21 = (a & ~b).sum(axis=1), (~a & b).sum(axis=1)
                    ivs = [_paired(int(u), int(v), n) for u, v in zip(x12, x21, strict=True)]
                    cells.append((f"a={pa} b={pb} c={coupling} n={n}", coverage(pa - pb, ivs)))
    return cells


SEED_RATES = ((0.5,) * 3, (0.9,) * 3, (0.95,) * 3, (1.0,) * 3, (0.9, 0.95, 1.0), (0.5, 0.9, 1.0))
"""Rates of K = 3 seeds' models: equal, and heterogeneous."""


def pooled_cells(seed: int = 2) -> list[tuple[str, float]]:
    """Coverage of :func:`stats.pooled_success_interval` (3 seeds, the same episodes) of
    the seeds' mean rate, per (seed rates, coupling, n)."""
    rng = np.random.default_rng(seed)
    cells = []
    for n in SIZES:
        for rates in SEED_RATES:
            for coupling in (0.0, 0.9, 1.0):
                totals = simulate(rng, rates, coupling, n).sum(axis=(0, 2))
                ivs = [_pooled(int(t), len(rates), n) for t in totals]
                cells.append((f"{rates} c={coupling} n={n}", coverage(float(np.mean(rates)), ivs)))
    return cells


def pooled_paired_cells(seed: int = 3) -> list[tuple[str, float]]:
    """Coverage of :func:`stats.pooled_paired_interval` (3 seeds against one baseline on
    the same episodes) of the mean difference, per (baseline rate, seed rates, coupling, n)."""
    rng = np.random.default_rng(seed)
    cells = []
    for n in SIZES:
        for pb in RATES:
            for rates in ((pb,) * 3, (0.9, 0.95, 1.0), (0.5, 0.9, 1.0)):
                for coupling in (0.0, 0.9):
                    *a, b = simulate(rng, [*rates, pb], coupling, n)
                    x12 = np.stack([(s & ~b).sum(axis=1) for s in a], axis=1)  # [rep, seed]
                    x21 = np.stack([(~s & b).sum(axis=1) for s in a], axis=1)
                    ivs = [
                        _pooled_paired(int(u), int(v), len(rates), n)
                        for u, v in zip(x12.sum(axis=1), x21.sum(axis=1), strict=True)
                    ]
                    truth = float(np.mean(rates)) - pb
                    cells.append((f"b={pb} a={rates} c={coupling} n={n}", coverage(truth, ivs)))
    return cells


def test_success_interval_coverage() -> None:
    _check_cells(success_cells())


def test_paired_difference_interval_coverage() -> None:
    _check_cells(paired_cells())


def test_pooled_success_interval_coverage() -> None:
    _check_cells(pooled_cells())


def test_pooled_paired_interval_coverage() -> None:
    _check_cells(pooled_paired_cells())


def test_simulation_keeps_rates_and_couples_episodes() -> None:
    """The simulated policies have their rates, and coupling makes them agree."""
    rng = np.random.default_rng(9)
    a, b = simulate(rng, [0.9, 0.5], 1.0, 100)
    assert a.mean() == pytest.approx(0.9, abs=0.01) and b.mean() == pytest.approx(0.5, abs=0.01)
    assert not np.any(b & ~a)  # fully coupled: b succeeds only where a does
    a, b = simulate(rng, [0.9, 0.5], 0.0, 100)
    assert np.mean(a & b) == pytest.approx(0.45, abs=0.01)  # independent


# --------------------------------------------------------------------------- edge cases


def test_success_interval_matches_scipy_exact_and_edges() -> None:
    for k, n in ((0, 20), (1, 20), (17, 20), (20, 20), (0, 1), (57, 100)):
        rate, lo, hi = stats.success_interval(k, n)
        ci = sps.binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
        assert rate == k / n
        assert (lo, hi) == pytest.approx((ci.low, ci.high), abs=1e-12)
    assert stats.success_interval(20, 20)[1:] == pytest.approx((0.025 ** (1 / 20), 1.0))
    assert stats.success_interval(0, 20)[1:] == pytest.approx((0.0, 1 - 0.025 ** (1 / 20)))
    assert all(math.isnan(x) for x in stats.success_interval(0, 0))


def test_paired_interval_without_flips_is_not_degenerate() -> None:
    ones = np.ones(20)
    d, lo, hi = stats.paired_difference_interval(ones, ones)
    # no flip: the bound solves (20 D - 1/2)^2 = z^2 20 D (1 - D), D > 1/40
    z2, n = sps.norm.ppf(0.975) ** 2, 20
    q = np.polynomial.Polynomial([0.25, -(n + z2 * n), n * n + z2 * n])
    assert d == 0.0 and hi == pytest.approx(max(q.roots())) and lo == pytest.approx(-hi)
    d, lo, hi = stats.paired_difference_interval(ones, np.zeros(20))
    assert (d, hi) == (1.0, 1.0) and 0.6 < lo < 1.0
    d, lo, hi = stats.paired_difference_interval(np.zeros(20), ones)
    assert (d, lo) == (-1.0, -1.0) and -1.0 < hi < -0.6
    assert all(math.isnan(x) for x in stats.paired_difference_interval([], []))


def test_paired_interval_reference_value() -> None:
    """Tango's interval, uncorrected, of 40 vs 20 discordant pairs in 160 (the example of
    R's PropCIs::scoreci.mp): 0.0309 to 0.2181; the continuity correction widens it."""
    d, lo, hi = stats._tango(40.0, 20.0, 160, 0.95, correction=0.0)
    assert d == pytest.approx(0.125) and (lo, hi) == pytest.approx((0.0309, 0.2181), abs=2e-4)
    a = np.r_[np.ones(40), np.zeros(20), np.zeros(100)]
    b = np.r_[np.zeros(40), np.ones(20), np.zeros(100)]
    d2, lo2, hi2 = stats.paired_difference_interval(a, b)
    assert d2 == d and lo2 < lo and hi < hi2 < hi + 0.01


def test_pooled_intervals_reduce_to_single_seed() -> None:
    assert stats.pooled_success_interval([17], [20]) == pytest.approx(
        stats.success_interval(17, 20)
    )
    # seeds that agree on every episode: the one model's interval, not a K-times larger sample
    assert stats.pooled_success_interval([17] * 3, [20] * 3) == pytest.approx(
        stats.success_interval(17, 20)
    )
    a, b = np.r_[np.ones(6), np.zeros(14)], np.r_[np.zeros(3), np.ones(3), np.zeros(14)]
    one = stats.paired_difference_interval(a, b)
    assert stats.pooled_paired_interval([(a, b)]) == pytest.approx(one)
    assert stats.pooled_paired_interval([(a, b)] * 3) == pytest.approx(one)
    # the intervals depend on the seeds' totals only (the coverage test relies on it)
    assert stats.pooled_success_interval([20, 10, 15], [20] * 3) == pytest.approx(
        stats.pooled_success_interval([15, 15, 15], [20] * 3)
    )
    c = np.r_[1, 0, 0, 0, 0, 1, np.zeros(14)]  # 1 win, 2 losses; with a's 3 wins: 4 and 2
    even = np.r_[1, 1, 0, 0, 1, 1, np.zeros(14)]  # 2 wins, 1 loss
    assert stats.pooled_paired_interval([(a, b), (c, b)]) == pytest.approx(
        stats.pooled_paired_interval([(even, b), (even, b)])
    )
    rate, lo, hi = stats.pooled_success_interval([20, 19, 18], [20, 20, 20])
    assert rate == pytest.approx(0.95) and lo < 0.95 < hi < 1.0
    assert all(math.isnan(x) for x in stats.pooled_success_interval([0, 0], [0, 0]))


def test_resolvable_difference() -> None:
    """At 95 % five flips one way resolve: the statistic at 0 is (k - 1/2) / sqrt(k)."""
    assert stats.resolvable_difference(20) == pytest.approx(0.25)
    assert stats.resolvable_difference(100) == pytest.approx(0.05)
    assert stats.resolvable_difference(5) == 1.0
    assert math.isnan(stats.resolvable_difference(4)) and math.isnan(stats.resolvable_difference(0))
    assert stats.resolvable_difference(20, level=0.99) == pytest.approx(8 / 20)
    # one-way flips are the most favourable case: flips the other way only widen it
    one_way = stats.paired_difference_interval(np.r_[np.ones(5), np.zeros(15)], np.zeros(20))
    for x21 in range(1, 8):  # 5 + x21 pairs one way, x21 the other: the same difference
        a = np.r_[np.ones(5 + x21), np.zeros(15 - x21)]
        b = np.r_[np.zeros(5 + x21), np.ones(x21), np.zeros(15 - 2 * x21)]
        d, lo, _ = stats.paired_difference_interval(a, b)
        assert d == one_way[0] and lo < one_way[1]
    for n in (5, 20, 57):
        k = round(stats.resolvable_difference(n) * n)
        for flips, resolved in ((k, True), (k - 1, False)):
            a = np.r_[np.ones(flips), np.zeros(n - flips)]
            assert (stats.paired_difference_interval(a, np.zeros(n))[1] > 0.0) == resolved


def test_iqm_keeps_the_leaderboard_semantics() -> None:
    assert stats.iqm([5.0]) == 5.0
    assert stats.iqm([1.0, 3.0]) == pytest.approx(2.0)
    assert stats.iqm([0.0, 1.0, 10.0]) == pytest.approx((0 + 4 * 1 + 10) / 6)
    assert stats.iqm([100.0, 1.0, 2.0, -50.0]) == pytest.approx(1.5)
    assert stats.iqm(np.arange(8.0)) == pytest.approx(3.5)
    assert stats.iqm([1.0, math.nan, 3.0, math.inf]) == pytest.approx(2.0)
    assert math.isnan(stats.iqm([])) and math.isnan(stats.iqm([math.nan]))
    # scipy's trim_mean drops whole values: the plain mean for 3, the same for 4 and 8
    assert sps.trim_mean([0.0, 1.0, 10.0], 0.25) == pytest.approx(11 / 3)
    for x in ([100.0, 1.0, 2.0, -50.0], np.arange(8.0) ** 2):
        assert stats.iqm(x) == pytest.approx(sps.trim_mean(x, 0.25))


@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=12))
def test_iqm_is_the_trimmed_mean_of_quartered_values(values: list[float]) -> None:
    """Each of m values split into 4 equal parts: the quartiles fall between parts, so the
    IQM with partial weights is the plain 25 % trimmed mean of the 4 m parts."""
    reference = sps.trim_mean(np.repeat(values, 4), 0.25)
    assert stats.iqm(values) == pytest.approx(reference, rel=1e-12, abs=1e-9)
    tol = 1e-12 * max(abs(v) for v in values)  # the weighted sum rounds
    assert min(values) - tol <= stats.iqm(values) <= max(values) + tol


# --------------------------------------------------------------------------- properties

LEVELS = st.sampled_from((0.5, 0.8, 0.9, 0.95, 0.99))


@st.composite
def counts(draw: st.DrawFn) -> tuple[int, int]:
    n = draw(st.integers(1, 300))
    return draw(st.integers(0, n)), n


@settings(max_examples=60, deadline=None)
@given(counts(), LEVELS)
def test_success_interval_properties(kn: tuple[int, int], level: float) -> None:
    k, n = kn
    rate, lo, hi = stats.success_interval(k, n, level)
    assert 0.0 <= lo <= rate <= hi <= 1.0 and lo < hi
    assert (lo > 0.0) == (k > 0) and (hi < 1.0) == (k < n)
    _, lo2, hi2 = stats.success_interval(2 * k, 2 * n, level)  # same rate, twice the episodes
    assert hi2 - lo2 < hi - lo
    _, lo3, hi3 = stats.success_interval(k, n, min(level + 0.04, 0.999))
    assert lo3 <= lo and hi <= hi3


@st.composite
def pairs(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    cells = draw(st.lists(st.sampled_from(((0, 0), (0, 1), (1, 0), (1, 1))), min_size=1))
    arr = np.array(cells, dtype=np.float64)
    return arr[:, 0], arr[:, 1]


@settings(max_examples=60, deadline=None)
@given(pairs(), LEVELS)
def test_paired_interval_properties(ab: tuple[np.ndarray, np.ndarray], level: float) -> None:
    a, b = ab
    d, lo, hi = stats.paired_difference_interval(a, b, level)
    assert d == pytest.approx(a.mean() - b.mean())
    assert -1.0 <= lo <= d <= hi <= 1.0 and lo < hi
    swapped = stats.paired_difference_interval(b, a, level)
    assert swapped == pytest.approx((-d, -hi, -lo), abs=1e-9)
    _, lo2, hi2 = stats.paired_difference_interval(np.r_[a, a], np.r_[b, b], level)
    assert hi2 - lo2 < hi - lo


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(0, 30), min_size=1, max_size=5), st.integers(30, 60), LEVELS)
def test_pooled_success_properties(ks: list[int], n: int, level: float) -> None:
    rate, lo, hi = stats.pooled_success_interval(ks, [n] * len(ks), level)
    assert rate == pytest.approx(np.mean(ks) / n)
    assert 0.0 <= lo <= rate <= hi <= 1.0 and lo < hi
    # conservative: never narrower than the interval of the K n runs as one sample
    _, lo_all, hi_all = stats.success_interval(sum(ks), n * len(ks), level)
    assert hi - lo >= hi_all - lo_all - 1e-12


@settings(max_examples=40, deadline=None)
@given(st.lists(pairs(), min_size=1, max_size=4), LEVELS)
def test_pooled_paired_properties(seeds: list[tuple[np.ndarray, np.ndarray]], level: float) -> None:
    n = min(a.size for a, _ in seeds)
    seeds = [(a[:n], b[:n]) for a, b in seeds]
    d, lo, hi = stats.pooled_paired_interval(seeds, level)
    assert d == pytest.approx(np.mean([a.mean() - b.mean() for a, b in seeds]))
    assert -1.0 <= lo <= d <= hi <= 1.0 and lo < hi


# --------------------------------------------------------------------------- input errors

ERRORS: list[tuple[Callable[[], object], type[Exception], str]] = [
    (lambda: stats.success_interval(1, -1), ValueError, r"n=-1 must be >= 0"),
    (lambda: stats.success_interval(21, 20), ValueError, r"successes=21 must be <= n=20"),
    (lambda: stats.success_interval(True, 20), TypeError, r"successes=True must be an int"),
    (lambda: stats.success_interval(1.0, 20), TypeError, r"successes=1.0 must be an int"),
    (lambda: stats.success_interval(1, 20, 1.0), ValueError, r"level=1.0 must be in \(0, 1\)"),
    (lambda: stats.success_interval(1, 20, 0), ValueError, r"level=0 must be in \(0, 1\)"),
    (lambda: stats.success_interval(1, 20, "0.9"), TypeError, r"level='0.9' must be a float"),
    (lambda: stats.paired_difference_interval([1, 0], [1]), ValueError, r"same episodes: 2 != 1"),
    (lambda: stats.paired_difference_interval([1, 2], [1, 0]), ValueError, r"a must hold only"),
    (lambda: stats.paired_difference_interval([1], [0.5]), ValueError, r"b must hold only"),
    (lambda: stats.paired_difference_interval([1], [math.nan]), ValueError, r"b must hold only"),
    (lambda: stats.paired_difference_interval(["1"], [1]), TypeError, r"a must hold 0/1"),
    (lambda: stats.paired_difference_interval([[1]], [[1]]), ValueError, r"a must be a 1-D"),
    (lambda: stats.pooled_success_interval([1, 2], [20]), ValueError, r"same length"),
    (lambda: stats.pooled_success_interval([], []), ValueError, r"same length >= 1"),
    (lambda: stats.pooled_success_interval([1, 2], [20, 10]), ValueError, r"must be equal"),
    (lambda: stats.pooled_success_interval([21], [20]), ValueError, r"21 > per_seed_n=20"),
    (lambda: stats.pooled_success_interval([-1], [20]), ValueError, r"=-1 must be >= 0"),
    (lambda: stats.pooled_paired_interval([]), ValueError, r"pairs must be a non-empty"),
    (
        lambda: stats.pooled_paired_interval([([1], [0], [1])]),
        ValueError,
        r"pairs must be a non-empty",
    ),
    (lambda: stats.pooled_paired_interval("ab"), TypeError, r"pairs must be a list, got str"),
    (lambda: stats.pooled_success_interval(3, [20]), TypeError, r"per_seed_successes must be"),
    (lambda: stats.iqm(["a"]), TypeError, r"values must be numbers"),
    (
        lambda: stats.pooled_paired_interval([([1], [1]), ([1, 0], [1, 0])]),
        ValueError,
        r"same length \(the same episodes\), got \[1, 2\]",
    ),
    (lambda: stats.resolvable_difference(-3), ValueError, r"n=-3 must be >= 0"),
    (lambda: stats.resolvable_difference(20, 95), ValueError, r"level=95 must be in"),
    (lambda: stats.iqm([[1.0, 2.0]]), ValueError, r"values must be 1-D"),
]


@pytest.mark.parametrize(("call", "error", "match"), ERRORS)
def test_bad_input_is_a_one_line_error(
    call: Callable[[], object], error: type[Exception], match: str
) -> None:
    with pytest.raises(error, match=match) as info:
        call()
    assert "\n" not in str(info.value)


def test_discordant_interval_is_the_paired_interval_of_the_same_counts() -> None:
    """The counts form (benchmarks.paired) gives exactly the outcome-array form's interval,
    and refuses counts that cannot come from n pairs."""
    rng = np.random.default_rng(3)
    for n in (1, 20, 100):
        a, b = rng.random(n) < 0.5, rng.random(n) < 0.6
        gained, lost = int(np.sum(a & ~b)), int(np.sum(~a & b))
        assert stats.discordant_interval(gained, lost, n) == stats.paired_difference_interval(a, b)
    assert all(math.isnan(v) for v in stats.discordant_interval(0, 0, 0))
    with pytest.raises(ValueError, match=r"gained=3 \+ lost=2 must be at most n=4"):
        stats.discordant_interval(3, 2, 4)
    with pytest.raises(ValueError, match="lost=-1"):
        stats.discordant_interval(1, -1, 4)
    with pytest.raises(TypeError, match=r"gained=1\.5"):
        stats.discordant_interval(1.5, 0, 4)
