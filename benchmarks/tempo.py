"""Does a slower or faster gait alone help on a suite? The tempo probe.

    python -m benchmarks.tempo --suite weak slippery --scales 0.8 0.9 1.25 1.5 \\
        --split train --episodes 30 --workers 2

Evaluates the scripted baseline and :class:`baselines.handwritten.Tempo` at each
``--scales`` factor (both CPG periods that many times as long, the same footholds) on the
same episodes, and prints per suite each factor's paired difference from the baseline
(points, Tango's 95 % interval, :func:`benchmarks.paired.difference`). Choose on train or
validation layouts; the default split is ``train``. ``--out DIR`` keeps each results file
(``scripted.json``, ``tempo_x<scale>.json``).
"""

from __future__ import annotations

import argparse

from baselines.handwritten import Tempo
from benchmarks.constant_step import add_probe_flags, probe_main


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_probe_flags(parser)
    parser.add_argument("--scales", nargs="+", type=float, required=True, metavar="X")
    return probe_main(
        parser, argv, lambda a: a.scales, lambda a, x: Tempo(x), lambda x: f"tempo_x{x:g}.json",
        head=lambda a: "period x", label=lambda x: f"{x:g}",
    )  # fmt: skip


if __name__ == "__main__":
    main()
