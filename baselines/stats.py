"""Confidence intervals the leaderboard prints, each one whose coverage a test simulates.

- :func:`success_interval`: a success rate k/n, Clopper-Pearson (exact binomial) interval.
- :func:`paired_difference_interval`: the difference of two success rates on the same
  episodes, Tango's score interval for paired proportions with a continuity correction.
- :func:`pooled_success_interval`, :func:`pooled_paired_interval`: the same over K training
  seeds that ran the same n episodes, on the seeds' mean count over n (not K n) trials.
- :func:`resolvable_difference`: the smallest paired difference n episodes can show.
- :func:`iqm`: the interquartile mean, the leaderboard's point figure over seeds.

Pooling over K seeds is conditional on the K trained models: the interval covers the mean
over those K models of their success rate (or paired difference) on the suite's layout
distribution, not the rate of a new training seed. The seeds run the same episodes, so the
n episodes, not the K n runs, are the independent draws; the seeds' mean outcome of one
episode varies no more than one 0/1 outcome of the same mean, which makes an interval for
n binary trials at the mean count conservative. The methods, why these, and their
coverage: ``docs/statistics.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Final

import numpy as np
from scipy import optimize, stats

CI_LEVEL: Final = 0.95
_EDGE: Final = 1e-12
"""How close to +-1 the score interval's root search goes (Tango's variance is 0 at +-1)."""
_CLIP: Final = 1e6
CONTINUITY: Final = 0.5
"""Continuity correction of the paired score interval, in pairs: without it the coverage dips
too close to 93 % where flips go one way (docs/statistics.md)."""
CI_METHOD: Final = (
    "95 %; success rates: Clopper-Pearson exact binomial; paired differences: Tango's score "
    f"interval, continuity correction {CONTINUITY}; K seeds: the same on the seeds' mean "
    "count over the n shared episodes (covers the mean of these K models)"
)
"""One line for a board's "CI:" note."""


# --------------------------------------------------------------------------- validation


def _check_level(level: float) -> float:
    if isinstance(level, bool) or not isinstance(level, (int, float, np.floating)):
        raise TypeError(f"level={level!r} must be a float in (0, 1)")
    if not 0.0 < float(level) < 1.0:
        raise ValueError(f"level={level!r} must be in (0, 1)")
    return float(level)


def _check_count(name: str, value: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}={value!r} must be an int")
    if value < 0:
        raise ValueError(f"{name}={value!r} must be >= 0")
    return int(value)


def _check_binary(name: str, values: Sequence[float] | np.ndarray) -> np.ndarray:
    """A 1-D array of 0/1 outcomes (bool, int or float 0.0/1.0) as bool."""
    x = np.asarray(values)
    if x.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array of 0/1 outcomes, got shape {x.shape}")
    if x.dtype == np.bool_:
        return x
    if not np.issubdtype(x.dtype, np.number):
        raise TypeError(f"{name} must hold 0/1 outcomes, got dtype {x.dtype}")
    bad = x[(x != 0) & (x != 1)]
    if bad.size:
        raise ValueError(f"{name} must hold only 0/1 outcomes, got {bad[0]!r}")
    return x == 1


def _check_list(name: str, values: object) -> list:
    """The items of a list, tuple or 1-D array argument (not a string, not a scalar)."""
    if isinstance(values, np.ndarray) and values.ndim == 1:
        return list(values)
    if not isinstance(values, (list, tuple)):
        raise TypeError(f"{name} must be a list, got {type(values).__name__} {values!r}")
    return list(values)


def _check_pair(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray):
    x, y = _check_binary("a", a), _check_binary("b", b)
    if x.size != y.size:
        raise ValueError(f"a and b must be outcomes of the same episodes: {x.size} != {y.size}")
    return x, y


def _z(level: float) -> float:
    return float(stats.norm.ppf(0.5 + level / 2.0))


# --------------------------------------------------------------------------- success rates


def _clopper_pearson(count: float, n: int, level: float) -> tuple[float, float]:
    """Clopper & Pearson (1934) bounds through the beta quantiles, for a possibly fractional
    ``count`` of ``n`` trials (an integer count gives scipy's exact binomial interval)."""
    alpha = 1.0 - level
    lo = 0.0 if count <= 0 else float(stats.beta.ppf(alpha / 2, count, n - count + 1))
    hi = 1.0 if count >= n else float(stats.beta.ppf(1 - alpha / 2, count + 1, n - count))
    return lo, hi


def success_interval(successes: int, n: int, level: float = CI_LEVEL) -> tuple[float, float, float]:
    """``(rate, lo, hi)`` of ``successes`` out of ``n`` episodes: the Clopper-Pearson (exact
    binomial) interval from scipy's beta quantiles: the same as
    ``scipy.stats.binomtest(...).proportion_ci("exact")``, without its root search.

    Its coverage is at least ``level`` for every true rate (Wilson's is not at n = 20, rate
    0.95); ``(nan, nan, nan)`` when ``n == 0``.
    """
    level = _check_level(level)
    n = _check_count("n", n)
    successes = _check_count("successes", successes)
    if successes > n:
        raise ValueError(f"successes={successes} must be <= n={n}")
    if n == 0:
        return math.nan, math.nan, math.nan
    lo, hi = _clopper_pearson(successes, n, level)
    return successes / n, lo, hi


def pooled_success_interval(
    per_seed_successes: Sequence[int], per_seed_n: Sequence[int], level: float = CI_LEVEL
) -> tuple[float, float, float]:
    """``(mean rate, lo, hi)`` over K seeds that each ran the same n episodes.

    The mean of the seeds' rates with the Clopper-Pearson interval of its count over n (not
    K n) trials: conservative, since the seeds' mean outcome of one episode varies no more
    than a 0/1 outcome (the bound is reached when the seeds agree on every episode). It
    covers the mean success rate of these K models; one seed gives :func:`success_interval`.
    """
    level = _check_level(level)
    ks = [
        _check_count("per_seed_successes", k)
        for k in _check_list("per_seed_successes", per_seed_successes)
    ]
    ns = [_check_count("per_seed_n", m) for m in _check_list("per_seed_n", per_seed_n)]
    if not ks or len(ks) != len(ns):
        raise ValueError(
            f"per_seed_successes ({len(ks)}) and per_seed_n ({len(ns)}) must have the same "
            "length >= 1"
        )
    if len(set(ns)) != 1:
        raise ValueError(f"per_seed_n={ns} must be equal: every seed runs the same episodes")
    n = ns[0]
    for k in ks:
        if k > n:
            raise ValueError(f"per_seed_successes has {k} > per_seed_n={n}")
    if n == 0:
        return math.nan, math.nan, math.nan
    count = sum(ks) / len(ks)
    lo, hi = _clopper_pearson(count, n, level)
    return count / n, lo, hi


# --------------------------------------------------------------------------- paired differences


def _tango_z(delta: float, x12: float, x21: float, n: float, correction: float) -> float:
    """Tango's (1998) score statistic of ``p12 - p21 = delta`` from the discordant counts
    (``x12``: a succeeds and b fails; ``x21``: the reverse), with p21 at its maximum
    likelihood under the constraint (the positive root of ``2n p^2 + W p - x21 d(1-d)``)
    and ``correction`` taken off the absolute count difference (continuity correction)."""
    w = -x12 - x21 + (2.0 * n - x12 + x21) * delta
    p21 = (math.sqrt(max(w * w + 8.0 * n * x21 * delta * (1.0 - delta), 0.0)) - w) / (4.0 * n)
    var = n * (2.0 * p21 + delta * (1.0 - delta))
    num = x12 - x21 - n * delta
    num = math.copysign(max(abs(num) - correction, 0.0), num)
    if var <= 0.0:
        return 0.0 if num == 0.0 else math.copysign(math.inf, num)
    return num / math.sqrt(var)


def _tango(
    x12: float, x21: float, n: int, level: float, correction: float = CONTINUITY
) -> tuple[float, float, float]:
    """``(difference, lo, hi)``: the Deltas whose score statistic lies within +-z."""
    z = _z(level)
    d = (x12 - x21) / n
    edge = 1.0 - _EDGE

    def bound(target: float, end: float) -> float:
        def f(delta: float) -> float:  # clipped: brentq needs finite values
            z_delta = _tango_z(delta, x12, x21, n, correction)
            return min(max(z_delta, -_CLIP), _CLIP) - target

        if f(end) * f(d) > 0.0:  # the statistic never reaches +-z inside (-1, 1)
            return math.copysign(1.0, end)
        return float(optimize.brentq(f, min(d, end), max(d, end), xtol=1e-12))

    lo = bound(z, -edge) if d > -edge else -1.0
    hi = bound(-z, edge) if d < edge else 1.0
    return d, min(lo, d), max(hi, d)


def paired_difference_interval(
    a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray, level: float = CI_LEVEL
) -> tuple[float, float, float]:
    """``(difference, lo, hi)`` of the success rates ``a - b`` from 0/1 outcomes of the same
    episodes: Tango's score interval for paired proportions (Tango 1998, Stat. Med. 17:891),
    with :data:`CONTINUITY` off the discordant count difference.

    Only the pairs that flip carry information, yet with none the interval is not [0, 0]
    (n = 20: +-0.20). ``(nan, nan, nan)`` for no episodes.
    """
    level = _check_level(level)
    x, y = _check_pair(a, b)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    return _tango(float(np.sum(x & ~y)), float(np.sum(~x & y)), int(x.size), level)


def discordant_interval(
    gained: int, lost: int, n: int, level: float = CI_LEVEL
) -> tuple[float, float, float]:
    """:func:`paired_difference_interval` from its counts: ``gained`` pairs where a succeeds
    and b fails, ``lost`` the reverse, ``n`` pairs in all (the interval depends on nothing
    else). For tables that keep counts, not outcome arrays (``benchmarks.paired``)."""
    level = _check_level(level)
    gained, lost, n = (
        _check_count(k, v) for k, v in (("gained", gained), ("lost", lost), ("n", n))
    )
    if gained + lost > n:
        raise ValueError(f"gained={gained} + lost={lost} must be at most n={n}")
    if n == 0:
        return math.nan, math.nan, math.nan
    return _tango(float(gained), float(lost), n, level)


def pooled_paired_interval(
    pairs: Sequence[tuple[Sequence[float] | np.ndarray, Sequence[float] | np.ndarray]],
    level: float = CI_LEVEL,
) -> tuple[float, float, float]:
    """``(mean difference, lo, hi)`` of ``a - b`` over K seeds' ``(a, b)`` outcome arrays,
    every seed on the same n episodes (b, the baseline's, usually the same array).

    Tango's score interval on the seeds' mean discordant counts over n pairs: as in
    :func:`pooled_success_interval`, the episodes are the independent draws and the seeds'
    mean difference of one episode varies no more than one pair's. It covers the mean over
    these K models of their paired difference; one seed gives
    :func:`paired_difference_interval`.
    """
    level = _check_level(level)
    items = _check_list("pairs", pairs)
    if not items or not all(isinstance(p, (tuple, list)) and len(p) == 2 for p in items):
        raise ValueError(f"pairs must be a non-empty list of (a, b) arrays, got {pairs!r}")
    checked = [_check_pair(a, b) for a, b in items]
    sizes = sorted({x.size for x, _ in checked})
    if len(sizes) != 1:
        raise ValueError(f"pairs must all have the same length (the same episodes), got {sizes}")
    n = sizes[0]
    if n == 0:
        return math.nan, math.nan, math.nan
    x12 = float(np.mean([np.sum(x & ~y) for x, y in checked]))
    x21 = float(np.mean([np.sum(~x & y) for x, y in checked]))
    return _tango(x12, x21, n, level)


def resolvable_difference(n: int, level: float = CI_LEVEL) -> float:
    """The smallest paired difference ``k / n`` that :func:`paired_difference_interval` can
    tell from 0 on ``n`` episodes: every other pair tied and ``k`` pairs flipping one way.

    A board with n episodes per suite cannot claim a difference below this, however the
    pairs fall (95 %: k = 5); NaN when no ``k <= n`` is enough (n < 5 at 95 %).
    """
    level = _check_level(level)
    n = _check_count("n", n)
    for k in range(1, n + 1):
        if _tango(float(k), 0.0, n, level)[1] > 0.0:
            return k / n
    return math.nan


# --------------------------------------------------------------------------- aggregate


def iqm(values: Sequence[float] | np.ndarray) -> float:
    """Interquartile mean of the finite values (Agarwal et al. 2021's aggregate over runs):
    the mean over the middle 50 % of their distribution, sorted value i of m holding
    [i/m, (i+1)/m], with partial weights at the quartiles (m = 3: (a + 4b + c) / 6).

    ``scipy.stats.trim_mean(x, 0.25)`` drops whole values instead and differs unless 4
    divides m (m = 3: the plain mean). NaN with no finite value.
    """
    try:
        x = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise TypeError(f"values must be numbers: {err}") from None
    if x.ndim != 1:
        raise ValueError(f"values must be 1-D, got shape {x.shape}")
    x = np.sort(x[np.isfinite(x)])
    m = x.size
    if m == 0:
        return math.nan
    lo = np.arange(m) / m
    w = np.clip(np.minimum(lo + 1.0 / m, 0.75) - np.maximum(lo, 0.25), 0.0, None)
    return float(np.sum(w * x) / np.sum(w))


__all__ = [
    "CI_LEVEL",
    "CI_METHOD",
    "CONTINUITY",
    "iqm",
    "paired_difference_interval",
    "pooled_paired_interval",
    "pooled_success_interval",
    "resolvable_difference",
    "success_interval",
]
