"""Two results files on the same episodes, compared episode by episode.

    python -m benchmarks.paired before.json after.json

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
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

from baselines.results_io import load_results
from baselines.stats import discordant_interval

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


def main(argv: list[str] | None = None) -> dict[str, dict[str, int]]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("a", help="results JSON of baselines.evaluate (before)")
    parser.add_argument("b", help="results JSON of baselines.evaluate (after)")
    args = parser.parse_args(argv)
    rows = paired(load_results(args.a), load_results(args.b))
    print(table(rows))
    return rows


if __name__ == "__main__":
    main()
