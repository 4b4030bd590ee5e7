"""Two results files on the same episodes, compared episode by episode.

    python -m benchmarks.paired before.json after.json [after_seed1.json ...]

Reads two files of ``baselines.evaluate`` (e.g. the scripted baseline at two commits, or
with two controller configs) and pairs their episodes by (suite, split, layout index). Per
suite and in total it prints the successes of each, the episodes one side gained and lost,
and the falls, violation endings and stops of each. This is how the README's "paired"
comparisons (``62 -> 70 successes, 17 gained, 9 lost``) are counted: with a tenth to a
quarter of the episodes flipping from a millimetre (``benchmarks.sensitivity``: 11 % at
the current foot contact, 26 % with MuJoCo's default), a difference of
success rates means little without the gained/lost counts behind it. The last column is
the difference b - a in points with Tango's 95 % interval for paired proportions
(:func:`baselines.stats.discordant_interval`), the board's.

Given several "after" files (one per training seed of an entry), it prints each seed's table
and then, per suite, each seed's difference, their IQM (:func:`baselines.stats.iqm`, the
board's figure over seeds) and the board's pooled interval
(:func:`baselines.board.figures.paired_figure`), on the episodes every file holds: the
figures of issue 25's goal (3 seeds, IQM, lower end above 0).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

import numpy as np

from baselines.board.figures import paired_figure
from baselines.results_io import load_results
from baselines.stats import discordant_interval, iqm

COUNTS = ("episodes", "success_a", "success_b", "gained", "lost")
OUTCOMES = ("fell", "violation", "stopped")


def _by_episode(results: Mapping[str, Any]) -> dict[tuple[str, str, int], Mapping[str, Any]]:
    return {(e["suite"], e["split"], int(e["index"])): e for e in results["episodes"]}


def paired(a: Mapping[str, Any], b: Mapping[str, Any]) -> dict[str, dict[str, int]]:
    """Per suite (and ``"total"``), over the episodes both results hold: ``episodes``,
    ``success_a`` / ``success_b``, ``gained`` (failed in a, succeeded in b), ``lost``, and
    ``<outcome>_a`` / ``<outcome>_b`` for the outcomes of :data:`OUTCOMES`."""
    ea, eb = _by_episode(a), _by_episode(b)
    keys = sorted(set(ea) & set(eb))
    if not keys:
        raise ValueError("the two results files share no episode (suite, split, index)")
    names = [*COUNTS, *(f"{o}_{side}" for o in OUTCOMES for side in "ab")]
    out: dict[str, dict[str, int]] = {}
    for key in keys:
        x, y = ea[key], eb[key]
        row = out.setdefault(key[0], dict.fromkeys(names, 0))
        row["episodes"] += 1
        row["success_a"] += bool(x["success"])
        row["success_b"] += bool(y["success"])
        row["gained"] += (not x["success"]) and bool(y["success"])
        row["lost"] += bool(x["success"]) and not y["success"]
        for o in OUTCOMES:
            row[f"{o}_a"] += x["outcome"] == o
            row[f"{o}_b"] += y["outcome"] == o
    out["total"] = {n: sum(row[n] for row in out.values()) for n in names}
    return out


def difference(row: Mapping[str, int]) -> tuple[float, float, float]:
    """``(b - a, lo, hi)`` in points for a row of :func:`paired`: Tango's interval depends
    only on the discordant counts (``gained``, ``lost``) and the number of pairs."""
    diff, lo, hi = discordant_interval(row["gained"], row["lost"], row["episodes"])
    return 100.0 * diff, 100.0 * lo, 100.0 * hi


def table(rows: Mapping[str, Mapping[str, int]]) -> str:
    """The figures of :func:`paired` as a plain-text table (a -> b)."""
    head = f"{'suite':12s} {'n':>4s} {'success':>9s} {'+':>3s} {'-':>3s}" + "".join(
        f" {o:>9s}" for o in OUTCOMES
    )
    head += "  b-a [95 %] (points)"
    lines = [head]
    for suite, r in rows.items():
        line = f"{suite:12s} {r['episodes']:4d} {r['success_a']:4d}>{r['success_b']:<4d}"
        line += f" {r['gained']:3d} {r['lost']:3d}"
        line += "".join(f" {r[f'{o}_a']:4d}>{r[f'{o}_b']:<4d}" for o in OUTCOMES)
        diff, lo, hi = difference(r)
        line += f"  {diff:+.0f} [{lo:+.0f}, {hi:+.0f}]"
        lines.append(line)
    return "\n".join(lines)


def over_seeds(a: Mapping[str, Any], seeds: list[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per suite (and ``"total"``), over the episodes that ``a`` and every seed's results
    hold: ``episodes``, ``differences`` (each seed's b - a, points), their ``iqm`` and the
    ``pooled`` ``(mean, lo, hi)`` (points) of the board's
    :func:`baselines.board.figures.paired_figure` (Tango's interval, pooled over seeds)."""
    if not seeds:
        raise ValueError("seeds must hold at least one results file")
    maps = [_by_episode(r) for r in (a, *seeds)]
    keys = sorted(set.intersection(*(set(m) for m in maps)))
    if not keys:
        raise ValueError("the results files share no episode (suite, split, index)")
    groups: dict[str, list[tuple[str, str, int]]] = {}
    for key in keys:
        groups.setdefault(key[0], []).append(key)
    groups["total"] = keys
    out: dict[str, dict[str, Any]] = {}
    for suite, ks in groups.items():
        base = np.array([bool(maps[0][k]["success"]) for k in ks])
        pairs = [(np.array([bool(m[k]["success"]) for k in ks]), base) for m in maps[1:]]
        fig = paired_figure(pairs)  # the board's computation
        diffs = [100.0 * d for d in fig["per_seed"]]
        mean, (lo, hi) = fig["mean"], fig["ci95"]
        out[suite] = {
            "episodes": len(ks),
            "differences": diffs,
            "iqm": iqm(diffs),
            "pooled": (100.0 * mean, 100.0 * lo, 100.0 * hi),
        }
    return out


def seeds_table(rows: Mapping[str, Mapping[str, Any]]) -> str:
    """The figures of :func:`over_seeds` as a plain-text table."""
    lines = [f"{'suite':12s} {'n':>4s}  per seed (points)     IQM   pooled b-a [95 %]"]
    for suite, r in rows.items():
        each = " ".join(f"{d:+4.0f}" for d in r["differences"])
        mean, lo, hi = r["pooled"]
        lines.append(
            f"{suite:12s} {r['episodes']:4d}  {each:20s} {r['iqm']:+5.1f}"
            f"   {mean:+.0f} [{lo:+.0f}, {hi:+.0f}]"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("a", help="results JSON of baselines.evaluate (before)")
    parser.add_argument(
        "b", nargs="+", help="results JSON of baselines.evaluate (after; one per training seed)"
    )
    args = parser.parse_args(argv)
    a = load_results(args.a)
    bs = [load_results(path) for path in args.b]
    if len(bs) == 1:
        rows = paired(a, bs[0])
        print(table(rows))
        return rows
    for path, b in zip(args.b, bs, strict=True):
        print(f"== {path}")
        print(table(paired(a, b)))
    summary = over_seeds(a, bs)
    print(f"== {len(bs)} seeds")
    print(seeds_table(summary))
    return summary


if __name__ == "__main__":
    main()
