"""CPU cost of the native vector env against N single envs stepped in a loop (issue 24).

Runs the scripted baseline (zero-residual ``FrogCrossFoothold-v0``, dense suite's env
settings, robot i on dense test layout i with its episode seed) for ``--periods`` env steps
(gait periods) per robot, at each N of ``--n`` (default 1 and 8), two ways:

* ``vector``: ``gym.make_vec(..., vectorization_mode="vector_entry_point")``, one
  ``step`` per period for all N robots (NEXT_STEP autoreset);
* ``loop``: N ``gym.make`` envs, each stepped in a Python loop (reset when it ends).

and reports process CPU time (``time.process_time``: other processes on a shared machine do
not count) per simulated robot-second, and its inverse, for each. The vector env steps its
robots in lockstep with their CPG and joint-target work batched
(:class:`frog_env.vector.LockstepEnvs`), so ``vector_over_loop`` (its CPU per simulated
second over the loop's) is near 1 at N = 1 and falls with N (``docs/design.md``, section
7). Rounds alternate the two ways; each figure is the best (least disturbed) round. Usage::

    python -m benchmarks.vector_rate [--n 1 8] [--periods 20] [--rounds 2] [--json OUT]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from typing import Any, Final

import gymnasium as gym
import numpy as np

import frog_env  # noqa: F401
from baselines.provenance import code_source, machine
from baselines.results_io import atomic_write_json
from baselines.suites import DENSE

ENV_ID: Final = "frog_env/FrogCrossFoothold-v0"
WAYS: Final = ("vector", "loop")
NOTE: Final = (
    "the vector env steps its robots in lockstep, their CPG and joint-target work batched "
    "(frog_env.lockstep); the loop steps N single envs one after the other"
)


def _start(n: int) -> tuple[list[Any], list[int]]:
    """Dense test layouts ``0 .. n - 1`` and their episode seeds."""
    return [DENSE.layout(i, "test") for i in range(n)], [
        DENSE.episode_seed(i, "test") for i in range(n)
    ]


def run_vector(n: int, periods: int) -> tuple[float, float]:
    """(CPU s, simulated robot-s) of ``periods`` vector steps of ``n`` robots."""
    layouts, seeds = _start(n)
    venv = gym.make_vec(
        ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **DENSE.env_kwargs
    )
    zero = np.zeros(venv.action_space.shape, np.float32)
    cpu0 = time.process_time()
    _, info = venv.reset(seed=seeds, options={"layout": layouts})
    prev = info["time"].copy()
    ended = np.zeros(n, bool)
    sim = 0.0
    for _ in range(periods):
        _, _, term, trunc, info = venv.step(zero)
        now = info["time"]
        sim += float(np.where(ended, 0.0, now - prev).sum())  # a reset step simulates nothing
        prev, ended = now.copy(), term | trunc
    cpu = time.process_time() - cpu0
    venv.close()
    return cpu, sim


def run_loop(n: int, periods: int) -> tuple[float, float]:
    """(CPU s, simulated robot-s) of ``n`` single envs stepped ``periods`` times each."""
    layouts, seeds = _start(n)
    envs = [gym.make(ENV_ID, **DENSE.env_kwargs) for _ in range(n)]
    zero = np.zeros(envs[0].action_space.shape, np.float32)
    cpu0 = time.process_time()
    prev = [
        float(env.reset(seed=s, options={"layout": lay})[1]["time"])
        for env, s, lay in zip(envs, seeds, layouts, strict=True)
    ]
    sim = 0.0
    for _ in range(periods):
        for i, env in enumerate(envs):
            _, _, term, trunc, info = env.step(zero)
            sim += float(info["time"]) - prev[i]
            prev[i] = float(info["time"])
            if term or trunc:
                prev[i] = float(env.reset()[1]["time"])
    cpu = time.process_time() - cpu0
    for env in envs:
        env.close()
    return cpu, sim


def measure(ns: Sequence[int], periods: int, rounds: int) -> dict[str, Any]:
    """Each N, each way, ``rounds`` times alternating; the best round of each."""
    run = {"vector": run_vector, "loop": run_loop}
    run_vector(1, 1)  # warm-up: imports, first-call costs
    out: dict[str, Any] = {}
    for n in ns:
        best: dict[str, dict[str, float]] = {}
        for _ in range(rounds):
            for way in WAYS:
                cpu, sim = run[way](n, periods)
                per = cpu / sim
                if way not in best or per < best[way]["cpu_per_sim_s"]:
                    best[way] = {
                        "cpu_s": cpu,
                        "simulated_robot_s": sim,
                        "cpu_per_sim_s": per,
                        "sim_s_per_cpu_s": sim / cpu,
                    }
        out[str(n)] = {
            **best,
            "vector_over_loop": best["vector"]["cpu_per_sim_s"] / best["loop"]["cpu_per_sim_s"],
        }
    return {
        "env_id": ENV_ID,
        "suite": DENSE.name,
        "periods": periods,
        "rounds": rounds,
        "per_n": out,
        "note": NOTE,
        "machine": machine(),
        "source": code_source(),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.vector_rate", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--n", type=int, nargs="+", default=[1, 8], help="robot counts")
    parser.add_argument("--periods", type=int, default=20, help="env steps per robot")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds")
    parser.add_argument("--json", help="write the results to this file")
    args = parser.parse_args(argv)
    for flag, value in (("--periods", args.periods), ("--rounds", args.rounds)):
        if value < 1:
            parser.error(f"{flag} must be >= 1, got {value}")
    bad = [n for n in args.n if n < 1]
    if bad:
        parser.error(f"--n must be robot counts >= 1, got {bad}")
    res = measure(args.n, args.periods, args.rounds)
    for n, r in res["per_n"].items():
        v, lp = r["vector"], r["loop"]
        print(
            f"N = {n:>3}: vector {v['cpu_per_sim_s'] * 1e3:6.1f} ms CPU per simulated s "
            f"(x{v['sim_s_per_cpu_s']:.1f}), loop {lp['cpu_per_sim_s'] * 1e3:6.1f} ms "
            f"(x{lp['sim_s_per_cpu_s']:.1f}): vector/loop {r['vector_over_loop']:.3f}"
        )
    if args.json:
        atomic_write_json(args.json, res)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
