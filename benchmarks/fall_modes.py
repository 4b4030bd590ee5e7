"""How the robot falls, by suite: over to the side (roll) or on its nose or tail (pitch), and
after which push.

    python -m benchmarks.fall_modes results/scripted_pushed.json [--window 1.5] \\
        [--json falls.json]

Reads a results file of ``baselines.evaluate`` and reruns its fallen episodes (same suite,
split, layout index and env seed) with the file's own policy (its spec), reading the trunk's
roll and pitch after every control step. A fall is a *roll* fall when the trunk's roll is
larger than its pitch at the step the episode ends, else a *pitch* fall; its speed is the
trunk's mean forward (world x) velocity over the second before. On suites with pushes, a
fall *follows a push* when a push started within ``--window`` seconds before it; the push is
*lateral* when it points more across the trunk's heading than along it. FROG has only hip
and knee pitch joints, so nothing in its action spaces moves a foot sideways: a roll fall
after a lateral push is one that no step or amplitude residual can catch by stepping.
``docs/training.md`` quotes it.
"""

from __future__ import annotations

import argparse
import collections
import math
import statistics
import sys
from collections.abc import Sequence
from typing import Any

from baselines.cli import positive_seconds
from baselines.policies import policy_spec
from baselines.results_io import atomic_write_json
from baselines.rollout import make_env, run_episode
from baselines.suites import get_suite
from benchmarks.control_steps import each_control_step, rerun_inputs

SPEED_WINDOW = 1.0
"""Seconds before a fall over which its ``speed_before`` (the trunk's world x velocity, m/s)
is averaged."""


def roll_pitch_yaw(quat: Sequence[float]) -> tuple[float, float, float]:
    """Roll, pitch and yaw (rad, z-y-x Tait-Bryan angles) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(v) for v in quat)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def last_push(perturbation: dict[str, Any], t: float, yaw: float) -> tuple[float, bool] | None:
    """(seconds from the latest push's start to ``t``, whether it was lateral to the heading
    ``yaw``) of the latest push started at or before ``t``; None without one."""
    pushes = [
        (start, force)
        for start, force in zip(
            perturbation.get("push_times", []), perturbation.get("push_forces", []), strict=True
        )
        if start <= t
    ]
    if not pushes:
        return None
    start, (fx, fy) = max(pushes, key=lambda p: p[0])
    along = abs(fx * math.cos(yaw) + fy * math.sin(yaw))
    across = abs(-fx * math.sin(yaw) + fy * math.cos(yaw))
    return t - start, across > along


def fall_mode(env: Any, policy: Any, suite: Any, index: int, split: str) -> dict[str, Any]:
    """One episode rerun; its outcome and, if it fell, how (roll or pitch, the push before)."""
    sim = env.unwrapped.sim
    last: dict[str, Any] = {}
    speeds: list[tuple[float, float]] = []

    def record(ctrl: Any, result: Any) -> None:
        del ctrl, result
        last["t"] = float(sim.data.time)
        last["rpy"] = roll_pitch_yaw(sim.data.qpos[3:7])
        speeds.append((last["t"], float(sim.data.qvel[0])))

    with each_control_step(sim, record):
        figures = run_episode(env, policy, suite, index, split)
    row: dict[str, Any] = {"suite": suite.name, "index": index, "outcome": figures["outcome"]}
    if figures["outcome"] != "fell":
        return row
    roll, pitch, yaw = last["rpy"]
    push = last_push(figures.get("perturbation", {}), last["t"], yaw)
    row.update(
        t=last["t"],
        roll_deg=math.degrees(roll),
        pitch_deg=math.degrees(pitch),
        mode="roll" if abs(roll) > abs(pitch) else "pitch",
        speed_before=statistics.fmean(v for t, v in speeds if t >= last["t"] - SPEED_WINDOW),
        push_before_s=None if push is None else push[0],
        push_lateral=None if push is None else push[1],
    )
    return row


def summary(rows: Sequence[dict[str, Any]], window: float) -> str:
    """Per suite: episodes, falls, roll and pitch falls, the falls within ``window`` s of a
    push (lateral, and of those the roll falls), and the falls' median ``speed_before``."""
    by_suite: dict[str, list[dict[str, Any]]] = collections.defaultdict(list)
    for r in rows:
        by_suite[r["suite"]].append(r)
    head = (
        "suite",
        "episodes",
        "fell",
        "roll",
        "pitch",
        "after push",
        "lateral",
        "lat+roll",
        "speed",
    )
    lines = [f"{head[0]:<14}" + "".join(f"{h:>11}" for h in head[1:])]
    for name, eps in by_suite.items():
        falls = [r for r in eps if r["outcome"] == "fell"]
        pushed = [
            r for r in falls if r["push_before_s"] is not None and r["push_before_s"] <= window
        ]
        lateral = [r for r in pushed if r["push_lateral"]]
        counts = (
            len(eps),
            len(falls),
            sum(r["mode"] == "roll" for r in falls),
            sum(r["mode"] == "pitch" for r in falls),
            len(pushed),
            len(lateral),
            sum(r["mode"] == "roll" for r in lateral),
        )
        speed = statistics.median(r["speed_before"] for r in falls) if falls else math.nan
        lines.append(f"{name:<14}" + "".join(f"{c:>11}" for c in counts) + f"{speed:>11.2f}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.fall_modes", description=__doc__.splitlines()[0]
    )
    parser.add_argument("results", help="a results JSON of baselines.evaluate")
    parser.add_argument(
        "--window", type=positive_seconds, default=1.5, help="push-to-fall window (s)"
    )
    parser.add_argument("--json", help="write the per-episode figures to this file")
    args = parser.parse_args(argv)
    results, policy = rerun_inputs(parser, args)
    rows: list[dict[str, Any]] = []
    envs: dict[str, Any] = {}
    for ep in results["episodes"]:
        if ep["outcome"] != "fell":
            rows.append({"suite": ep["suite"], "index": ep["index"], "outcome": ep["outcome"]})
            continue
        suite = get_suite(ep["suite"])
        if suite.name not in envs:
            envs[suite.name] = make_env(policy, suite)
        rows.append(fall_mode(envs[suite.name], policy, suite, ep["index"], ep["split"]))
    for env in envs.values():
        env.close()
    print(f"falls by mode; 'after push': a push started at most {args.window:g} s before")
    print(summary(rows, args.window))
    if args.json is not None:
        atomic_write_json(
            args.json,
            {
                "results": args.results,
                "policy": policy_spec(policy),
                "window_s": args.window,
                "episodes": rows,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
