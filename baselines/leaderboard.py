"""The frog-env leaderboard: every entry on the same held-out seeds of every suite.

Usage (from the repo root)::

    python -m baselines.leaderboard                       # the full leaderboard (hours)
    python -m baselines.leaderboard --config small        # a tiny run (tests, a minute)
    python -m baselines.leaderboard --skip-training       # re-evaluate existing runs only
    python -m baselines.leaderboard --render leaderboard.json   # rewrite the outputs only
    python -m baselines.leaderboard --merge a/leaderboard.json b/leaderboard.json  # pieces
    python -m baselines.leaderboard --entry mine=runs/x/model.zip --entry mine=runs/y/model.zip
    python -m baselines.leaderboard --entry tuned=my_pkg.policies:TunedPolicy --only scripted
    python -m baselines.leaderboard --entry zoo=logs/ppo/frog_env-FrogCrossFoothold-v0_1
    python -m baselines.leaderboard --backend ray --ray-address auto --workers 32
    python -m baselines.leaderboard --episodes 20 --robust-episodes 100   # the defaults
    python -m baselines.leaderboard --publish-models baselines/models     # commit the models
    python -m baselines.leaderboard --models baselines/models     # re-evaluate the committed ones

This module is the command line; the parts are in :mod:`baselines.board`: the entries and
configurations (:mod:`~baselines.board.entries`), the training runs of the learned entries
(:mod:`~baselines.board.runs`), the episode store (:mod:`~baselines.board.store`), the
figures and their intervals (:mod:`~baselines.board.figures`), the markdown and the plot
(:mod:`~baselines.board.report`), the output files (:mod:`~baselines.board.files`) and the
published models (:mod:`~baselines.board.publish`).

Two tracks: the nominal suites (``--episodes``, default 20 test episodes each) and the
robustness suites of :data:`baselines.suites.ROBUST_SUITES` (``--robust-episodes``, default
100 each: a perturbation drawn per episode is noisier). Episode ``k`` of every suite is test
layout ``k`` with its env seed (:mod:`baselines.suites`), the same for every entry; training
only ever sees ``train`` and ``validation`` layouts. Evaluation goes through
:func:`baselines.evaluate.evaluate` (its worker pool: ``--workers``, ``--backend``,
``--ray-address``), in chunks whose episodes are kept in the episode store below
``<runs-dir>/episodes/`` as they finish: a rerun of the same command evaluates only the
episodes the store lacks, and a Ctrl-C keeps every finished episode (exit 130). Each
policy's results file is kept in ``<runs-dir>/eval/``, all of them in
``leaderboard.episodes.json.gz`` beside ``leaderboard.json``, so ``--render`` can recompute
the figures, and a copy of the board goes to ``<runs-dir>/leaderboard.json``: if another run
wrote the outputs in ``--out-dir`` meanwhile, they are not overwritten and this board is not
lost. A board made in pieces (``--only``, other machines) is put together by ``--merge``
(:mod:`baselines.board.merge`: same suites, episodes and code, evaluating nothing). Trained
models load from their safe files (``policy.json``, ``policy.pt``,
``vecnormalize.npz``); ``--trust-pickle`` lets one found only in SB3's pickles load.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from baselines import cli
from baselines.board.entries import BUILTIN_ENTRIES, CONFIGS, FIGURES, Config, Entry
from baselines.board.figures import CI_METHOD, STATISTICS, entry_suites
from baselines.board.files import (
    EPISODES_FILE,
    BoardError,
    episodes_blob,
    episodes_record,
    output_states,
    paired_section,
    render,
    write_board,
)
from baselines.board.merge import merge
from baselines.board.publish import PublishError, publish_model
from baselines.board.runs import ensure_runs, published_runs
from baselines.board.store import EpisodeStore, StoreError, evaluate_stored
from baselines.evaluate import EXIT_INTERRUPTED, EvaluationFailed
from baselines.policies import PolicyLoadError, load_policy
from baselines.provenance import code_source, machine, versions
from baselines.results_io import (
    WriteConflict,
    atomic_write_bytes,
    atomic_write_json,
    write_results,
)
from baselines.suites import get_suite

TRUST_PICKLE_HELP = (
    "allow unpickling a model that only exists as SB3's model.zip / vecnormalize.pkl (runs "
    "any code it holds)"
)


def parse_entry(text: str) -> tuple[str, str]:
    """``NAME=SPEC`` of ``--entry`` as (name, spec); ValueError naming the flag otherwise."""
    name, sep, spec = text.partition("=")
    if not sep or not name.strip() or not spec.strip():
        raise ValueError(f"--entry {text!r}: expected NAME=SPEC")
    return name.strip(), spec.strip()


def build_parser() -> argparse.ArgumentParser:
    """The ``python -m baselines.leaderboard`` parser (shared flags from :mod:`baselines.cli`)."""
    p = argparse.ArgumentParser(
        prog="python -m baselines.leaderboard",
        description="Evaluate every entry on the same held-out seeds of every suite; write "
        "LEADERBOARD.md, leaderboard.json and leaderboard.png.",
        epilog="Adding an entry: --entry NAME=SPEC, SPEC a trained model .zip (run folder "
        "with config.json and the exported policy files), an rl-zoo3 run folder (converted "
        "with 'python -m baselines.model_io convert RUN --trust-pickle'), "
        "'package.module:ClassName' (a "
        "Policy class) or a builtin name; repeat NAME=... to give one entry several seeds. "
        "Entries: " + ", ".join(e.name for e in BUILTIN_ENTRIES) + ".",
    )
    p.add_argument(
        "--config",
        choices=sorted(CONFIGS),
        default="full",
        help="base configuration (default full; small: a tiny smoke run)",
    )
    cli.add_episode_flags(p, episodes=None, seed=None)
    p.add_argument(
        "--robust-episodes",
        type=cli.bounded_int(1, cli.MAX_EPISODES),
        default=None,
        metavar="N",
        help=f"episodes per robustness suite (1-{cli.MAX_EPISODES}; default: the config's, "
        "full: 100); --episodes counts those of the nominal suites (full: 20)",
    )
    p.add_argument(
        "--train-seeds",
        type=cli.bounded_int(0, cli.MAX_SEED),
        nargs="+",
        default=None,
        metavar="S",
        help="training seeds of the learned entries (default: the config's)",
    )
    p.add_argument(
        "--timesteps",
        type=cli.bounded_int(1, 10**9),
        default=None,
        help="training steps per run (default: the config's; full: train.ppo's)",
    )
    p.add_argument("--suites", nargs="+", default=None, help="suites (default: the config's)")
    cli.add_worker_flags(p, workers=None)
    p.add_argument(
        "--robots",
        type=cli.bounded_int(1, 64),
        default=None,
        metavar="K",
        help="episodes each evaluation worker runs at once, in lockstep (same figures; "
        "default: the config's, full 8)",
    )
    p.add_argument(
        "--train-workers",
        type=cli.bounded_int(1, cli.MAX_WORKERS),
        default=None,
        metavar="K",
        help="training runs at a time (default 1: each run already uses n_envs processes)",
    )
    cli.add_max_time_flag(p, help_default="the config's")
    p.add_argument(
        "--runs-dir",
        default="runs/leaderboard",
        type=cli.writable_dir,
        help="training runs and per-policy results (default runs/leaderboard)",
    )
    p.add_argument(
        "--out-dir",
        default=".",
        type=cli.writable_dir,
        help="where the three outputs go (default .)",
    )
    p.add_argument(
        "--render",
        metavar="LEADERBOARD_JSON",
        type=cli.utf8_json_file,
        default=None,
        help="evaluate nothing: rewrite the outputs of this leaderboard.json into --out-dir "
        "(other options are ignored)",
    )
    p.add_argument(
        "--merge",
        metavar="LEADERBOARD_JSON",
        nargs="+",
        type=cli.utf8_json_file,
        default=None,
        help="evaluate nothing: merge boards that each ran some of the entries (same suites, "
        "episodes and code; each with its episodes file beside it) into one in --out-dir",
    )
    p.add_argument(
        "--bridge",
        metavar="ENTRY",
        default=None,
        help="with --merge: admit a board made by other code if it holds ENTRY with every "
        "episode identical to ENTRY's in the first board (that copy is dropped)",
    )
    p.add_argument(
        "--skip-training",
        action="store_true",
        help="train nothing: use the existing finished runs in --runs-dir",
    )
    p.add_argument(
        "--entry",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help="an extra entry (repeatable)",
    )
    p.add_argument(
        "--only",
        nargs="+",
        default=None,
        metavar="NAME",
        help="run only these builtin entries (user entries always run)",
    )
    p.add_argument(
        "--checkpoint",
        choices=("best", "final"),
        default=None,
        help="model of each training run: its best validation checkpoint or its final one "
        "(default: the config's, best)",
    )
    p.add_argument(
        "--models",
        metavar="DIR",
        type=cli.existing_dir,
        default=None,
        help="evaluate the learned entries' published models DIR/<entry>__seed<S>/ (e.g. "
        "baselines/models, the board's own) instead of training them; a seed with no model "
        "there is trained as usual",
    )
    p.add_argument("--trust-pickle", action="store_true", help=TRUST_PICKLE_HELP)
    p.add_argument(
        "--publish-models",
        metavar="DIR",
        type=cli.writable_dir,
        default=None,
        help="copy the safe files of every learned model the board evaluated (policy.json, "
        "policy.pt, vecnormalize.npz, config.json, learning_curve.csv; no pickle) to "
        "DIR/<entry>__seed<S>/, e.g. baselines/models (default: publish nothing)",
    )
    cli.add_progress_flag(p)
    return p


def resolve_config(args: argparse.Namespace) -> Config:
    """The ``--config`` configuration with every flag given on the command line applied."""
    cfg = CONFIGS[args.config]
    changes: dict[str, Any] = {"backend": args.backend, "ray_address": args.ray_address}
    names = ("episodes", "robust_episodes", "timesteps", "workers", "robots", "max_time")
    names = (*names, "checkpoint")
    for name in (*names, "train_workers"):
        if getattr(args, name) is not None:
            changes[name] = getattr(args, name)
    if args.train_seeds is not None:
        changes["train_seeds"] = tuple(args.train_seeds)
    if args.suites is not None:
        changes["suites"] = tuple(args.suites)
    return replace(cfg, **changes)


def _entries(args: argparse.Namespace, parser: argparse.ArgumentParser) -> list[Entry]:
    """The builtin entries ``--only`` keeps and the ``--entry`` ones (each spec loaded once
    now, so a bad one fails before hours of training, not after)."""
    known = {e.name for e in BUILTIN_ENTRIES}
    user: dict[str, list[str]] = {}
    try:
        for text in args.entry:
            name, spec = parse_entry(text)
            if name in known:
                raise ValueError(f"--entry {text!r}: {name!r} is a builtin entry's name")
            load_policy(spec, trust_pickle=args.trust_pickle)
            user.setdefault(name, []).append(spec)
    except (ValueError, PolicyLoadError) as err:
        parser.error(str(err))
    if args.only is not None and not set(args.only) <= known:
        parser.error(
            f"--only: unknown entries {sorted(set(args.only) - known)}; known {sorted(known)}"
        )
    entries = [e for e in BUILTIN_ENTRIES if args.only is None or e.name in args.only]
    return entries + [
        Entry(name, "user", "user entry (--entry)", tuple(specs)) for name, specs in user.items()
    ]


def evaluate_entry(
    entry: Entry,
    policies: list[tuple[str, str]],
    cfg: Config,
    store: EpisodeStore,
    runs_dir: Path,
    progress: bool,
    trust_pickle: bool,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Evaluate every (label, spec) of an entry, only the episodes the store lacks: its
    board record and its results (one per policy, each also written to
    ``<runs-dir>/eval/<entry>__<label>.json``)."""
    runs: list[dict[str, Any]] = []
    policies_out: list[dict[str, Any]] = []
    for label, spec in policies:
        res = evaluate_stored(
            store,
            entry.name,
            label,
            spec,
            cfg.suite_episodes(),
            max_time=cfg.max_time,
            workers=cfg.workers,
            backend=cfg.backend,
            ray_address=cfg.ray_address,
            progress=progress,
            trust_pickle=trust_pickle,
            robots=cfg.robots,
        )
        path = write_results(res, runs_dir / "eval" / f"{entry.name}__{label}.json")
        runs.append(res)
        policies_out.append({"label": label, "spec": spec, "results": str(path)})
    env_id = runs[-1]["policy"]["env_id"] if runs else None
    record = {
        "kind": entry.kind,
        "description": entry.description,
        "env_id": env_id if entry.env_id is None else entry.env_id,
        "policies": policies_out,
        "n_seeds": len(runs),
        "aggregate": "mean" if len(runs) <= 1 else "iqm",
        "suites": entry_suites(runs, cfg.suites),
        "not_applicable": {
            s: r for res in runs for s, r in res["config"]["not_applicable"].items()
        },
    }
    return record, runs


def _publish(board_entries: Mapping[str, Any], entries: Sequence[Entry], folder: Path) -> None:
    """``--publish-models``: every learned policy's safe files into ``folder``; each policy
    record names its copy (``published``)."""
    learned = {e.name for e in entries if e.kind == "learned"}
    for name, record in board_entries.items():
        if name not in learned:
            continue
        for policy in record["policies"]:
            dest = folder / f"{name}__{policy['label']}"
            publish_model(policy["spec"], dest)
            policy["published"] = str(dest)
            print(f"[leaderboard] published {policy['spec']} -> {dest}")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the leaderboard (or ``--render`` one); 0 on success, argparse's exit 2 on bad input."""
    parser = build_parser()
    args = parser.parse_args(argv)
    cli.check_run_args(parser, args)
    if args.merge is not None and args.render is not None:
        parser.error("--merge and --render: give one of them")
    if args.bridge is not None and args.merge is None:
        parser.error(f"--bridge {args.bridge!r} needs --merge")
    if args.render is not None:
        try:
            return render(Path(args.render), Path(args.out_dir))
        except (BoardError, WriteConflict) as err:
            parser.error(f"--render: {err}")
    if args.merge is not None:
        try:
            return merge(
                [Path(p) for p in args.merge],
                Path(args.out_dir),
                sys.argv[1:] if argv is None else argv,
                args.bridge,
            )
        except (BoardError, WriteConflict) as err:
            parser.error(f"--merge: {err}")
    cfg = resolve_config(args)
    try:
        for s in cfg.suites:
            get_suite(s)
    except ValueError as err:
        parser.error(f"--suites: {err}")
    entries = _entries(args, parser)
    published: dict[str, dict[int, Path]] = {}
    if args.models is not None:
        try:
            for e in entries:
                if e.kind == "learned":
                    published[e.name] = published_runs(e, cfg, Path(args.models))
        except ValueError as err:
            parser.error(str(err))
    runs_dir, out_dir = Path(args.runs_dir), Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    expect = output_states(out_dir)  # another run writing this board meanwhile: refused
    progress = not args.no_progress
    started = time.perf_counter()
    source = code_source()  # before anything is written next to the code
    command = shlex.join(
        ["python", "-m", "baselines.leaderboard", *(sys.argv[1:] if argv is None else argv)]
    )

    store = EpisodeStore(runs_dir)
    try:
        board_entries, results = _evaluate_all(entries, cfg, args, store, progress, published)
        if args.publish_models is not None:
            _publish(board_entries, entries, Path(args.publish_models))
    except KeyboardInterrupt:
        print(
            f"interrupted; the finished episodes are kept in {store.root}: rerun the same "
            "command to evaluate only the missing ones",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except EvaluationFailed as err:
        print(f"error: {err}; the finished episodes are kept in {store.root}", file=sys.stderr)
        return 1
    except (StoreError, PublishError, PolicyLoadError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1

    n_of = cfg.suite_episodes()
    blob = episodes_blob(results)
    board = {
        "config": {
            "config": args.config,
            "suites": list(cfg.suites),
            "episodes": cfg.episodes,
            "robust_episodes": cfg.robust_episodes,
            "suite_episodes": n_of,
            "split": "test",
            "indices": {s: list(range(n)) for s, n in n_of.items()},
            "train_seeds": list(cfg.train_seeds),
            "timesteps": cfg.timesteps,
            "train_args": list(cfg.train_args),
            "checkpoint": cfg.checkpoint,
            "max_time": cfg.max_time,
            "workers": cfg.workers,
            "robots": cfg.robots,
            "backend": cfg.backend,
            "train_workers": cfg.train_workers,
            "runs_dir": str(runs_dir),
            "episode_store": str(store.root),
            "episodes_file": episodes_record(blob),
            "figures": [f for f, *_ in FIGURES],
            "statistics": STATISTICS,
            "ci_method": CI_METHOD,
            "command": command,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "machine": machine(),
            "versions": versions(),
            "source": source,
            "wall_time_s": time.perf_counter() - started,
        },
        "entries": board_entries,
        "paired": paired_section(results, n_of),
    }
    atomic_write_bytes(runs_dir / EPISODES_FILE, blob)
    kept = atomic_write_json(runs_dir / "leaderboard.json", board)  # never lost to a conflict
    try:
        write_board(board, out_dir, expect, blob)
    except (BoardError, WriteConflict) as err:
        print(f"error: {err}; this board is kept in {kept} (--render it)", file=sys.stderr)
        return 1
    return 0


def _evaluate_all(
    entries: Sequence[Entry],
    cfg: Config,
    args: argparse.Namespace,
    store: EpisodeStore,
    progress: bool,
    published: Mapping[str, Mapping[int, Path]],
) -> tuple[dict[str, Any], dict[str, list[dict[str, Any]]]]:
    """Train what is missing and evaluate every entry: board records and results by entry
    (a learned entry's seeds in ``published`` from their published models, untrained)."""
    runs_dir = Path(args.runs_dir)
    board_entries: dict[str, Any] = {}
    results: dict[str, list[dict[str, Any]]] = {}
    for entry in entries:
        if entry.kind == "learned":
            found = published.get(entry.name, {})
            rest = replace(cfg, train_seeds=tuple(s for s in cfg.train_seeds if s not in found))
            trained = dict(found)
            if rest.train_seeds:
                trained.update(ensure_runs(entry, rest, runs_dir, args.skip_training, progress))
            policies = [(f"seed{s}", str(trained[s])) for s in cfg.train_seeds if s in trained]
            if not policies:
                warnings.warn(f"{entry.name}: no run to evaluate; left out", stacklevel=1)
                continue
        elif len(entry.specs) == 1:
            policies = [("policy", entry.specs[0])]
        else:
            policies = [(f"seed{i}", s) for i, s in enumerate(entry.specs)]
        print(f"[leaderboard] evaluating {entry.name} ({len(policies)} policy(ies))")
        board_entries[entry.name], results[entry.name] = evaluate_entry(
            entry, policies, cfg, store, runs_dir, progress, args.trust_pickle
        )
    return board_entries, results


if __name__ == "__main__":
    sys.exit(main())
