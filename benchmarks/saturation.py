"""How often the joint motors run at their torque limit, by episode outcome.

    python -m benchmarks.saturation results/scripted_weak.json [--policy scripted] \\
        [--tail 2.0] [--json saturation.json]

Reads a results file of ``baselines.evaluate`` and reruns its episodes (same suite, split,
layout index and env seed) with ``--policy`` (default: the scripted baseline). After every
control step it reads each actuator's force against the torque limit the episode's model
has (the ``weak`` suite scales it). A motor is *saturated* at a control step when its force
is within ``SATURATED`` of the limit. Per outcome (goal, fell, violation, ...) the script
prints the episodes' mean share of control steps with a saturated hip and with a saturated
knee, over the whole episode and over its last ``--tail`` seconds. ``docs/training.md``
("Why the weak suite is out of reach") quotes it.
"""

from __future__ import annotations

import argparse
import collections
import statistics
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.cli import positive_seconds
from baselines.results_io import atomic_write_json
from baselines.rollout import make_env, run_episode
from baselines.suites import get_suite
from benchmarks.control_steps import each_control_step, rerun_inputs

SATURATED = 0.999
"""A force at or above this share of the torque limit counts as saturated."""
HIPS, KNEES = slice(0, 8, 2), slice(1, 8, 2)
"""The hips and the knees among the actuators in ``JOINT_NAMES`` order (hip, knee per leg)."""


def episode_saturation(
    env: Any, policy: Any, suite: Any, index: int, split: str, tail: float
) -> dict[str, Any]:
    """One episode rerun; its outcome and saturated shares (whole episode and last ``tail``
    s), recorded after every control step (:func:`benchmarks.control_steps.each_control_step`)."""
    sim = env.unwrapped.sim
    acts = sim.ids.actuators  # JOINT_NAMES order
    rows: list[tuple[float, bool, bool]] = []

    def record(ctrl: Any, result: Any) -> None:
        del ctrl, result
        limit = sim.model.actuator_forcerange[acts, 1]  # the episode's (weak: scaled)
        sat = np.abs(sim.data.actuator_force[acts]) >= SATURATED * limit
        rows.append((float(sim.data.time), bool(sat[HIPS].any()), bool(sat[KNEES].any())))

    with each_control_step(sim, record):
        figures = run_episode(env, policy, suite, index, split)
    t = np.array([r[0] for r in rows])
    hip = np.array([r[1] for r in rows])
    knee = np.array([r[2] for r in rows])
    last = t >= t[-1] - tail
    return {
        "index": index,
        "outcome": figures["outcome"],
        "hip": float(hip.mean()),
        "knee": float(knee.mean()),
        "hip_tail": float(hip[last].mean()),
        "knee_tail": float(knee[last].mean()),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.saturation", description=__doc__.splitlines()[0]
    )
    parser.add_argument("results", help="a results JSON of baselines.evaluate")
    parser.add_argument("--policy", default="scripted", help="policy spec or run folder")
    parser.add_argument(
        "--tail", type=positive_seconds, default=2.0, help="seconds before the end (s)"
    )
    parser.add_argument("--json", help="write the per-episode figures to this file")
    args = parser.parse_args(argv)
    results, policy = rerun_inputs(parser, args, args.policy)
    per_outcome: dict[str, list[dict[str, Any]]] = collections.defaultdict(list)
    rows = []
    for ep in results["episodes"]:
        suite = get_suite(ep["suite"])
        env = make_env(policy, suite)
        row = episode_saturation(env, policy, suite, ep["index"], ep["split"], args.tail)
        env.close()
        per_outcome[row["outcome"]].append(row)
        rows.append(row)
    print(f"share of control steps with a motor at its torque limit (last {args.tail:g} s)")
    print(f"{'outcome':<12}{'episodes':>9}{'hip':>8}{'knee':>8}{'hip tail':>10}{'knee tail':>10}")
    for outcome, eps in sorted(per_outcome.items()):
        means = [
            statistics.fmean(e[k] for e in eps) for k in ("hip", "knee", "hip_tail", "knee_tail")
        ]
        print(
            f"{outcome:<12}{len(eps):>9}"
            + "".join(f"{m:>8.2f}" for m in means[:2])
            + "".join(f"{m:>10.2f}" for m in means[2:])
        )
    if args.json is not None:
        atomic_write_json(
            args.json,
            {"results": args.results, "policy": args.policy, "tail_s": args.tail, "episodes": rows},
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
