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

from baselines.handwritten import AMPLITUDE_SHAPES, ConstantAmplitude
from benchmarks.constant_step import add_probe_flags, probe_main


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_probe_flags(parser)
    parser.add_argument(
        "--shapes", nargs="+", required=True, metavar="SHAPE", help=", ".join(AMPLITUDE_SHAPES)
    )
    parser.add_argument("--size", type=float, required=True, metavar="RAD")
    return probe_main(
        parser, argv, lambda a: a.shapes, lambda a, shape: ConstantAmplitude(shape, a.size),
        lambda shape: f"{shape}.json", head=lambda a: f"shape ({1000 * a.size:+g} mrad)",
        label=str,
    )  # fmt: skip


if __name__ == "__main__":
    main()
