"""The board's files, written only once all of them are known to be good.

``leaderboard.json`` (``{"config": ..., "entries": {name: {..., "suites": {suite: {figure:
{"mean", "ci95", "per_seed", "spread", "n_episodes", "n_seeds", "aggregate", "interval"}}}}},
"paired": {"baseline", "figure", "resolvable", "entries": {name: {suite: {..., "pairs",
"flips"}}}}}``, NaN as null), ``LEADERBOARD.md`` and ``leaderboard.png``.

:func:`write_board` checks the whole board (:func:`check_board`) and renders the markdown
and the PNG in memory before it writes anything, then writes each file atomically
(:mod:`baselines.results_io`), ``leaderboard.json`` first: a board that fails to render
leaves every old file as it was, and the files never mix an old board with a new one.
Beside them, ``leaderboard.episodes.json.gz`` holds every per-episode result the figures
were computed from (``{"format", "entries": {name: [results, ...]}}``, one results dict of
:func:`baselines.evaluate.evaluate`'s shape per policy); ``config.episodes_file`` names it
with its SHA-256, so a board is only ever recomputed from its own episodes.
:func:`render` is ``--render``: it rebuilds the figures from that file when it is beside the
board and matches, else from the per-episode results files the board names when every one
of them is there, and otherwise says which are missing and keeps the board's stored figures,
whole.
"""

from __future__ import annotations

import gzip
import hashlib
import json
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Final

from baselines.board.entries import BASELINE, FIGURES
from baselines.board.figures import (
    CI_METHOD,
    KNOWN_STATISTICS,
    STATISTICS,
    entry_suites,
    load_runs,
    paired_with_baseline,
    resolvable,
)
from baselines.board.report import markdown, plot_png
from baselines.results_io import (
    FileState,
    atomic_write_bytes,
    atomic_write_text,
    file_state,
    jsonable,
)

OUTPUTS: Final = ("leaderboard.json", "LEADERBOARD.md", "leaderboard.png")
EPISODES_FILE: Final = "leaderboard.episodes.json.gz"
"""The per-episode results of a board, beside its ``leaderboard.json``."""
EPISODES_FORMAT: Final = "frog_env-board-episodes/1"
CONFIG_KEYS: Final = (
    "config", "suites", "episodes", "train_seeds", "timesteps", "checkpoint", "max_time",
    "command", "created", "machine", "versions", "ci_method", "wall_time_s",
)  # fmt: skip
"""What ``board["config"]`` must hold (what the markdown reads)."""
ENTRY_KEYS: Final = ("kind", "description", "env_id", "policies", "n_seeds", "suites")
FIGURE_KEYS: Final = ("mean", "ci95", "per_seed", "spread", "n_seeds", "n_episodes")


class BoardError(ValueError):
    """A board that is not a complete leaderboard; the message names what is wrong."""


def _need(cond: bool, where: str, what: str) -> None:
    if not cond:
        raise BoardError(f"{where}: {what}")


def _check_figure(fig: Any, where: str) -> None:
    _need(isinstance(fig, Mapping), where, "must be an object")
    missing = [k for k in FIGURE_KEYS if k not in fig]
    _need(not missing, where, f"missing {', '.join(missing)}")
    _need(isinstance(fig["ci95"], list) and len(fig["ci95"]) == 2, where, "ci95 must be [lo, hi]")
    _need(isinstance(fig["spread"], list) and len(fig["spread"]) == 2, where, "spread: [a, b]")
    for value in (fig["mean"], *fig["ci95"], *fig["spread"]):
        _need(value is None or _is_number(value), where, f"{value!r} is not a number or null")
    for key in ("n_seeds", "n_episodes"):
        _need(_is_int(fig[key]), where, f"{key}={fig[key]!r} must be an int")


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _is_int(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def check_board(board: Any) -> None:
    """BoardError (one line, naming the part) unless ``board`` is a complete leaderboard:
    every key the files are made from, for every entry, suite and figure."""
    if not isinstance(board, Mapping) or not {"config", "entries"} <= set(board):
        raise BoardError("not a leaderboard.json (no 'config' and 'entries')")
    cfg = board["config"]
    _need(isinstance(cfg, Mapping), "config", "must be an object")
    missing = [k for k in CONFIG_KEYS if k not in cfg]
    _need(not missing, "config", f"missing {', '.join(missing)}")
    suites = cfg["suites"]
    _need(
        isinstance(suites, list) and all(isinstance(s, str) for s in suites),
        "config.suites",
        "must be a list of names",
    )
    _need(
        _is_int(cfg["episodes"]) and cfg["episodes"] >= 1, "config.episodes", "must be an int >= 1"
    )
    per_suite_n = cfg.get("suite_episodes")
    if per_suite_n is not None:
        _need(isinstance(per_suite_n, Mapping), "config.suite_episodes", "must be an object")
        for suite in suites:
            n = per_suite_n.get(suite)
            _need(_is_int(n) and n >= 1, f"config.suite_episodes.{suite}", "must be an int >= 1")
    version = cfg.get("statistics")
    _need(
        version in (None, *KNOWN_STATISTICS),
        "config.statistics",
        f"{version!r} is not one of {list(KNOWN_STATISTICS)}",
    )
    _need(isinstance(cfg["machine"], Mapping), "config.machine", "must be an object")
    for key in ("platform", "cpu_count", "processor", "machine"):
        _need(key in cfg["machine"], "config.machine", f"missing {key}")
    _need(isinstance(cfg["versions"], Mapping), "config.versions", "must be an object")
    _need(_is_number(cfg["wall_time_s"]), "config.wall_time_s", "must be a number")
    entries = board["entries"]
    _need(
        isinstance(entries, Mapping) and len(entries) > 0, "entries", "must be a non-empty object"
    )
    for name, entry in entries.items():
        where = f"entries.{name}"
        _need(isinstance(entry, Mapping), where, "must be an object")
        missing = [k for k in ENTRY_KEYS if k not in entry]
        _need(not missing, where, f"missing {', '.join(missing)}")
        policies = entry["policies"]
        _need(isinstance(policies, list), f"{where}.policies", "must be a list")
        for i, policy in enumerate(policies):
            ok = isinstance(policy, Mapping) and {"spec", "results"} <= set(policy)
            _need(ok, f"{where}.policies[{i}]", "must hold spec and results")
        _need(_is_int(entry["n_seeds"]), f"{where}.n_seeds", "must be an int")
        per_suite = entry["suites"]
        _need(isinstance(per_suite, Mapping), f"{where}.suites", "must be an object")
        for suite in suites:
            _need(suite in per_suite, f"{where}.suites", f"missing suite {suite!r}")
            for fig, *_ in FIGURES:
                _need(fig in per_suite[suite], f"{where}.suites.{suite}", f"missing {fig}")
                _check_figure(per_suite[suite][fig], f"{where}.suites.{suite}.{fig}")
    paired = board.get("paired")
    if paired is None:
        return
    _need(isinstance(paired, Mapping), "paired", "must be an object")
    for name, per_suite in (paired.get("entries") or {}).items():
        for suite in suites:
            where = f"paired.entries.{name}.{suite}"
            _need(isinstance(per_suite, Mapping) and suite in per_suite, where, "missing")
            _check_figure(per_suite[suite], where)
            for key in ("pairs", "flips"):
                _need(_is_int(per_suite[suite].get(key)), where, f"{key} must be an int")


def suite_episodes(cfg: Mapping[str, Any]) -> dict[str, int]:
    """``{suite: test episodes}`` of a board's config (one count for all on older boards)."""
    per_suite = cfg.get("suite_episodes") or {}
    return {s: int(per_suite.get(s, cfg["episodes"])) for s in cfg["suites"]}


def paired_section(
    runs_by_entry: Mapping[str, list[Mapping[str, Any]]], episodes: Mapping[str, int]
) -> dict[str, Any]:
    """``board["paired"]``: success paired with :data:`BASELINE`, and per suite the smallest
    difference its episodes (``{suite: n}``) can resolve."""
    return {
        "baseline": BASELINE,
        "figure": "success",
        "resolvable": {s: resolvable(n) for s, n in episodes.items()},
        "entries": paired_with_baseline(runs_by_entry, list(episodes)),
    }


def episodes_blob(runs_by_entry: Mapping[str, list[Mapping[str, Any]]]) -> bytes:
    """:data:`EPISODES_FILE`'s bytes: every policy's results, gzip'd JSON (reproducible:
    no time stamp in the gzip header)."""
    data = {"format": EPISODES_FORMAT, "entries": runs_by_entry}
    text = json.dumps(jsonable(data), allow_nan=False, separators=(",", ":"))
    return gzip.compress(text.encode("utf-8"), mtime=0)


def episodes_record(blob: bytes) -> dict[str, str]:
    """``config.episodes_file`` of a board whose episodes are ``blob``."""
    return {"name": EPISODES_FILE, "sha256": hashlib.sha256(blob).hexdigest()}


def load_episodes_beside(
    board: Mapping[str, Any], path: Path
) -> dict[str, list[dict[str, Any]]] | None:
    """The board's own per-episode results from :data:`EPISODES_FILE` beside ``path``, or
    None if the board names none, or it is not there, or it is another board's."""
    record = board["config"].get("episodes_file")
    if not isinstance(record, Mapping) or record.get("name") != EPISODES_FILE:
        return None
    beside = path.parent / EPISODES_FILE
    try:
        blob = beside.read_bytes()
    except OSError:
        return None
    if hashlib.sha256(blob).hexdigest() != record.get("sha256"):
        warnings.warn(f"{beside} is not this board's episodes (SHA-256 differs)", stacklevel=2)
        return None
    try:
        data = json.loads(gzip.decompress(blob).decode("utf-8"))
    except (OSError, EOFError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise BoardError(f"{beside}: unreadable ({err})") from err
    runs = data.get("entries") if isinstance(data, dict) else None
    if not isinstance(runs, dict) or data.get("format") != EPISODES_FORMAT:
        raise BoardError(f"{beside}: not a board's episodes file ({EPISODES_FORMAT!r})")
    if set(runs) != set(board["entries"]):
        raise BoardError(f"{beside}: its entries are not the board's")
    return runs


def rebuild(
    board: Mapping[str, Any], runs_by_entry: Mapping[str, list[Mapping[str, Any]]]
) -> dict[str, Any]:
    """A copy of ``board`` with every figure recomputed from its per-episode results."""
    cfg = dict(board["config"])
    suites = list(cfg["suites"])
    cfg["statistics"], cfg["ci_method"] = STATISTICS, CI_METHOD
    cfg["episodes_file"] = episodes_record(episodes_blob(runs_by_entry))
    entries = {
        name: {**entry, "suites": entry_suites(runs_by_entry[name], suites)}
        for name, entry in board["entries"].items()
    }
    return {
        "config": cfg,
        "entries": entries,
        "paired": paired_section(runs_by_entry, suite_episodes(cfg)),
    }


def _json_text(board: Mapping[str, Any]) -> str:
    return json.dumps(jsonable(board), indent=2, allow_nan=False) + "\n"


def output_states(out_dir: Path) -> dict[str, FileState]:
    """The state of the outputs now: pass it to :func:`write_board` to refuse to
    overwrite a board another run wrote in the meantime (:class:`WriteConflict`)."""
    return {name: file_state(out_dir / name) for name in (*OUTPUTS, EPISODES_FILE)}


def write_board(
    board: Mapping[str, Any],
    out_dir: Path,
    expect: Mapping[str, FileState] | None = None,
    episodes: bytes | None = None,
) -> tuple[Path, Path, Path]:
    """Check the board, render all three files in memory, then write them atomically;
    ``episodes`` (:func:`episodes_blob`, the one ``config.episodes_file`` names) first."""
    check_board(board)
    if episodes is not None and board["config"].get("episodes_file") != episodes_record(episodes):
        raise BoardError("config.episodes_file does not name these episodes")
    try:
        text, md, png = _json_text(board), markdown(board), plot_png(board)
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise BoardError(f"board: cannot render ({type(err).__name__}: {err})") from err
    out_dir.mkdir(parents=True, exist_ok=True)
    states: Mapping[str, Any] = expect or {}
    paths = (out_dir / OUTPUTS[0], out_dir / OUTPUTS[1], out_dir / OUTPUTS[2])
    names = (*OUTPUTS, EPISODES_FILE)
    kw = {name: ({"expect": states[name]} if name in states else {}) for name in names}
    if episodes is not None:
        atomic_write_bytes(out_dir / EPISODES_FILE, episodes, **kw[EPISODES_FILE])
    atomic_write_text(paths[0], text, **kw[OUTPUTS[0]])
    atomic_write_text(paths[1], md, **kw[OUTPUTS[1]])
    atomic_write_bytes(paths[2], png, **kw[OUTPUTS[2]])
    for path in (paths[1], paths[0], paths[2]):
        print(f"wrote {path}")
    return paths[1], paths[0], paths[2]


def render(path: Path, out_dir: Path) -> int:
    """``--render``: rewrite the outputs of an existing leaderboard.json, evaluating nothing.

    With every per-episode results file it names, the figures are recomputed from them
    (the current statistics); with any missing, the stored figures are kept as they are and
    a warning names the missing files. BoardError if the board is not complete.
    """
    try:
        board = json.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise BoardError(f"{path}: cannot read: {err}") from err
    expect = output_states(out_dir)
    try:
        check_board(board)
    except BoardError as err:
        raise BoardError(f"{path}: {err}") from None
    runs = load_episodes_beside(board, path)
    runs = load_runs(board) if runs is None else runs
    blob = None
    if isinstance(runs, list):
        warnings.warn(
            f"{path}: {len(runs)} per-episode results file(s) unavailable ({runs[0]}"
            f"{', ...' if len(runs) > 1 else ''}); the stored figures are kept",
            stacklevel=2,
        )
    else:
        board = rebuild(board, runs)
        blob = episodes_blob(runs)
    try:
        write_board(board, out_dir, expect, blob)
    except BoardError as err:
        raise BoardError(f"{path}: {err}") from None
    return 0
