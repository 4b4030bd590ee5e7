"""The board as people read it: ``LEADERBOARD.md`` (a table per track, nominal and
robustness, each with its paired comparison, then how it was made) and
``leaderboard.png`` (success per suite and entry), both as bytes, nothing written here.

The captions say which interval each cell holds, from the board's own
``config["statistics"]`` (:data:`baselines.board.figures.STATISTICS`): a board made before
the exact intervals keeps its bootstrap caption, so a re-rendered old board never claims
intervals it does not hold.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from typing import Any, Final

import numpy as np

from baselines.board.entries import FIGURES, ROBUST_NAMES
from baselines.board.figures import STATISTICS, resolvable
from baselines.formatting import MISSING, as_float, fmt_number

_CAPTIONS = {
    None: (
        "Cells: mean [95 % bootstrap CI]; entries with several training seeds: IQM across "
        "seeds of the per-seed means [two-level bootstrap CI] (per-seed min–max)."
    ),
    "exact-1": (
        "Cells: figure [95 % interval] (per-seed min–max when there are several training "
        "seeds). Success % and falls %: the rate with its Clopper-Pearson (exact binomial) "
        "interval; several seeds: the seeds' mean rate, Clopper-Pearson on their mean count "
        "over the episodes. Other columns: the mean with a percentile-bootstrap interval; "
        "several seeds: the IQM of the per-seed means with a two-level bootstrap (seeds, "
        "then episodes)."
    ),
    STATISTICS: (
        "Cells: figure [95 % interval] (per-seed min–max when there are several training "
        "seeds). Success % and falls %: the rate with its Clopper-Pearson (exact binomial) "
        "interval; several seeds: the seeds' mean rate, Clopper-Pearson on their mean count "
        "over the episodes. Other columns: the mean with a percentile-bootstrap interval; "
        "several seeds: the IQM of the per-seed means with a two-level bootstrap (one "
        "resample of the episodes, shared by the seeds since they ran the same ones, then "
        "the seeds)."
    ),
}
_PAIRED_CAPTIONS = {
    None: (
        "mean of the per-episode differences (-1, 0, +1) [95 % bootstrap CI]; several "
        "training seeds: IQM across seeds [two-level CI]."
    ),
    **{
        v: "mean of the per-episode differences (-1, 0, +1) [95 % Tango score interval for "
        "paired proportions, continuity-corrected]; several training seeds: their mean, "
        "Tango's interval on the seeds' mean discordant counts."
        for v in ("exact-1", STATISTICS)
    },
}


def _statistics(board: Mapping[str, Any]) -> str | None:
    version = board["config"].get("statistics")
    if version not in _CAPTIONS:
        raise ValueError(
            f"config.statistics={version!r} is not one of {sorted(map(str, _CAPTIONS))}"
        )
    return version


def cell(fig: Mapping[str, Any], scale: float, fmt: str, spread: bool) -> str:
    """``mean [lo, hi]`` (and ``(min–max)`` over seeds) of a figure record, scaled."""
    if not math.isfinite(as_float(fig["mean"])):
        return MISSING
    lo, hi = fig["ci95"]
    text = f"{fmt_number(fig['mean'], scale, fmt)} [{fmt_number(lo, scale, fmt)}, "
    text += f"{fmt_number(hi, scale, fmt)}]"
    if spread and fig["n_seeds"] > 1:
        a, b = fig["spread"]
        text += f" ({fmt_number(a, scale, fmt)}–{fmt_number(b, scale, fmt)})"
    return text


NOT_APPLICABLE: Final = "n/a"
"""The cells of a suite an entry's env refuses (``entry["not_applicable"]``)."""
TRACKS: Final = (
    ("Nominal track", "does it still do the paper's job"),
    ("Robustness track", "a perturbation drawn per episode (baselines.suites.ROBUST_SUITES)"),
)


def tracks(board: Mapping[str, Any]) -> list[tuple[str, str, list[str]]]:
    """(title, what, suites) of each track that has a suite on the board, in table order."""
    suites = list(board["config"]["suites"])
    robust = [s for s in suites if s in ROBUST_NAMES]
    nominal = [s for s in suites if s not in ROBUST_NAMES]
    return [(t, w, ss) for (t, w), ss in zip(TRACKS, (nominal, robust), strict=True) if ss]


def _n_of(board: Mapping[str, Any]) -> dict[str, int]:
    cfg = board["config"]
    per_suite = cfg.get("suite_episodes") or {}
    return {s: int(per_suite.get(s, cfg["episodes"])) for s in cfg["suites"]}


def _episodes_text(suites: list[str], n_of: Mapping[str, int]) -> str:
    """``0-19 of each suite, 20 per suite and policy`` (per suite where counts differ)."""
    counts = {n_of[s] for s in suites}
    if len(counts) == 1:
        n = counts.pop()
        return f"0-{n - 1} of each suite, {n} per suite and policy"
    return ", ".join(f"0-{n_of[s] - 1} of {s}" for s in suites)


def markdown(board: Mapping[str, Any]) -> str:
    """LEADERBOARD.md: one table per track (nominal, robustness), each with its paired
    comparison, then the entries and how the board was made."""
    cfg = board["config"]
    version = _statistics(board)
    n_of = _n_of(board)
    lines = [
        "# frog-env leaderboard",
        "",
        "Every entry runs the same layouts and env seeds of the test split. " + _CAPTIONS[version],
    ]
    header = ["entry", "seeds", "suite", *[h for _, h, _, _ in FIGURES]]
    for title, what, suites in tracks(board):
        lines += [
            "",
            f"## {title}",
            "",
            f"{what[0].upper()}{what[1:]}. Test episodes {_episodes_text(suites, n_of)}.",
            "",
            "| " + " | ".join(header) + " |",
            "|" + "|".join(["---"] * 3 + ["---:"] * len(FIGURES)) + "|",
        ]
        notes: list[str] = []
        for name, entry in board["entries"].items():
            refused = entry.get("not_applicable") or {}
            for suite in suites:
                figs = entry["suites"][suite]
                row = [name, str(entry["n_seeds"]), suite]
                if suite in refused:
                    row += [NOT_APPLICABLE] * len(FIGURES)
                    notes.append(f"`{name}` on `{suite}`: {refused[suite]}")
                else:
                    row += [cell(figs[f], s, fmt, True) for f, _, s, fmt in FIGURES]
                lines.append("| " + " | ".join(row) + " |")
        if notes:
            lines += ["", "n/a: not run, the entry's env refuses the suite: " + "; ".join(notes)]
        lines += _paired_lines(board, version, title, suites, n_of)
    lines += ["", "## Entries", ""]
    for name, entry in board["entries"].items():
        specs = ", ".join(f"`{p['spec']}`" for p in entry["policies"]) or "none"
        lines.append(
            f"- **{name}** ({entry['kind']}, `{entry['env_id']}`): {entry['description']}; {specs}"
        )
    m = cfg["machine"]
    lines += [
        "",
        "## How this was made",
        "",
        "```",
        cfg["command"],
        "```",
        *_pieces_lines(cfg.get("pieces")),
        "",
        f"- date: {cfg['created']}",
        f"- machine: {m['platform']}, {m['cpu_count']} CPU(s) ({m['processor'] or m['machine']})",
        f"- config: `{cfg['config']}`; suites {', '.join(cfg['suites'])}; test episodes "
        f"{_episodes_text(list(cfg['suites']), n_of)}; training seeds "
        f"{cfg['train_seeds']}; training timesteps "
        f"{cfg['timesteps'] if cfg['timesteps'] is not None else 'train.ppo defaults'}; "
        f"learned entries evaluated at their {cfg['checkpoint']} checkpoint"
        f"{' (best validation success, then return)' if cfg['checkpoint'] == 'best' else ''}; "
        f"episode time limit "
        f"{str(cfg['max_time']) + ' s' if cfg['max_time'] is not None else 'the suites'}",
        f"- versions: {', '.join(f'{k} {v}' for k, v in cfg['versions'].items())}",
        f"- code: {_source_text(cfg.get('source'))}",
        f"- CI: {cfg['ci_method']}",
        f"- wall time: {cfg['wall_time_s']:.0f} s",
        "",
        "Success: goal reached with no forbidden-zone touchdown and no fall (impassable: "
        "stopped before the strip). Violations: touchdowns in a forbidden zone per episode. "
        "CoT: positive actuator work / (m g distance). Foothold error: |actual - planned| "
        "touchdown x (policies that run the planner only). Produced by "
        "`baselines/leaderboard.py`; raw results per policy in the runs folder's `eval/`.",
        "",
    ]
    return "\n".join(lines)


def _paired_lines(
    board: Mapping[str, Any],
    version: str | None,
    title: str,
    suites: list[str],
    n_of: Mapping[str, int],
) -> list[str]:
    """The paired-difference table of ``board["paired"]`` on one track's suites (none
    without one): a cell per suite, the suites where the entry is shown better, and per
    suite the smallest difference its episodes can resolve."""
    paired = board.get("paired") or {}
    if not paired.get("entries"):
        return []
    base = paired["baseline"]
    lines = [
        "",
        f"### {title}: success against `{base}`, paired by episode",
        "",
        f"Percentage points of success above `{base}` on the same test episodes "
        f"({_episodes_text(suites, n_of)}), "
        + _PAIRED_CAPTIONS[version]
        + " In parentheses: pairs whose success differs / all pairs. An interval that "
        "contains 0 is no evidence of a difference: the entry is not shown to beat (or to "
        f"trail) `{base}` there. Column *better on*: the suites whose whole interval is "
        f"above 0; *none* is a row that does not beat `{base}`. Last row: the smallest "
        "difference Tango's interval can tell from 0 with the suite's episodes at all "
        "(every other pair tied, that many flipping one way).",
    ]
    lines += [
        "",
        "| entry | " + " | ".join(suites) + " | better on |",
        "|---|" + "---:|" * len(suites) + "---|",
    ]
    for name, per_suite in paired["entries"].items():
        cells, better = [], []
        refused = board["entries"].get(name, {}).get("not_applicable") or {}
        for suite in suites:
            fig = per_suite[suite]
            if suite in refused:
                cells.append(NOT_APPLICABLE)
                continue
            if not math.isfinite(as_float(fig["mean"])):
                cells.append(MISSING)
                continue
            lo, hi = (fmt_number(x, 100.0, "+.0f") for x in fig["ci95"])
            cells.append(
                f"{fmt_number(fig['mean'], 100.0, '+.0f')} [{lo}, {hi}] "
                f"({fig['flips']}/{fig['pairs']})"
            )
            if as_float(fig["ci95"][0]) > 0.0:
                better.append(suite)
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {', '.join(better) or 'none'} |")
    stored = paired.get("resolvable") or {}
    smallest = []
    for suite in suites:
        value = as_float(stored[suite]) if suite in stored else resolvable(n_of[suite])
        text = f"±{fmt_number(value, 100.0, '.0f')}" if math.isfinite(value) else MISSING
        smallest.append(f"{text} ({n_of[suite]} ep)")
    row = "| *smallest resolvable* | " + " | ".join(smallest) + " | |"
    return [*lines, row]


def _pieces_lines(pieces: Sequence[Mapping[str, Any]] | None) -> list[str]:
    """The pieces a merged board was made from (``--merge``): each one's command, entries,
    date, machine and wall time; nothing for a board made in one run."""
    if not pieces:
        return []
    lines = ["", f"merged from {len(pieces)} boards, each made by:", ""]
    for piece in pieces:
        m = piece["machine"]
        line = (
            f"- {', '.join(f'`{n}`' for n in piece['entries'])}: `{piece['command']}` "
            f"({piece['created']}; {m['platform']}, {m['cpu_count']} CPU(s); "
            f"{piece['wall_time_s']:.0f} s)"
        )
        bridge = piece.get("bridge")
        if bridge:
            line += (
                f"; other code ({_source_text(piece.get('source'))}), admitted because its "
                f"`{bridge['entry']}` ran {bridge['identical_episodes']} episodes identical to "
                "the first board's (its copy is not shown)"
            )
        lines.append(line)
    return lines


def _source_text(source: Mapping[str, Any] | None) -> str:
    """``commit abc1234`` (``, with uncommitted changes``), or why it is unknown."""
    if not source or not source.get("commit"):
        return "not a git checkout (commit unknown)"
    text = f"commit `{source['commit'][:12]}`"
    if source.get("modified"):
        text += ", with uncommitted changes"
    return text


def plot_png(board: Mapping[str, Any]) -> bytes:
    """Grouped bars: success rate per suite (groups) and entry (bars) with their intervals;
    the legend sits outside the axes, clear of every bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    suites = list(board["config"]["suites"])
    names = list(board["entries"])
    width = 0.8 / max(len(names), 1)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(suites) + 2) + 1.6, 3.8))
    x = np.arange(len(suites))
    for i, name in enumerate(names):
        figs = [board["entries"][name]["suites"][s]["success"] for s in suites]
        mean = np.array([as_float(f["mean"]) for f in figs]) * 100
        lo = np.array([as_float(f["ci95"][0]) for f in figs]) * 100
        hi = np.array([as_float(f["ci95"][1]) for f in figs]) * 100
        err = np.vstack([np.nan_to_num(mean - lo), np.nan_to_num(hi - mean)])
        ax.bar(
            x + (i - (len(names) - 1) / 2) * width,
            np.nan_to_num(mean),
            width,
            yerr=err,
            capsize=2,
            label=name,
        )
    ax.set_xticks(x, suites)
    ax.set_ylabel(f"success rate % ({_interval_label(board)})")
    ax.set_ylim(0, 105)
    ax.set_title("frog-env leaderboard (test split)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=130)
    plt.close(fig)
    return buf.getvalue()


def _interval_label(board: Mapping[str, Any]) -> str:
    return "95 % CI" if _statistics(board) is None else "95 % Clopper-Pearson"
