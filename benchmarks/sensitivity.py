"""How much a millimetre changes an episode: the benchmark's noise floor.

    python -m benchmarks.sensitivity --suite sparse dense ditch noisy --episodes 20 \\
        --residual 0.001 --workers 2 --json sensitivity.json

Runs the scripted baseline twice on the same episodes of each suite (same layouts, same env
seeds): once as it is (zero step residual) and once with a constant step residual of
``--residual`` metres added to every leg's planned step in every period
(``FrogCrossFoothold-v0``). It reports, per suite, both success rates and the fraction of
episodes whose outcome (goal / stopped / fell / violation / timeout) differs, and of those
whose success differs.

A policy that stays within a millimetre of the baseline, as a freshly initialised PPO
residual does (SB3 starts the action mean near 0), differs from it by about this fraction
of episodes for no reason but the physics' sensitivity: a success-rate difference between
two entries within about ``2 sqrt(f / n)`` (f the fraction whose success flips, n the
episodes) is not evidence of a better policy.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from baselines.evaluate import evaluate
from baselines.handwritten import ConstantStep
from baselines.policies import ScriptedPolicy
from baselines.results_io import atomic_write_json
from baselines.suites import get_suite


def compare(
    base: dict[str, Any], other: dict[str, Any], suites: list[str]
) -> dict[str, dict[str, float]]:
    """Per suite: both success rates and the fraction of episodes whose outcome differs."""
    out: dict[str, dict[str, float]] = {}
    for suite in suites:
        a = [e for e in base["episodes"] if e["suite"] == suite]
        b = [e for e in other["episodes"] if e["suite"] == suite]
        assert [e["layout"] for e in a] == [e["layout"] for e in b], suite
        out[suite] = {
            "episodes": len(a),
            "success_baseline": float(np.mean([e["success"] for e in a])),
            "success_residual": float(np.mean([e["success"] for e in b])),
            "outcome_changed": float(
                np.mean([x["outcome"] != y["outcome"] for x, y in zip(a, b, strict=True)])
            ),
            "success_changed": float(
                np.mean([x["success"] != y["success"] for x, y in zip(a, b, strict=True)])
            ),
        }
    return out


def main(argv: list[str] | None = None) -> dict[str, dict[str, float]]:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--suite", nargs="+", default=["sparse", "dense", "ditch", "noisy"])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0, help="first layout index")
    parser.add_argument("--split", default="test", choices=("test", "validation", "train"))
    parser.add_argument("--residual", type=float, default=0.001, help="step residual (m)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--json", default=None, help="write the figures to this file")
    args = parser.parse_args(argv)
    try:
        for s in args.suite:
            get_suite(s)
        other = ConstantStep(args.residual, name=f"residual {args.residual:+g} m")
    except ValueError as err:
        parser.error(str(err))
    kw = {"seed": args.seed, "split": args.split, "workers": args.workers, "progress": False}
    base = evaluate(ScriptedPolicy(), args.suite, args.episodes, **kw)
    res = evaluate(other, args.suite, args.episodes, **kw)
    out = compare(base, res, args.suite)
    print(f"constant step residual {args.residual:+g} m, {args.split} split, {args.episodes} eps")
    head = f"{'suite':12s} {'baseline':>9s} {'residual':>9s} {'outcome changed':>16s}"
    print(head + f" {'success changed':>16s}")
    for suite, r in out.items():
        print(
            f"{suite:12s} {100 * r['success_baseline']:8.0f}% {100 * r['success_residual']:8.0f}% "
            f"{100 * r['outcome_changed']:15.0f}% {100 * r['success_changed']:15.0f}%"
        )
    n = sum(r["episodes"] for r in out.values())
    changed = {k: sum(r[k] * r["episodes"] for r in out.values()) for k in out[args.suite[0]]}
    print(
        f"{'all':12s} {'':9s} {'':9s} {changed['outcome_changed']:10.0f} of {n} "
        f"{changed['success_changed']:10.0f} of {n}"
    )
    if args.json:
        atomic_write_json(args.json, {"args": vars(args), "suites": out})
    return out


if __name__ == "__main__":
    main()
