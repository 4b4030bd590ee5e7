"""Does a constant amplitude residual help on a suite? ``benchmarks.constant_step`` for the
amplitude space.

    python -m benchmarks.constant_amplitude --suite slippery weak pushed \\
        --shapes longer shorter lean_forward lean_back spread narrow --size 0.03 \\
        --split train --episodes 30 --workers 2

Evaluates the scripted baseline and :class:`baselines.handwritten.ConstantAmplitude` of each
``--shapes`` entry (:data:`baselines.handwritten.AMPLITUDE_SHAPES`) at ``--size`` rad on the
same episodes, and prints per suite each shape's paired difference from the baseline
(points, Tango's 95 % interval). The per-control-step amplitude residual is the space that
could react within a step, where the per-period step residual cannot; a constant is the
simplest thing it can do. Choose on train or validation layouts (the default split is
``train``). ``--out DIR`` keeps each results file (``scripted.json``, ``<shape>.json``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from baselines import cli
from baselines.evaluate import evaluate
from baselines.handwritten import AMPLITUDE_SHAPES, ConstantAmplitude
from baselines.results_io import atomic_write_json
from baselines.suites import get_suite
from benchmarks.constant_step import table


def probe(
    suites: list[str], shapes: list[str], size: float, **run: Any
) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """(scripted results, {shape: results}) on the same episodes; ``run``: the keyword
    arguments of :func:`baselines.evaluate.evaluate` (episodes, seed, split, workers, ...)."""
    base = evaluate("scripted", suites, progress=False, **run)
    return base, {
        s: evaluate(ConstantAmplitude(s, size), suites, progress=False, **run) for s in shapes
    }


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suite", nargs="+", required=True, metavar="NAME")
    parser.add_argument(
        "--shapes", nargs="+", required=True, metavar="SHAPE", help=", ".join(AMPLITUDE_SHAPES)
    )
    parser.add_argument("--size", type=float, required=True, metavar="RAD")
    parser.add_argument("--split", choices=("train", "validation", "test"), default="train")
    cli.add_episode_flags(parser, episodes=30)
    cli.add_worker_flags(parser)
    parser.add_argument("--out", type=cli.writable_dir, help="folder for the results files")
    args = parser.parse_args(argv)
    cli.check_run_args(parser, args)
    try:
        for name in args.suite:
            get_suite(name)
        for s in args.shapes:
            ConstantAmplitude(s, args.size)
    except ValueError as err:
        parser.error(str(err))
    run = {k: getattr(args, k) for k in ("episodes", "seed", "split", "workers", "backend")}
    base, probes = probe(args.suite, args.shapes, args.size, ray_address=args.ray_address, **run)
    if args.out is not None:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "scripted.json", base)
        for s, r in probes.items():
            atomic_write_json(out / f"{s}.json", r)
    text = table(base, probes, head=f"shape ({1000 * args.size:+g} mrad)", label=str)
    print(text)
    return text


if __name__ == "__main__":
    main()
