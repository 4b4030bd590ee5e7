"""Learning curves: validation success against training samples, with intervals and the
baseline as a line.

A training run's validation (``train.callbacks.ValidationCallback``) runs the same
``eval_episodes`` validation episodes at every evaluation, the first one at t = 0. Each
point here is that evaluation's success count with its Clopper-Pearson 95 % interval
(:func:`baselines.stats.success_interval`, the board's interval for one policy). The
baseline line is the t = 0 evaluation when the run starts from the paper's controller bit
for bit: a residual env (``FrogCrossFoothold-v0``, ``FrogCrossAmplitude-v0``) with a
zero-initialised actor (``zero_init_actor``), whose untrained output is a zero residual.
A run that does not start there (``FrogCross-v0``, or the actor left at SB3's init) has no
baseline line: its t = 0 is not the baseline.

``python -m baselines.curves baselines/models --out docs/figures/learning_curves.png`` draws
the committed models' curves, one panel per entry (run folders named ``ENTRY__seedK``), one
line per training seed; ``train.ppo``/``sac``/``td3`` draw each run's own
``learning_curve.png`` with :func:`plot_run`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

from baselines import stats
from baselines.cli import existing_dir, writable_file

RESIDUAL_ENVS: Final = ("frog_env/FrogCrossFoothold-v0", "frog_env/FrogCrossAmplitude-v0")
"""Env ids whose zero action is the scripted baseline."""
CURVE_FILE: Final = "learning_curve.csv"
CONFIG_FILE: Final = "config.json"
FIGURE_SUFFIXES: Final = (".png", ".svg", ".pdf")
SEED_MARK: Final = "__seed"
"""Run folders ``ENTRY__seedK`` (the leaderboard's and ``baselines/models``'s layout)."""


@dataclass(frozen=True)
class Curve:
    """One run's validation successes: ``successes[i]`` of ``episodes`` at ``timesteps[i]``."""

    label: str
    timesteps: tuple[int, ...]
    successes: tuple[int, ...]
    episodes: int
    starts_at_baseline: bool
    """True when the t = 0 evaluation is the scripted baseline (zero residual)."""

    @property
    def baseline(self) -> float | None:
        """The baseline's validation success rate, if the run starts there."""
        if not self.starts_at_baseline or not self.timesteps or self.timesteps[0] != 0:
            return None
        return self.successes[0] / self.episodes

    def intervals(self) -> np.ndarray:
        """``(k, 3)`` rows of (rate, lo, hi): the Clopper-Pearson 95 % interval per point."""
        rows = [stats.success_interval(k, self.episodes) for k in self.successes]
        return np.array(rows, dtype=float).reshape(-1, 3)


def starts_at_baseline(env_id: str, zero_init_actor: bool) -> bool:
    """Whether a run's untrained policy is the baseline bit for bit (see the module doc)."""
    return env_id in RESIDUAL_ENVS and zero_init_actor


def count_of(rate: float, episodes: int, where: str) -> int:
    """The success count behind a rate written to ``learning_curve.csv`` (6 digits)."""
    count = round(rate * episodes)
    if not math.isfinite(rate) or abs(count - rate * episodes) > 1e-3:
        raise ValueError(f"{where}: success_rate={rate!r} is not a count out of {episodes}")
    return int(count)


def read_run(folder: Path, label: str | None = None) -> Curve:
    """The curve of a run folder (``learning_curve.csv`` and ``config.json``)."""
    csv, cfg_path = folder / CURVE_FILE, folder / CONFIG_FILE
    for path in (csv, cfg_path):
        if not path.is_file():
            raise ValueError(f"run={str(folder)!r} has no {path.name}")
    config: dict[str, Any] = json.loads(cfg_path.read_text(encoding="utf-8"))
    run_args = config.get("args", {})
    episodes = run_args.get("eval_episodes")
    if not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"run={str(folder)!r}: config.json args.eval_episodes={episodes!r}")
    lines = csv.read_text(encoding="utf-8").split()
    header = lines[0].split(",") if lines else []
    if "timesteps" not in header or "success_rate" not in header:
        raise ValueError(f"run={str(folder)!r}: {CURVE_FILE} has no timesteps/success_rate")
    t_col, s_col = header.index("timesteps"), header.index("success_rate")
    steps, counts = [], []
    for line in lines[1:]:
        cells = line.split(",")
        steps.append(int(cells[t_col]))
        counts.append(count_of(float(cells[s_col]), episodes, f"{csv}"))
    return Curve(
        label=label or folder.name,
        timesteps=tuple(steps),
        successes=tuple(counts),
        episodes=episodes,
        starts_at_baseline=starts_at_baseline(
            str(config.get("env_id", "")), bool(run_args.get("zero_init_actor", False))
        ),
    )


def entry_runs(models: Path) -> dict[str, list[Curve]]:
    """The curves of ``models/ENTRY__seedK`` run folders, grouped by entry, seeds in order."""
    groups: dict[str, list[tuple[int, Curve]]] = {}
    for folder in sorted(models.iterdir()):
        name, mark, seed = folder.name.rpartition(SEED_MARK)
        if not (folder.is_dir() and mark and seed.isdigit()):
            continue
        if not (folder / CURVE_FILE).is_file():
            continue
        groups.setdefault(name, []).append((int(seed), read_run(folder, f"seed {seed}")))
    if not groups:
        raise ValueError(f"models={str(models)!r} has no ENTRY{SEED_MARK}K/{CURVE_FILE}")
    return {name: [c for _, c in sorted(runs, key=lambda r: r[0])] for name, runs in groups.items()}


def _thousands(value: float, _pos: int) -> str:
    """Tick labels of sample counts: 4096 -> 4.1k."""
    return f"{value / 1000:.3g}k" if value else "0"


def _draw(ax: Any, curves: Sequence[Curve], title: str) -> None:
    """One panel: each curve with its interval band, the baseline line, labelled axes."""
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    baselines = {c.baseline for c in curves if c.baseline is not None}
    for i, curve in enumerate(curves):
        t = np.array(curve.timesteps)
        rate_lo_hi = curve.intervals()
        color = f"C{i}"
        ax.plot(t, rate_lo_hi[:, 0], marker="o", ms=3, color=color, label=curve.label)
        ax.fill_between(t, rate_lo_hi[:, 1], rate_lo_hi[:, 2], color=color, alpha=0.15)
    for value in sorted(baselines):
        ax.axhline(value, color="k", ls="--", lw=1, label=f"baseline (t = 0): {value:.2f}")
    episodes = sorted({c.episodes for c in curves})
    ax.set_title(f"{title} ({'/'.join(map(str, episodes))} validation episodes)", fontsize=9)
    ax.set_xlabel("training samples (env steps)")
    ax.xaxis.set_major_locator(MaxNLocator(5, integer=True))
    ax.xaxis.set_major_formatter(FuncFormatter(_thousands))
    ax.set_ylabel("validation success (95 % CI)")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=7, loc="lower left")


def plot_groups(groups: Mapping[str, Sequence[Curve]], path: Path) -> Path:
    """One panel per entry, side by side, saved atomically to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from baselines.results_io import save_figure

    fig, axes = plt.subplots(1, len(groups), figsize=(4.6 * len(groups), 3.4), squeeze=False)
    for ax, (name, curves) in zip(axes[0], groups.items(), strict=True):
        _draw(ax, curves, name)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def plot_run(out: Path, curve: Curve, returns: Sequence[tuple[float, float]]) -> Path | None:
    """A run folder's ``learning_curve.png``: validation success (with intervals and the
    baseline line) above the validation return (mean +- std); None without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    from baselines.results_io import save_figure

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(5.5, 5.4), sharex=True)
    _draw(top, [curve], out.name)
    top.set_xlabel("")
    t = np.array(curve.timesteps)
    mean = np.array([m for m, _ in returns])
    std = np.array([s for _, s in returns])
    bottom.plot(t, mean, marker="o", ms=3)
    bottom.fill_between(t, mean - std, mean + std, alpha=0.2)
    bottom.set_xlabel("training samples (env steps)")
    bottom.set_ylabel("validation return (mean ± std)")
    fig.tight_layout()
    path = out / "learning_curve.png"
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def figure_file(text: str) -> str:
    """An argparse ``type``: a writable path ending in a format matplotlib writes here."""
    if Path(text).suffix.lower() not in FIGURE_SUFFIXES:
        raise argparse.ArgumentTypeError(
            f"{text!r} must end in one of {', '.join(FIGURE_SUFFIXES)}"
        )
    return writable_file(text)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m baselines.curves",
        description="Plot the learning curves (validation success with 95 %% intervals, the "
        "baseline as a line) of ENTRY__seedK run folders.",
    )
    parser.add_argument(
        "models",
        type=existing_dir,
        help="folder of ENTRY__seedK run folders (baselines/models, a leaderboard's --runs-dir)",
    )
    parser.add_argument(
        "--out", type=figure_file, required=True, help="the figure (.png, .svg or .pdf)"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        groups = entry_runs(Path(args.models))
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    path = plot_groups(groups, Path(args.out))
    for name, curves in groups.items():
        for c in curves:
            rates = " ".join(f"{k}/{c.episodes}" for k in c.successes)
            print(f"{name} {c.label}: {rates} at t = {', '.join(map(str, c.timesteps))}")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
