"""``--merge``: one board from boards that each evaluated some of the entries.

A full board is hours on two cores; its entries can be made in pieces (separate
invocations, ``--only``, on other machines) and merged here, evaluating nothing. Every
piece must be a complete board with its own :data:`~baselines.board.files.EPISODES_FILE`
beside it, since the figures and the paired section are recomputed from the episodes
(:func:`baselines.board.files.rebuild`). Pieces merge only when they measured the same thing:
the same suites, episodes per suite, split, layouts, training set-up, checkpoint, time limit,
statistics and versions, and the same code (the ``code_digest`` each policy's results carry,
the episode store's key; else the same unmodified git commit). An entry may be in one piece
only. The merged board keeps each piece's command, date, machine and wall time in
``config.pieces``; a merged board can be a piece too (its own pieces are carried over).

A piece made by other code joins only through ``--bridge ENTRY``: it must hold ``ENTRY``
(the scripted baseline, say) with every episode identical, field for field but the wall
time, to ``ENTRY``'s episodes in the first board. That is the evidence that the code changed
nothing an episode shows (a refactor, a new module, a new entry's own code); the bridging
copy is dropped and the piece records its code and the count of identical episodes. Without
it, a board would have to be rebuilt whole for every commit that adds an entry.
"""

from __future__ import annotations

import json
import shlex
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Final

from baselines.board.entries import BUILTIN_ENTRIES
from baselines.board.files import (
    BoardError,
    check_board,
    episodes_blob,
    load_episodes_beside,
    output_states,
    rebuild,
    suite_episodes,
    write_board,
)

SAME_CONFIG: Final = (
    "config", "suites", "split", "indices", "train_seeds", "timesteps", "train_args",
    "checkpoint", "max_time", "statistics", "versions",
)  # fmt: skip
"""``config`` keys every piece must agree on (besides the episodes per suite and the code)."""
PIECE_KEYS: Final = ("command", "created", "machine", "wall_time_s", "source")
"""What ``config.pieces`` keeps of each piece."""
VOLATILE_FIELDS: Final = frozenset({"wall_time"})
"""Episode fields a bridge does not compare: they measure the machine, not the episode."""


def _load(path: Path) -> tuple[dict[str, Any], dict[str, list[dict[str, Any]]]]:
    """A piece's board and its per-episode results (BoardError naming the file otherwise)."""
    try:
        board = json.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise BoardError(f"{path}: cannot read: {err}") from err
    try:
        check_board(board)
        runs = load_episodes_beside(board, path)
    except BoardError as err:
        raise BoardError(f"{path}: {err}") from None
    if runs is None:
        raise BoardError(f"{path}: its episodes file is not beside it (needed to merge)")
    return board, runs


def _code(board: Mapping[str, Any], runs: Mapping[str, list[Mapping[str, Any]]]) -> str:
    """What identifies the code of a piece: its results' one ``code_digest``, else its
    unmodified commit (BoardError when neither says). A merged board's entries that joined
    through a bridge carry their own code; the board's is that of the others."""
    bridged = {
        name
        for piece in board["config"].get("pieces") or ()
        if piece.get("bridge")
        for name in piece.get("entries", ())
        if name != piece["bridge"]["entry"]
    }
    digests = {
        r["config"].get("code_digest")
        for name, rs in runs.items()
        if name not in bridged
        for r in rs
    }
    if len(digests) == 1 and None not in digests:
        return f"code_digest {next(iter(digests))}"
    if len(digests) > 1:
        raise BoardError(f"its policies were evaluated on different code ({len(digests)} digests)")
    source = board["config"].get("source") or {}
    if not source.get("commit") or source.get("modified") is not False:
        raise BoardError("neither a code digest nor an unmodified git commit says its code")
    return f"commit {source['commit']}"


def _bridge_episodes(
    entry: str,
    base: Sequence[Mapping[str, Any]],
    other: Sequence[Mapping[str, Any]],
) -> int:
    """How many episodes ``entry``'s runs hold, when ``other``'s equal ``base``'s in every
    field but :data:`VOLATILE_FIELDS`; BoardError naming the first difference otherwise."""
    if len(base) != len(other):
        raise BoardError(f"bridge {entry!r}: {len(other)} run(s) against {len(base)}")
    count = 0
    for seed, (a, b) in enumerate(zip(base, other, strict=True)):
        ea = {(e["suite"], e["split"], e["index"]): e for e in a["episodes"]}
        eb = {(e["suite"], e["split"], e["index"]): e for e in b["episodes"]}
        if set(ea) != set(eb):
            missing = sorted(set(ea) ^ set(eb))[0]
            raise BoardError(f"bridge {entry!r}: run {seed} episode {missing} is in one only")
        for key, x in ea.items():
            y = eb[key]
            for field in sorted((set(x) | set(y)) - VOLATILE_FIELDS):
                if x.get(field) != y.get(field):
                    raise BoardError(
                        f"bridge {entry!r}: run {seed} episode {key} differs in {field!r} "
                        f"({x.get(field)!r} against {y.get(field)!r})"
                    )
        count += len(ea)
    return count


def _piece_records(board: Mapping[str, Any], **extra: Any) -> list[dict[str, Any]]:
    """``config.pieces`` entries of a piece: its own, or a merged board's pieces as kept."""
    cfg = board["config"]
    if cfg.get("pieces"):
        return [{**p, **extra} for p in cfg["pieces"]]
    record = {k: cfg.get(k) for k in PIECE_KEYS}
    return [{**record, "entries": _order(list(board["entries"])), **extra}]


def _order(names: Sequence[str]) -> list[str]:
    """Builtin entries in the board's usual order, then the others as they came."""
    builtin = [e.name for e in BUILTIN_ENTRIES]
    return [n for n in builtin if n in names] + [n for n in names if n not in builtin]


def merged(
    paths: Sequence[Path], command: str, bridge: str | None = None
) -> tuple[dict[str, Any], bytes]:
    """The board merged from the pieces at ``paths``, and its episodes blob; ``bridge``
    admits pieces made by other code (see the module)."""
    if len(paths) < 2:
        raise BoardError(f"--merge needs at least 2 boards, got {len(paths)}")
    pieces = [(path, *_load(path)) for path in paths]
    first_path, first, first_runs = pieces[0]
    try:
        code = _code(first, first_runs)
    except BoardError as err:
        raise BoardError(f"{first_path}: {err}") from None
    if bridge is not None and bridge not in first["entries"]:
        raise BoardError(f"--bridge {bridge!r}: not an entry of the first board {first_path}")
    owner: dict[str, Path] = {}
    runs: dict[str, list[dict[str, Any]]] = {}
    entries: dict[str, Any] = {}
    records: list[dict[str, Any]] = []
    for path, board, piece_runs in pieces:
        cfg = board["config"]
        for key in SAME_CONFIG:
            if cfg.get(key) != first["config"].get(key):
                raise BoardError(
                    f"{path}: config.{key}={cfg.get(key)!r} differs from {first_path}'s "
                    f"{first['config'].get(key)!r}"
                )
        if suite_episodes(cfg) != suite_episodes(first["config"]):
            raise BoardError(f"{path}: its episodes per suite differ from {first_path}'s")
        try:
            piece_code = _code(board, piece_runs)
        except BoardError as err:
            raise BoardError(f"{path}: {err}") from None
        names = list(board["entries"])
        extra: dict[str, Any] = {}
        if piece_code != code:
            if bridge is None:
                raise BoardError(
                    f"{path}: made by other code ({piece_code}; {first_path}: {code}); "
                    "--bridge ENTRY admits it if ENTRY's episodes are identical"
                )
            if bridge not in board["entries"]:
                raise BoardError(f"{path}: made by other code and holds no {bridge!r} to bridge")
            try:
                same = _bridge_episodes(bridge, first_runs[bridge], piece_runs[bridge])
            except BoardError as err:
                raise BoardError(f"{path}: {err}") from None
            names.remove(bridge)
            extra = {"code": piece_code, "bridge": {"entry": bridge, "identical_episodes": same}}
        records += _piece_records(board, **extra)
        for name in names:
            entry = board["entries"][name]
            if name in owner:
                raise BoardError(f"entry {name!r} is in both {owner[name]} and {path}")
            owner[name] = path
            entries[name], runs[name] = entry, piece_runs[name]
    order = _order(list(entries))
    cfg = dict(first["config"])
    cfg.update(
        command=command,
        created=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        wall_time_s=float(sum(b["config"]["wall_time_s"] for _, b, _ in pieces)),
        pieces=records,
    )
    for key in ("runs_dir", "episode_store", "workers", "robots", "backend", "train_workers"):
        cfg.pop(key, None)  # one per piece: in each piece's command
    ordered_runs = {name: runs[name] for name in order}
    board = rebuild({"config": cfg, "entries": {n: entries[n] for n in order}}, ordered_runs)
    return board, episodes_blob(ordered_runs)


def merge(
    paths: Sequence[Path], out_dir: Path, argv: Sequence[str], bridge: str | None = None
) -> int:
    """``--merge``: write the board merged from ``paths`` into ``out_dir`` (see the module)."""
    expect = output_states(out_dir)
    command = shlex.join(["python", "-m", "baselines.leaderboard", *argv])
    board, blob = merged(paths, command, bridge)
    write_board(board, out_dir, expect, blob)
    return 0
