"""An entry's figures from its per-episode results, and its success paired with the baseline.

Every entry runs the same test episodes of every suite, one results file
(:func:`baselines.evaluate.evaluate`) per policy (one per training seed of a learned entry).

* Rates (success, falls; 0/1 per episode): one policy, the Clopper-Pearson (exact binomial)
  interval (:func:`baselines.stats.success_interval`); K seeds, the seeds' mean rate with
  :func:`baselines.stats.pooled_success_interval` (Clopper-Pearson on their mean count over
  the n episodes). Both have tested coverage (``docs/statistics.md``).
* Other figures: one policy, the mean over episodes with a percentile-bootstrap interval
  (:func:`baselines.metrics.bootstrap_ci`); K seeds, the IQM of the per-seed means
  (:func:`baselines.stats.iqm`) with a two-level bootstrap (seeds resampled, then each drawn
  seed's episodes). Episodes where a figure is undefined (NaN) do not count toward it.
* Against the baseline (:func:`paired_with_baseline`): each entry's success minus the
  ``scripted`` entry's on the same episodes, with Tango's continuity-corrected score
  interval for paired proportions (:func:`baselines.stats.paired_difference_interval`,
  pooled over seeds by :func:`baselines.stats.pooled_paired_interval`) and the number of
  pairs that flip: the test behind a claim such as "beats the baseline by 10 points", for
  which two independent intervals of 20 episodes are far too wide.
  :func:`baselines.stats.resolvable_difference` says how small a difference the episodes
  can show at all.

With several seeds a rate and a paired difference are the seeds' mean, the figure their
pooled interval covers; the other figures are the IQM across seeds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np

from baselines import metrics, stats
from baselines.board.entries import BASELINE, FIGURES, RATE_FIGURES
from baselines.formatting import as_float
from baselines.results_io import load_results

STATISTICS: Final = "exact-2"
"""Which statistics a board's figures hold (``board["config"]["statistics"]``); a board
without the key holds the percentile-bootstrap figures of earlier versions, ``exact-1``
the two-level bootstrap that resampled each seed's episodes separately."""
KNOWN_STATISTICS: Final = ("exact-1", STATISTICS)
"""The versions a board may hold (re-rendering one recomputes it with :data:`STATISTICS`)."""
CI_METHOD: Final = (
    "rates (success, falls): Clopper-Pearson exact binomial interval; K > 1 seeds: the seeds' "
    "mean rate, Clopper-Pearson on their mean count over the n episodes. Other figures: "
    f"percentile bootstrap of the mean ({metrics.BOOTSTRAP_RESAMPLES} resamples, seed "
    f"{metrics.BOOTSTRAP_SEED}); K > 1 seeds: IQM of per-seed means, two-level bootstrap "
    "(one episode resample shared by the seeds, which ran the same episodes, then the "
    "seeds). Paired success: Tango's score interval with a continuity "
    "correction; K > 1 seeds: the seeds' mean difference, Tango's on their mean discordant "
    "counts. 95 %"
)
"""``board["config"]["ci_method"]`` of a board with :data:`STATISTICS`."""

Results = Mapping[str, Any]
"""A results dict of :func:`baselines.evaluate.evaluate` (or read back by
:func:`baselines.results_io.load_results`)."""


def episode_values(results: Results, suite: str, figure: str) -> list[float]:
    """The figure of every episode of ``suite``, in index order (NaN where undefined).

    A rate figure is a bool per episode and becomes 0.0 or 1.0 here, explicitly: it is the
    one place a flag is read as a number.
    """
    episodes = sorted(
        (e for e in results["episodes"] if e["suite"] == suite), key=lambda e: int(e["index"])
    )
    if figure in RATE_FIGURES:
        return [1.0 if _flag(e[figure], figure) else 0.0 for e in episodes]
    return [as_float(e[figure]) for e in episodes]


def _flag(value: Any, figure: str) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"episode {figure}={value!r} must be true or false")
    return bool(value)


def _base_record(means: list[float], n_episodes: int, n_seeds: int) -> dict[str, Any]:
    finite = [m for m in means if math.isfinite(m)]
    return {
        "per_seed": means,
        "n_seeds": n_seeds,
        "n_episodes": n_episodes,
        "spread": [min(finite), max(finite)] if finite else [math.nan, math.nan],
    }


def rate_figure(per_seed: Sequence[Sequence[float]]) -> dict[str, Any]:
    """A rate's record from each seed's 0/1 episode values (every seed the same episodes)."""
    seeds = [np.asarray(v, dtype=np.float64) for v in per_seed]
    ks, ns = [int(v.sum()) for v in seeds], [int(v.size) for v in seeds]
    means = [k / n if n else math.nan for k, n in zip(ks, ns, strict=True)]
    out = _base_record(means, sum(ns), sum(n > 0 for n in ns))
    if len(seeds) == 1:
        mean, lo, hi = stats.success_interval(ks[0], ns[0])
        interval = "clopper-pearson"
    else:
        mean, lo, hi = stats.pooled_success_interval(ks, ns)
        interval = "pooled clopper-pearson"
    return {**out, "aggregate": "mean", "interval": interval, "mean": mean, "ci95": [lo, hi]}


def value_figure(
    per_seed: Sequence[Sequence[float]],
    resamples: int = metrics.BOOTSTRAP_RESAMPLES,
    seed: int = metrics.BOOTSTRAP_SEED,
    level: float = metrics.CI_LEVEL,
) -> dict[str, Any]:
    """A continuous figure's record from each seed's episode values (NaN left out).

    One seed: mean over episodes and percentile-bootstrap CI. K seeds: IQM of the per-seed
    means and a two-level bootstrap CI; seeds without a finite value are left out.
    """
    seeds = [np.asarray(v, dtype=np.float64) for v in per_seed]
    seeds = [v[np.isfinite(v)] for v in seeds]
    means = [float(v.mean()) if v.size else math.nan for v in seeds]
    seeds = [v for v in seeds if v.size]
    out = _base_record(means, int(sum(v.size for v in seeds)), len(seeds))
    out["aggregate"] = "mean" if len(per_seed) <= 1 else "iqm"
    out["interval"] = "bootstrap" if len(per_seed) <= 1 else "two-level bootstrap"
    if not seeds:
        return {**out, "mean": math.nan, "ci95": [math.nan, math.nan]}
    if len(per_seed) <= 1:
        mean, lo, hi, _ = metrics.bootstrap_ci(seeds[0], resamples, seed, level)
        return {**out, "mean": mean, "ci95": [lo, hi]}
    raw = [np.asarray(v, dtype=np.float64) for v in per_seed]
    if len({v.size for v in raw}) == 1:
        values = _same_episodes_replicates(raw, resamples, seed)
        out["interval"] = "two-level bootstrap, same episodes"
    else:
        values = _independent_replicates(seeds, resamples, seed)
    alpha = (1.0 - level) / 2.0
    values = values[np.isfinite(values)]
    lo, hi = np.quantile(values, [alpha, 1.0 - alpha])
    centre = stats.iqm([m for m in means if math.isfinite(m)])
    return {**out, "mean": centre, "ci95": [float(min(lo, centre)), float(max(hi, centre))]}


def _same_episodes_replicates(
    per_seed: Sequence[np.ndarray], resamples: int, seed: int
) -> np.ndarray:
    """Bootstrap replicates of the IQM across seeds when every seed ran the same episodes
    (the board: test layouts 0..n-1 for every seed, NaN where a figure is undefined).

    Each replicate draws one episode resample and applies it to every seed, then draws the
    seeds: the layouts are shared by the seeds, so resampling them separately per seed would
    count each layout once per seed and make the interval narrower than the episodes allow
    (three identical seeds would get a sqrt(3) narrower interval than one).
    """
    rng = np.random.default_rng(seed)
    values = np.vstack(per_seed)  # (seeds, episodes)
    k, n = values.shape
    idx = rng.integers(0, n, size=(resamples, n))
    drawn = values[:, idx]  # (seeds, resamples, episodes)
    finite = np.isfinite(drawn)
    counts = finite.sum(axis=2)
    sums = np.where(finite, drawn, 0.0).sum(axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        boot = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)  # (seeds, resamples)
    pick = rng.integers(0, k, size=(resamples, k))
    chosen = boot[pick, np.arange(resamples)[:, None]]  # (resamples, k)
    return np.array([_finite_iqm(row) for row in chosen])


def _independent_replicates(
    per_seed: Sequence[np.ndarray], resamples: int, seed: int
) -> np.ndarray:
    """Bootstrap replicates of the IQM across seeds whose episodes differ: seeds drawn with
    replacement, each with its own episode resample (finite values only)."""
    rng = np.random.default_rng(seed)
    k = len(per_seed)
    # boot[i, b, j]: mean of an episode resample of seed i, for slot j of replicate b;
    # replicate b draws seeds pick[b, :] (with replacement), each with its own resample.
    boot = np.stack(
        [v[rng.integers(0, v.size, size=(resamples, k, v.size))].mean(axis=2) for v in per_seed]
    )
    pick = rng.integers(0, k, size=(resamples, k))
    drawn = boot[pick, np.arange(resamples)[:, None], np.arange(k)[None, :]]
    return np.apply_along_axis(stats.iqm, 1, drawn)


def _finite_iqm(row: np.ndarray) -> float:
    finite = row[np.isfinite(row)]
    return stats.iqm(finite) if finite.size else math.nan


def entry_suites(runs: Sequence[Results], suites: Sequence[str]) -> dict[str, Any]:
    """``{suite: {figure: record, "outcomes": counts}}`` of an entry's results (one per seed)."""
    out: dict[str, Any] = {}
    for suite in suites:
        figs: dict[str, Any] = {}
        for fig, *_ in FIGURES:
            values = [episode_values(r, suite, fig) for r in runs]
            figs[fig] = rate_figure(values) if fig in RATE_FIGURES else value_figure(values)
        outcomes: dict[str, int] = {}
        for r in runs:  # a suite the policy's env refuses has no summary: no outcomes
            for k, v in r["summary"].get(suite, {}).get("outcomes", {}).items():
                outcomes[k] = outcomes.get(k, 0) + int(v)
        figs["outcomes"] = outcomes
        out[suite] = figs
    return out


def _success_by_episode(results: Results) -> dict[tuple[str, int], bool]:
    """(suite, index) -> success of every episode of a results dict."""
    return {
        (e["suite"], int(e["index"])): _flag(e["success"], "success") for e in results["episodes"]
    }


def paired_with_baseline(
    runs_by_entry: Mapping[str, Sequence[Results]],
    suites: Sequence[str],
    baseline: str = BASELINE,
) -> dict[str, dict[str, dict[str, Any]]]:
    """Success of every entry minus the baseline's, paired episode by episode, per suite.

    ``mean``: the mean over seeds of the per-seed mean difference (-1, 0 or +1 per episode);
    ``ci95``: Tango's interval (pooled over seeds); ``flips``: the pairs whose success
    differs, ``pairs``: all pairs. {} without the baseline entry.
    """
    if baseline not in runs_by_entry:
        return {}
    (base_run,) = runs_by_entry[baseline]
    base = _success_by_episode(base_run)
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for name, runs in runs_by_entry.items():
        if name == baseline:
            continue
        per_run = [_success_by_episode(r) for r in runs]
        per_suite: dict[str, dict[str, Any]] = {}
        for suite in suites:
            pairs = [
                (
                    np.array([v for k, v in sorted(run.items()) if k[0] == suite and k in base]),
                    np.array([base[k] for k in sorted(run) if k[0] == suite and k in base]),
                )
                for run in per_run
            ]
            per_suite[suite] = paired_figure(pairs)
        out[name] = per_suite
    return out


def paired_figure(pairs: list[tuple[np.ndarray, np.ndarray]]) -> dict[str, Any]:
    """A paired difference's record from each seed's (entry, baseline) 0/1 arrays on the
    same episodes: ``per_seed`` means of entry - baseline, ``mean`` and ``ci95`` (Tango's
    interval; pooled over seeds for several), ``pairs`` and ``flips``."""
    diffs = [a.astype(np.float64) - b.astype(np.float64) for a, b in pairs]
    means = [float(d.mean()) if d.size else math.nan for d in diffs]
    out = _base_record(means, sum(d.size for d in diffs), sum(d.size > 0 for d in diffs))
    if len(pairs) == 1:
        mean, lo, hi = stats.paired_difference_interval(*pairs[0])
        interval = "tango"
    else:
        mean, lo, hi = stats.pooled_paired_interval(pairs)
        interval = "pooled tango"
    out.update(aggregate="mean", interval=interval, mean=mean, ci95=[lo, hi])
    out["pairs"] = int(sum(d.size for d in diffs))
    out["flips"] = int(sum(int(np.count_nonzero(d)) for d in diffs))
    return out


def resolvable(n_episodes: int) -> float:
    """The smallest paired success difference ``n_episodes`` episodes can tell from 0."""
    return stats.resolvable_difference(n_episodes)


def load_runs(board: Mapping[str, Any]) -> dict[str, list[dict[str, Any]]] | list[str]:
    """The results of every policy of the board (entry -> one per seed), read from the files
    its entries name; the list of the files that are missing or unreadable instead, if any."""
    runs: dict[str, list[dict[str, Any]]] = {}
    problems: list[str] = []
    for name, entry in board["entries"].items():
        runs[name] = []
        for policy in entry["policies"]:
            path = Path(policy["results"])
            if not path.is_file():
                problems.append(f"{path} not found")
                continue
            try:
                runs[name].append(load_results(path))
            except ValueError as err:
                problems.append(str(err))
    return problems if problems else runs
