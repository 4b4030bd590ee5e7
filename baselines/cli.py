"""Command-line flags that ``baselines.evaluate`` and ``baselines.leaderboard`` share.

Each ``add_*`` function adds flags to an :class:`argparse.ArgumentParser`; each flag's
``type=`` validates its value, so a bad one is argparse's one-line ``error:`` (exit 2) naming
the flag and the value, before any episode runs. Nothing is coerced: ``--episodes 2.5``,
``--episodes true`` and ``--workers -1`` are refused, not rounded, read as 1 or clipped.

A flag whose default is ``None`` means "not given" (the leaderboard then takes its config's
value); :func:`check_run_args` does the checks that need several flags at once.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Final

from baselines.backends import BACKENDS, CLUSTER_EXTRA_HINT
from baselines.results_io import check_writable

MAX_EPISODES: Final = 100_000
"""Largest ``--episodes`` (per suite): beyond it a run is a typo, not a plan."""
MAX_SEED: Final = 2**32 - 1
"""Largest ``--seed`` (first layout index): one 32-bit entropy word of the suite seeds."""
MAX_WORKERS: Final = 1024
"""Largest ``--workers`` (a Ray cluster may have more cores than this machine)."""
MAX_TIME_LIMIT: Final = 24 * 3600.0
"""Largest ``--max-time`` (simulated seconds per episode)."""
RAY_ADDRESS_ENV: Final = "RAY_ADDRESS"
"""Environment variable ``--ray-address`` defaults to (Ray's own convention)."""

_INT = re.compile(r"[+-]?[0-9]+")


def bounded_int(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse ``type``: a decimal integer in ``[lo, hi]`` (no float, bool or hex)."""

    def parse(text: str) -> int:
        if not _INT.fullmatch(text.strip()):
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer")
        value = int(text)
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{text!r} must be in [{lo}, {hi}]")
        return value

    parse.__name__ = "integer"  # argparse names the type in some messages
    return parse


def positive_seconds(text: str) -> float:
    """An argparse ``type``: a finite number of seconds in ``(0, MAX_TIME_LIMIT]``."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 < value <= MAX_TIME_LIMIT:  # also refuses nan and inf
        raise argparse.ArgumentTypeError(f"{text!r} must be in (0, {MAX_TIME_LIMIT:g}] s")
    return value


def existing_file(text: str) -> str:
    """An argparse ``type``: the path of an existing regular file (not a directory)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory, not a file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text!r}: no such file")
    if not os.access(path, os.R_OK):
        raise argparse.ArgumentTypeError(f"{text!r} is not readable")
    return text


def existing_dir(text: str) -> str:
    """An argparse ``type``: the path of an existing, readable directory."""
    path = Path(text)
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: no such directory")
    if not os.access(path, os.R_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{text!r} is not readable")
    return text


def utf8_json_file(text: str) -> str:
    """An argparse ``type``: an existing, readable UTF-8 file (its JSON is checked later)."""
    existing_file(text)
    try:
        Path(text).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise argparse.ArgumentTypeError(f"{text!r} is not UTF-8 text ({err.reason})") from None
    except OSError as err:
        raise argparse.ArgumentTypeError(f"{text!r}: {err.strerror}") from None
    return text


def _first_folder(path: Path) -> Path:
    """The nearest existing ancestor of ``path`` (where its folders would be made)."""
    return next(p for p in path.absolute().parents if p.exists())


def _cannot_create_in(folder: Path) -> str | None:
    """Why no file can be created in ``folder`` (None if one can): a real try, which also
    catches what permission bits do not tell, such as a read-only mount or /proc."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return None
    except OSError as err:
        return err.strerror or str(err)


def writable_file(text: str) -> str:
    """An argparse ``type``: a path a file can be written to (not a directory, parent
    writable), checked before the work starts rather than after it."""
    try:
        check_writable(text, "path")
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err).replace(f"path={text!r}", repr(text))) from None
    folder = _first_folder(Path(text))
    reason = _cannot_create_in(folder)
    if reason is not None:
        raise argparse.ArgumentTypeError(
            f"{text!r}: cannot create a file in {str(folder)!r}: {reason}"
        )
    return text


def writable_dir(text: str) -> str:
    """An argparse ``type``: a directory that exists and is writable, or can be made (its
    first existing ancestor is a writable directory)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file, not a directory")
    for folder in (path, *path.parents):
        if folder.exists():
            if not folder.is_dir():
                raise argparse.ArgumentTypeError(f"{text!r}: {str(folder)!r} is not a directory")
            reason = _cannot_create_in(folder)
            if reason is not None:
                raise argparse.ArgumentTypeError(
                    f"{text!r}: cannot create a file in {str(folder)!r}: {reason}"
                )
            break
    return text


def add_episode_flags(
    parser: argparse.ArgumentParser, *, episodes: int | None = 5, seed: int | None = 0
) -> None:
    """``--episodes`` (per suite) and ``--seed`` (first layout index); ``seed=None`` adds
    no ``--seed`` (the leaderboard always runs test layouts 0..N-1)."""
    shown = "the config's" if episodes is None else str(episodes)
    parser.add_argument(
        "--episodes",
        type=bounded_int(1, MAX_EPISODES),
        default=episodes,
        metavar="N",
        help=f"episodes per suite (1-{MAX_EPISODES}; default {shown})",
    )
    if seed is not None:
        parser.add_argument(
            "--seed",
            type=bounded_int(0, MAX_SEED),
            default=seed,
            metavar="S",
            help=f"first layout index: episode k runs layout S + k (default {seed})",
        )


def add_max_time_flag(parser: argparse.ArgumentParser, *, help_default: str) -> None:
    """``--max-time``: simulated seconds after which an episode ends as a timeout."""
    parser.add_argument(
        "--max-time",
        type=positive_seconds,
        default=None,
        metavar="SECONDS",
        help=f"simulated seconds after which an episode is a timeout (default: {help_default})",
    )


def add_worker_flags(parser: argparse.ArgumentParser, *, workers: int | None = 1) -> None:
    """``--workers``, ``--backend`` and ``--ray-address`` of the episode pool."""
    shown = "the config's" if workers is None else str(workers)
    parser.add_argument(
        "--workers",
        type=bounded_int(1, MAX_WORKERS),
        default=workers,
        metavar="K",
        help=f"parallel episode workers (1-{MAX_WORKERS}; default {shown}); "
        "results do not depend on it",
    )
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="process",
        help="worker pool: local processes (default) or a Ray cluster (the 'cluster' extra)",
    )
    parser.add_argument(
        "--ray-address",
        default=None,
        metavar="ADDRESS",
        help=f"Ray cluster to join with --backend ray (default: ${RAY_ADDRESS_ENV}, else a "
        "local Ray)",
    )


def add_progress_flag(parser: argparse.ArgumentParser) -> None:
    """``--no-progress``: no progress bar (tqdm, or a plain counter without it)."""
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def add_run_flags(
    parser: argparse.ArgumentParser,
    *,
    episodes: int | None = 5,
    seed: int | None = 0,
    workers: int | None = 1,
    max_time_default: str = "the suite's, 120",
) -> None:
    """Every shared flag: episodes, seed, max time, workers, backend, Ray address, progress."""
    add_episode_flags(parser, episodes=episodes, seed=seed)
    add_max_time_flag(parser, help_default=max_time_default)
    add_worker_flags(parser, workers=workers)
    add_progress_flag(parser)


def check_run_args(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Checks across flags (argparse ``error:`` and exit 2 on the first failure):
    ``--ray-address`` only with ``--backend ray``, and Ray installed for it. Fills
    ``args.ray_address`` from ``$RAY_ADDRESS`` when the Ray backend is used without one."""
    backend = getattr(args, "backend", "process")
    if backend != "ray":
        if getattr(args, "ray_address", None) is not None:
            parser.error(f"--ray-address {args.ray_address!r} needs --backend ray")
        return
    if importlib.util.find_spec("ray") is None:
        parser.error(CLUSTER_EXTRA_HINT)
    if args.ray_address is None:
        args.ray_address = os.environ.get(RAY_ADDRESS_ENV) or None
    elif not args.ray_address.strip():
        parser.error(f"--ray-address {args.ray_address!r} is empty")


__all__ = [
    "BACKENDS",
    "MAX_EPISODES",
    "MAX_SEED",
    "MAX_WORKERS",
    "add_episode_flags",
    "add_max_time_flag",
    "add_progress_flag",
    "add_run_flags",
    "add_worker_flags",
    "bounded_int",
    "check_run_args",
    "existing_file",
    "positive_seconds",
    "utf8_json_file",
    "writable_dir",
    "writable_file",
]
