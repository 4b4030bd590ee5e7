"""Does a constant step residual help on a suite? The simplest reachability probe.

    python -m benchmarks.constant_step --suite slippery weak pushed miscalibrated \\
        --split train --episodes 30 --steps -0.03 -0.015 0.015 0.03 --workers 2

Evaluates the scripted baseline and :class:`baselines.handwritten.ConstantStep` at each
``--steps`` value (m, every leg, every period) on the same episodes, and prints per suite
each constant's paired difference from the baseline (points, Tango's 95 % interval,
:func:`benchmarks.paired.difference`). Choose on train or validation layouts; the default
split is ``train``. ``--out DIR`` keeps each results file (``scripted.json``,
``step_<cm>.json``).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

from baselines import cli
from baselines.evaluate import evaluate
from baselines.handwritten import ConstantStep
from baselines.results_io import atomic_write_json
from baselines.suites import get_suite
from benchmarks.paired import difference, paired

K = TypeVar("K")


def probe(
    suites: list[str], keys: Sequence[K], make: Callable[[K], Any], **run: Any
) -> tuple[dict[str, Any], dict[K, dict[str, Any]]]:
    """(scripted results, {key: results of ``make(key)``}) on the same episodes; ``run``:
    the keyword arguments of :func:`baselines.evaluate.evaluate` (episodes, seed, split,
    workers, ...). Every probe script's evaluation."""
    base = evaluate("scripted", suites, progress=False, **run)
    return base, {k: evaluate(make(k), suites, progress=False, **run) for k in keys}


def table(
    base: dict[str, Any],
    probes: Mapping[Any, dict[str, Any]],
    head: str = "step (cm)",
    label: Callable[[Any], str] | None = None,
) -> str:
    """Rows: probes (``label(key)``, default the step in cm); columns: suites (and the total);
    cells: b - a [95 %] (points)."""
    name_of = label or (lambda s: f"{100 * s:+.1f}")
    rows = {k: paired(base, r) for k, r in probes.items()}
    suites = list(next(iter(rows.values()))) if rows else []
    width = max([len(head), *(len(name_of(k)) for k in rows)])
    lines = [f"{head:<{width}s} " + "".join(f"{name:>20s}" for name in suites)]
    for k, per_suite in rows.items():
        cells = []
        for name in suites:
            diff, lo, hi = difference(per_suite[name])
            cells.append(f"{f'{diff:+.0f} [{lo:+.0f}, {hi:+.0f}]':>20s}")
        lines.append(f"{name_of(k):>{width}s} " + "".join(cells))
    return "\n".join(lines)


def add_probe_flags(parser: argparse.ArgumentParser) -> None:
    """``--suite``, ``--split``, the episode and worker flags and ``--out`` (both probes)."""
    parser.add_argument("--suite", nargs="+", required=True, metavar="NAME")
    parser.add_argument("--split", choices=("train", "validation", "test"), default="train")
    cli.add_episode_flags(parser, episodes=30)
    cli.add_worker_flags(parser)
    parser.add_argument("--out", type=cli.writable_dir, help="folder for the results files")


def probe_args(
    parser: argparse.ArgumentParser, argv: list[str] | None, check: Callable[[Any], object]
) -> Any:
    """The parsed arguments; ``parser.error`` on a bad suite or on what ``check(args)``
    refuses with a ValueError."""
    args = parser.parse_args(argv)
    cli.check_run_args(parser, args)
    try:
        for name in args.suite:
            get_suite(name)
        check(args)
    except ValueError as err:
        parser.error(str(err))
    return args


def run_kwargs(args: Any) -> dict[str, Any]:
    """The keyword arguments of :func:`baselines.evaluate.evaluate` the flags give."""
    run = {k: getattr(args, k) for k in ("episodes", "seed", "split", "workers", "backend")}
    return {**run, "ray_address": args.ray_address}


def save(
    out: str | None,
    base: dict[str, Any],
    probes: Mapping[Any, dict[str, Any]],
    file_of: Callable[[Any], str],
) -> None:
    """With ``--out``: ``scripted.json`` and each probe's results as ``file_of(key)``."""
    if out is None:
        return
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_json(folder / "scripted.json", base)
    for key, results in probes.items():
        atomic_write_json(folder / file_of(key), results)


def probe_main(
    parser: argparse.ArgumentParser,
    argv: list[str] | None,
    keys: Callable[[Any], list[Any]],
    make: Callable[[Any, Any], Any],
    file_of: Callable[[Any], str],
    head: Callable[[Any], str],
    label: Callable[[Any], str] | None = None,
) -> str:
    """A probe script's run: parse ``argv`` (``parser`` has :func:`add_probe_flags` and the
    probe's own flags), evaluate the baseline and ``make(args, key)`` for each of
    ``keys(args)``, keep the results files (``--out``, ``file_of(key)``) and print the
    table (``head(args)``, ``label``); returns the table."""
    args = probe_args(parser, argv, lambda a: [make(a, k) for k in keys(a)])
    base, probes = probe(args.suite, keys(args), lambda k: make(args, k), **run_kwargs(args))
    save(args.out, base, probes, file_of)
    text = table(base, probes, head=head(args), label=label)
    print(text)
    return text


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_probe_flags(parser)
    parser.add_argument("--steps", nargs="+", type=float, required=True, metavar="M")
    return probe_main(
        parser, argv, lambda a: a.steps, lambda a, s: ConstantStep(s),
        lambda s: f"step_{100 * s:+g}cm.json", head=lambda a: "step (cm)",
    )  # fmt: skip


if __name__ == "__main__":
    main()
