"""Two checkouts' scripted throughput, measured at the same time on the two cores.

On a VM whose speed drifts by tens of percent within minutes, two commits timed one after
the other compare the VM's moments more than the code. This runs one worker process per
checkout *simultaneously*, each pinned to its own core (``os.sched_setaffinity``), and
swaps the cores every pair, so both see the same machine; the ratio within a pair is the
figure, and the median over pairs the summary. Each worker steps N scripted robots in
lockstep (each checkout's own :class:`benchmarks.throughput.ScriptedRobots`, dense test
layouts) for ``--steps`` env steps after a warm-up and reports robot-seconds simulated per
CPU second::

    python -m benchmarks.side_by_side /path/to/other/checkout --n 32 --steps 50 --pairs 4

``/path/to/other/checkout`` is, for example, ``git worktree add /tmp/base <commit>``.
The ratio is this checkout's rate over the other's (above 1: this checkout is faster).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from baselines.cli import bounded_int
from baselines.provenance import code_source, machine, versions
from baselines.results_io import atomic_write_json, check_writable

HERE = Path(__file__).resolve().parents[1]
WARM_UP = 5
"""Env steps before the timed ones (imports, first resets and caches are not timed)."""


_WORKER = """
import json, os, time
os.sched_setaffinity(0, {{{core}}})
from baselines.suites import get_suite
from benchmarks.throughput import ScriptedRobots
robots = ScriptedRobots({n}, get_suite("dense"), max({n}, 3))
for _ in range({warm_up}):
    robots.step_all()
sim, cpu0 = 0.0, time.process_time()
for _ in range({steps}):
    sim += robots.step_all()[0]
cpu = time.process_time() - cpu0
robots.close()
print(json.dumps({{"robot_sim_s": sim, "cpu_s": cpu}}))
"""
"""One worker: ``n`` scripted robots of the checkout it runs in (its ``PYTHONPATH``),
pinned to ``core``; prints robot-seconds simulated and CPU seconds of the timed steps."""


def _launch(tree: Path, core: int, n: int, steps: int) -> subprocess.Popen[str]:
    code = _WORKER.format(core=core, n=n, steps=steps, warm_up=WARM_UP)
    env = {**os.environ, "PYTHONPATH": str(tree)}
    return subprocess.Popen(
        [sys.executable, "-c", code], cwd=tree, env=env, stdout=subprocess.PIPE, text=True
    )


def compare(other: Path, n: int, steps: int, pairs: int) -> dict[str, Any]:
    """``pairs`` simultaneous runs of this checkout and ``other``, cores swapped each pair."""
    rows = []
    for k in range(pairs):
        mine_core, other_core = (0, 1) if k % 2 == 0 else (1, 0)
        procs = [_launch(HERE, mine_core, n, steps), _launch(other, other_core, n, steps)]
        outs = []
        for p in procs:
            out, _ = p.communicate()
            if p.returncode != 0:
                raise SystemExit(f"a worker failed (exit {p.returncode})")
            outs.append(json.loads(out.strip().splitlines()[-1]))
        mine, theirs = (o["robot_sim_s"] / o["cpu_s"] for o in outs)
        rows.append({"this": mine, "other": theirs, "ratio": mine / theirs, "core": mine_core})
        print(f"pair {k + 1}: this {mine:7.1f}  other {theirs:7.1f}  ratio {mine / theirs:.3f}")
    ratios = [r["ratio"] for r in rows]
    return {
        "n": n,
        "steps": steps,
        "other": str(other),
        "pairs": rows,
        "median_ratio": statistics.median(ratios),
        "min_ratio": min(ratios),
        "max_ratio": max(ratios),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.side_by_side", description=__doc__.splitlines()[0]
    )
    parser.add_argument("other", type=Path, help="the other checkout (a git worktree)")
    parser.add_argument("--n", type=bounded_int(1, 1024), default=32, help="robots in lockstep")
    parser.add_argument("--steps", type=bounded_int(1, 100_000), default=50, help="timed env steps")
    parser.add_argument("--pairs", type=bounded_int(1, 100), default=4, help="simultaneous pairs")
    parser.add_argument("--json", help="write the results to this file")
    args = parser.parse_args(argv)
    if not (args.other / "frog_env").is_dir():
        parser.error(f"other={str(args.other)!r} is not a frog-env checkout (no frog_env/)")
    if len(os.sched_getaffinity(0)) < 2:
        parser.error("side_by_side needs two cores to pin the two workers to")
    if args.json is not None:
        try:
            check_writable(args.json, "--json")
        except ValueError as err:
            parser.error(str(err))
    res = compare(args.other.resolve(), args.n, args.steps, args.pairs)
    res.update(
        this=str(HERE),
        this_code=code_source(HERE),
        other_code=code_source(args.other),
        machine=machine(),
        versions=versions(),
    )
    print(
        f"median ratio {res['median_ratio']:.3f} "
        f"(min {res['min_ratio']:.3f}, max {res['max_ratio']:.3f}) over {args.pairs} pairs"
    )
    if args.json is not None:
        atomic_write_json(args.json, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
