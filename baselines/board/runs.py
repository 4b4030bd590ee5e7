"""The training runs of the learned entries: which run folders to reuse, which to train.

Each learned entry is trained with ``python -m train.ppo`` once per training seed, into
``<runs-dir>/<entry>__seed<S>``, and evaluated at the run's best validation checkpoint
(``best/``, named by its ``model.zip`` path; loaded from the safe files beside it,
``policy.json``, ``policy.pt`` and ``vecnormalize.npz``) or, with ``--checkpoint final``,
its last model. A run folder is reused
only when its ``config.json`` says the run finished (:func:`train.run_folder.finished_reason`:
an interrupted run is trained again, or with ``--skip-training`` left out, never evaluated as
if complete), holds the same resolved training arguments (all but ``out`` and ``progress``)
and the same ``source_digest`` (the code of the envs, layouts and training: a run of an older
controller is trained again). ``--skip-training`` trains nothing: it uses the finished run
folders that exist (warning when their arguments or code differ) and drops the seeds that
have none. Runs to train go through :func:`baselines.backends.map_unordered`, so they can run
on a Ray cluster; on one machine, one at a time (each already runs ``n_envs`` processes).
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Final

from baselines.board.entries import Config, Entry
from baselines.policies import RUN_CONFIG
from baselines.provenance import source_digest
from train.run_folder import BEST_DIR, MODEL, finished_reason

IGNORED_TRAIN_ARGS: Final = ("out", "progress", "lockstep")
"""Training arguments that do not make two runs different (``lockstep`` only groups the
envs into processes: the trained weights are the same bits, ``docs/training.md``)."""


@dataclass(frozen=True)
class RunState:
    """What an existing run folder is worth for a wanted run."""

    finished: bool
    """A complete run: model and config there, and the config says training finished."""
    matches: bool
    """Finished, with the wanted arguments and code: reusable as it is."""
    reason: str


def train_argv(entry: Entry, seed: int, run_dir: Path, cfg: Config) -> list[str]:
    """The ``train.ppo`` arguments of one learned run."""
    if entry.env_id is None:
        raise ValueError(f"entry {entry.name!r} is not a learned entry")
    argv = ["--env", entry.env_id, "--seed", str(seed), "--out", str(run_dir)]
    if cfg.timesteps is not None:
        argv += ["--timesteps", str(cfg.timesteps)]
    return argv + list(cfg.train_args)


def _comparable(args: Mapping[str, Any]) -> dict[str, Any]:
    plain = json.loads(json.dumps(dict(args)))
    return {k: v for k, v in plain.items() if k not in IGNORED_TRAIN_ARGS}


def run_state(run_dir: Path, wanted: Mapping[str, Any], digest: str | None = None) -> RunState:
    """Whether ``run_dir`` holds a finished run, and one of the ``wanted`` resolved training
    arguments and (if given) ``source_digest``."""
    cfg_path, model = run_dir / RUN_CONFIG, run_dir / MODEL
    if not model.is_file() or not cfg_path.is_file():
        return RunState(False, False, f"no {MODEL}/{RUN_CONFIG}")
    try:
        cfg = json.loads(cfg_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        return RunState(False, False, f"unreadable {cfg_path}: {err}")
    if not isinstance(cfg, dict):
        return RunState(False, False, f"{cfg_path} is not a JSON object")
    unfinished = finished_reason(cfg)
    if unfinished is not None:
        return RunState(False, False, unfinished)
    if digest is not None and cfg.get("source_digest") != digest:
        return RunState(True, False, "was trained on other code (source_digest differs)")
    have, want = _comparable(cfg.get("args", {})), _comparable(wanted)
    diff = sorted(k for k in set(have) | set(want) if have.get(k) != want.get(k))
    if diff:
        return RunState(
            True, False, "differs in " + ", ".join(f"{k}={have.get(k)!r}" for k in diff)
        )
    return RunState(True, True, "matches")


def run_matches(
    run_dir: Path, wanted: Mapping[str, Any], digest: str | None = None
) -> tuple[bool, str]:
    """(reusable, reason) of an existing run folder (:func:`run_state`)."""
    state = run_state(run_dir, wanted, digest)
    return state.matches, state.reason


def train_task(argv: list[str]) -> str:
    """One training run (module-level, so a worker process or Ray actor can run it)."""
    from train import ppo

    return str(ppo.main(argv))


def ensure_runs(
    entry: Entry, cfg: Config, runs_dir: Path, skip_training: bool, progress: bool
) -> list[tuple[int, Path]]:
    """(seed, model path) of every usable run of a learned entry, training what is missing."""
    from baselines.backends import map_unordered
    from train.config import parse_args

    digest = source_digest()
    plan: dict[int, Path] = {}
    to_train: list[tuple[int, list[str]]] = []
    for seed in cfg.train_seeds:
        run_dir = runs_dir / f"{entry.name}__seed{seed}"
        argv = train_argv(entry, seed, run_dir, cfg)
        state = run_state(run_dir, asdict(parse_args(argv)), digest)
        if state.matches:
            print(f"[leaderboard] {entry.name} seed {seed}: reusing {run_dir}")
        elif skip_training:
            if not state.finished:
                warnings.warn(
                    f"{entry.name} seed {seed}: no finished run in {run_dir} ({state.reason}); "
                    "skipped",
                    stacklevel=2,
                )
                continue
            warnings.warn(
                f"{entry.name} seed {seed}: using {run_dir}, which {state.reason}", stacklevel=2
            )
        else:
            print(f"[leaderboard] {entry.name} seed {seed}: training ({state.reason}) -> {run_dir}")
            to_train.append((seed, argv + ([] if progress else ["--no-progress"])))
        plan[seed] = run_dir
    if to_train:
        done = map_unordered(
            train_task,
            [argv for _, argv in to_train],
            workers=min(cfg.train_workers, len(to_train)),
            backend=cfg.backend,
            ray_address=cfg.ray_address,
        )
        for i, _ in done:
            seed = to_train[i][0]
            state = run_state(plan[seed], asdict(parse_args(to_train[i][1])), digest)
            if not state.matches:  # a run that trained but left no finished folder
                raise RuntimeError(f"{entry.name} seed {seed}: {plan[seed]} {state.reason}")
    out: list[tuple[int, Path]] = []
    for seed, run_dir in plan.items():
        model = run_dir / MODEL if cfg.checkpoint == "final" else run_dir / BEST_DIR / MODEL
        if not model.is_file():
            warnings.warn(f"{entry.name} seed {seed}: no {model}; skipped", stacklevel=2)
            continue
        out.append((seed, model))
    return out


def published_runs(entry: Entry, cfg: Config, folder: Path) -> dict[int, Path]:
    """``--models DIR``: {seed: DIR/<entry>__seed<S>} of the training seeds whose published
    model (:mod:`baselines.board.publish`) is there, to evaluate instead of training; a
    warning when one was trained with other arguments than this board would use."""
    from train.config import parse_args

    found: dict[int, Path] = {}
    for seed in cfg.train_seeds:
        model_dir = folder / f"{entry.name}__seed{seed}"
        cfg_path = model_dir / RUN_CONFIG
        if not cfg_path.is_file():
            continue
        try:
            have = json.loads(cfg_path.read_text(encoding="utf-8")).get("args", {})
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, AttributeError) as err:
            raise ValueError(f"--models: {cfg_path}: unreadable ({err})") from None
        want = asdict(parse_args(train_argv(entry, seed, model_dir, cfg)))
        have, want = _comparable(have), _comparable(want)
        diff = sorted(k for k in set(have) | set(want) if have.get(k) != want.get(k))
        if diff:
            warnings.warn(
                f"{entry.name} seed {seed}: {model_dir} was trained with other arguments ("
                + ", ".join(f"{k}={have.get(k)!r}" for k in diff)
                + "); evaluated as it is",
                stacklevel=2,
            )
        found[seed] = model_dir
    return found
