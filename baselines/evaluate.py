"""Evaluate a policy on the fixed suites: ``python -m baselines.evaluate``.

Usage (from the repo root)::

    python -m baselines.evaluate --policy scripted --suite flat sparse --episodes 5 \\
        --seed 0 --out results.json [--split test|validation|train] [--workers K] [--name NAME]
    python -m baselines.evaluate --policy runs/NAME/model.zip --suite dense --episodes 50
    python -m baselines.evaluate --policy scripted --layout a.json b.json --plot --video
    python -m baselines.evaluate ... --workers 8 --backend ray [--ray-address HOST:PORT]
    python -m baselines.evaluate ... --robots 1   # one episode per worker at a time
    python -m baselines.evaluate ... --resume results.json     # after a Ctrl-C

Episode ``k < N`` of a suite runs layout ``index = seed + k`` of the split (see
:mod:`baselines.suites`), passed as ``env.reset(seed=suite.episode_seed(index),
options={"layout": layout})``. ``--layout`` runs each file once as the suite ``layouts``.
Every flag is checked before the first episode (one ``error:`` line, exit 2).

Ctrl-C stops the workers within seconds and writes the finished episodes to ``--out``,
marked ``config.partial: true`` with the missing ``config.missing: {suite: [index, ..]}``
(exit 130); ``--resume FILE`` with the same flags runs only the missing episodes and writes
the whole run (to FILE unless ``--out`` says otherwise): episode for episode the results of
an uninterrupted run. The results file is replaced atomically; if another run wrote it in the
meantime, this run's results go beside it (``<stem>.conflict-<time>-<pid>.json``, exit 1).

Output JSON::

    {"policy": {"name", "spec", "env_id", "env_kwargs"},
     "config": {"suites": {name: suite}, "episodes", "seed", "split", "indices": {name: [..]},
                "partial", "missing": {name: [..]}, "source_digest", "workers", "backend",
                "robots", "wall_time", "ci_method", "versions", "source": {"commit", "modified"},
                "command", "created"},
     "episodes": [{"suite", "split", "index", "seed", "layout", "outcome", "success", ...}],
     "summary": {suite: {"episodes", "success_rate": {"mean", "ci95", "n", "count"}, ...,
                         figure: {"mean", "ci95", "n"}, "outcomes": {...}}}}

(figures: :mod:`baselines.metrics`; NaN is written as ``null``). The Python API
:func:`evaluate` returns the same dict (with NaN floats) for the leaderboard.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering for --video

import argparse
import copy
import importlib.util
import sys
import textwrap
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Final, TextIO

import gymnasium as gym

from baselines import cli, metrics, video
from baselines.backends import WorkerError, map_unordered
from baselines.formatting import as_float, fmt_number
from baselines.policies import Policy, PolicyLoadError, load_policy, policy_spec
from baselines.provenance import code_source, source_digest, versions
from baselines.results_io import (
    WriteConflict,
    file_state,
    jsonable,
    load_results,
    write_results,
)
from baselines.rollout import episode_indices, make_env, run_episode, run_episodes
from baselines.suites import SPLITS, Suite, get_suite, layout_files_suite, suite_names

EXIT_INTERRUPTED: Final = 130
"""Exit status after a Ctrl-C (128 + SIGINT), the partial results written."""
EXIT_NOT_WRITTEN: Final = 1
"""Exit status when the results could not go to ``--out`` (conflict or failed write) or an
episode failed (the finished ones written, partial)."""
MAX_ROBOTS: Final = 64
"""Most episodes a worker runs at once (``--robots``)."""
DEFAULT_ROBOTS: Final = 8
"""``--robots`` when not given: in lockstep, 8 robots cost about half as much CPU per
episode as one at a time (``docs/design.md``, section 7), with the same figures."""
IDENTITY_KEYS: Final = ("suites", "episodes", "seed", "split", "indices", "source_digest")
"""The ``config`` entries a resumed run must share with its partial file (with the policy)."""

Task = tuple[Suite, int, str]
"""One episode to run: suite, layout index, split."""

# --------------------------------------------------------------------------- workers

_WORKER: dict[str, Any] = {}


def _worker_init(payload: Policy | str, name: str | None, trust_pickle: bool = False) -> None:
    """Pool initializer: the policy (rebuilt from its spec, or unpickled) and an env cache."""
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass
    if isinstance(payload, str):
        policy = load_policy(payload, name, trust_pickle=trust_pickle)
    else:
        policy = payload
    _WORKER.clear()
    _WORKER.update(policy=policy, envs={}, robots={}, more=[], load=(payload, name, trust_pickle))


def _worker_run(task: Task) -> dict[str, Any]:
    """One episode in a worker (the env of each suite built once per worker)."""
    suite, index, split = task
    policy: Policy = _WORKER["policy"]
    envs: dict[Suite, gym.Env] = _WORKER["envs"]
    if suite not in envs:
        envs[suite] = make_env(policy, suite)
    return run_episode(envs[suite], policy, suite, index, split)


def _policies(k: int) -> list[Policy]:
    """``k`` policy objects of the worker's policy, one per robot run in lockstep (a policy
    may keep state over its episode): the first is the worker's, the others rebuilt from
    its spec the same way (or copied, for a policy object run inline)."""
    more: list[Policy] = _WORKER["more"]
    payload, name, trust = _WORKER["load"]
    while len(more) < k - 1:
        if isinstance(payload, str):
            more.append(load_policy(payload, name, trust_pickle=trust))
        else:
            more.append(copy.deepcopy(_WORKER["policy"]))
    return [_WORKER["policy"], *more[: k - 1]]


def _robot_envs(suite: Suite, k: int) -> list[gym.Env]:
    """``k`` envs of ``suite`` for the worker's lockstep robots (built once per worker)."""
    envs: list[gym.Env] = _WORKER["robots"].setdefault(suite, [])
    while len(envs) < k:
        envs.append(make_env(_WORKER["policy"], suite))
    return envs[:k]


def _worker_run_chunk(
    chunk: list[Task], on_result: Callable[[int, dict[str, Any]], None] | None = None
) -> list[dict[str, Any]]:
    """Episodes of one suite and split run together in lockstep in a worker
    (:func:`baselines.rollout.run_episodes`), each with the figures it gets alone; a chunk
    of one is :func:`_worker_run`."""
    if len(chunk) == 1:
        episode = _worker_run(chunk[0])
        if on_result is not None:
            on_result(0, episode)
        return [episode]
    suite, _, split = chunk[0]
    k = len(chunk)
    return run_episodes(
        _robot_envs(suite, k), _policies(k), suite, [i for _, i, _ in chunk], split, on_result
    )


def _chunks(tasks: Sequence[Task], todo: Sequence[int], robots: int) -> list[list[int]]:
    """``todo`` (indices into ``tasks``) cut into runs of at most ``robots`` consecutive
    episodes of one suite and split: what a worker runs in lockstep."""
    out: list[list[int]] = []
    for t in todo:
        last = out[-1] if out else None
        if last and len(last) < robots and tasks[last[0]][0::2] == tasks[t][0::2]:
            last.append(t)
        else:
            out.append([t])
    return out


def _close_inline_worker() -> None:
    for env in _WORKER.get("envs", {}).values():
        env.close()
    for envs in _WORKER.get("robots", {}).values():
        for env in envs:
            env.close()
    _WORKER.clear()


# --------------------------------------------------------------------------- progress


class _Progress:
    """Episodes done: a tqdm bar if tqdm is installed, else a one-line counter on a
    terminal's stderr, else nothing. tqdm is imported only when a bar is shown."""

    def __init__(self, total: int, desc: str, enabled: bool) -> None:
        self.total, self.desc, self.done = total, desc, 0
        self.bar: Any = None
        self.plain = False
        if not enabled:
            return
        try:
            from tqdm import tqdm
        except ImportError:
            self.plain = sys.stderr.isatty()
            return
        self.bar = tqdm(total=total, desc=desc, unit="ep", dynamic_ncols=True)

    def update(self) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update()
        elif self.plain:
            print(f"\r{self.desc}: {self.done}/{self.total} ep", end="", file=sys.stderr)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.plain:
            print(file=sys.stderr)


# --------------------------------------------------------------------------- API


class EvaluationInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`evaluate`: ``results`` holds the finished episodes, marked
    ``config.partial`` (a KeyboardInterrupt, so callers that do not care still stop);
    ``new`` is how many of them this run added."""

    def __init__(self, results: dict[str, Any], new: int) -> None:
        super().__init__("evaluation interrupted")
        self.results, self.new = results, new


class EvaluationFailed(RuntimeError):
    """An episode raised (in the policy, the env or a worker): ``results`` holds the
    finished episodes, marked partial, ``new`` how many this run added; the episode's error
    is the ``__cause__``."""

    def __init__(self, message: str, results: dict[str, Any], new: int) -> None:
        super().__init__(message)
        self.results, self.new = results, new


@dataclass(frozen=True)
class Plan:
    """A checked run: which episodes, of which policy, and those a partial file already has.

    Built by :func:`plan_run` before any episode runs, so every mistake in the arguments
    (or a partial file that does not match them) is an error before the work starts.
    """

    policy: Policy
    spec: str | None
    suites: tuple[Suite, ...]
    episodes: int
    seed: int
    split: str
    tasks: tuple[Task, ...]
    """Every episode of the run, in results order."""
    digest: str
    """:func:`baselines.provenance.source_digest` of the code that defines the episodes."""
    done: Mapping[int, dict[str, Any]]
    """Episodes (by position in ``tasks``) read from the ``resume`` results."""
    trust_pickle: bool = False
    """Whether workers may unpickle a model found only in SB3's pickle form (its spec's)."""

    def identity(self) -> dict[str, Any]:
        """What a partial file must share with this run to be resumed by it."""
        return {
            "policy": {
                "name": self.policy.name,
                "spec": self.spec,
                "env_id": self.policy.env_id,
                "env_kwargs": jsonable(self.policy.env_kwargs),
            },
            "suites": {s.name: s.to_dict() for s in self.suites},
            "episodes": self.episodes,
            "seed": self.seed,
            "split": self.split,
            "indices": {s.name: episode_indices(s, self.episodes, self.seed) for s in self.suites},
            "source_digest": self.digest,
        }


def _check_count(name: str, value: Any, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise ValueError(f"{name}={value!r} must be an int >= {lo}")
    return value


def _first_difference(a: Any, b: Any, path: str) -> str | None:
    """The first key path where ``a`` (the file's) and ``b`` (this run's) differ."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        for key in [*a, *(k for k in b if k not in a)]:
            if key not in a or key not in b:
                return f"{path}.{key}"
            diff = _first_difference(a[key], b[key], f"{path}.{key}")
            if diff is not None:
                return diff
        return None
    return None if jsonable(a) == jsonable(b) else path


def _resumed_episodes(
    resume: Mapping[str, Any], identity: Mapping[str, Any], tasks: Sequence[Task]
) -> dict[int, dict[str, Any]]:
    """The episodes of a partial results file, by position in ``tasks``; ValueError if the
    file is complete, inconsistent or of another run (naming the first differing entry)."""
    config = resume.get("config")
    if not isinstance(config, Mapping) or config.get("partial") is not True:
        raise ValueError("not a partial results file (config.partial is not true)")
    recorded = {"policy": resume.get("policy"), **{k: config.get(k) for k in IDENTITY_KEYS}}
    diff = _first_difference(recorded, identity, "")
    if diff is not None:
        key = diff.lstrip(".")
        if key == "source_digest":
            raise ValueError(
                "recorded with other code: the env, suite or metrics sources changed since "
                "(config.source_digest differs); run it again without --resume"
            )
        file_value, here = _lookup(recorded, key), _lookup(identity, key)
        raise ValueError(
            f"recorded with other flags: {key} is {file_value!r} in the file, {here!r} here"
        )
    position = {(s.name, index): i for i, (s, index, _) in enumerate(tasks)}
    done: dict[int, dict[str, Any]] = {}
    for ep in resume["episodes"] if isinstance(resume["episodes"], list) else [None]:
        if not isinstance(ep, Mapping):
            raise ValueError(f"episode {ep!r} is not a JSON object")
        key = (ep.get("suite"), ep.get("index"))
        if isinstance(key[1], bool) or not isinstance(key[1], int):
            raise ValueError(f"episode {key}: index {key[1]!r} is not an int")
        if key not in position or position[key] in done:
            raise ValueError(f"episode {key} is not one of the run's, or is there twice")
        try:
            numeric = {f: as_float(ep.get(f)) for f in metrics.NUMERIC_FIGURES if f in ep}
        except TypeError as err:
            raise ValueError(f"episode {key}: {err}") from None
        done[position[key]] = {**ep, **numeric}
    missing = _missing(tasks, done)
    if jsonable(config.get("missing")) != jsonable(missing):
        raise ValueError(f"config.missing does not match its episodes (missing: {missing})")
    return done


def _lookup(data: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(data, Mapping) or part not in data:
            return "<absent>"
        data = data[part]
    return data


def _missing(tasks: Sequence[Task], done: Mapping[int, Any]) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for i, (suite, index, _) in enumerate(tasks):
        if i not in done:
            out.setdefault(suite.name, []).append(index)
    return out


def plan_run(
    policy: Policy | str,
    suites: Iterable[Suite | str],
    episodes: int = 5,
    seed: int = 0,
    split: str = "test",
    *,
    name: str | None = None,
    max_time: float | None = None,
    resume: Mapping[str, Any] | None = None,
    trust_pickle: bool = False,
) -> Plan:
    """Check the arguments and list the episodes; ValueError (PolicyLoadError for the
    policy) naming the bad argument. ``resume``: a partial results dict to continue;
    ``trust_pickle``: see :func:`baselines.policies.load_policy` (for the workers too)."""
    if split not in SPLITS:
        raise ValueError(f"split={split!r} must be one of {SPLITS}")
    _check_count("episodes", episodes, 1)
    _check_count("seed", seed, 0)
    if not isinstance(trust_pickle, bool):
        raise TypeError(f"trust_pickle must be True or False, got {trust_pickle!r}")
    pol = (
        load_policy(policy, name, trust_pickle=trust_pickle) if isinstance(policy, str) else policy
    )
    if name is not None:
        pol.name = name
    spec = policy if isinstance(policy, str) else policy_spec(pol)
    suite_list = [get_suite(s) if isinstance(s, str) else s for s in suites]
    if max_time is not None:
        suite_list = [replace(s, max_time=float(max_time)) for s in suite_list]
    if not suite_list:
        raise ValueError("no suite to evaluate")
    names = [s.name for s in suite_list]
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate suites in {names}")
    tasks = tuple(
        (suite, index, split)
        for suite in suite_list
        for index in episode_indices(suite, episodes, seed)
    )
    digest = source_digest()
    plan = Plan(
        pol, spec, tuple(suite_list), episodes, seed, split, tasks, digest, {}, trust_pickle
    )
    return plan if resume is None else resume_plan(plan, resume)


def resume_plan(plan: Plan, resume: Mapping[str, Any]) -> Plan:
    """``plan`` keeping the episodes of ``resume``, a partial results dict of the same run;
    ValueError if it is complete, inconsistent or of another run (naming what differs)."""
    return replace(plan, done=_resumed_episodes(resume, plan.identity(), plan.tasks))


def run_plan(
    plan: Plan,
    *,
    workers: int = 1,
    backend: str = "process",
    ray_address: str | None = None,
    progress: bool = True,
    robots: int = 1,
) -> dict[str, Any]:
    """Run the plan's missing episodes; the results dict (see the module doc).

    With ``workers > 1`` (or the Ray backend) each worker rebuilds the policy from its spec
    (or unpickles it) and its own envs; results do not depend on ``workers`` or ``backend``.
    ``robots > 1``: each worker runs up to that many episodes of a suite at once, in
    lockstep (:func:`baselines.rollout.run_episodes`: the controller's CPG and joint-target
    work batched), with the same figures per episode; a worker stopped by Ctrl-C or an
    error loses the episodes it had in flight (inline, the finished ones are kept).
    Ctrl-C raises :class:`EvaluationInterrupted`, an episode's error
    :class:`EvaluationFailed`, both carrying the finished episodes.
    """
    _check_count("workers", workers, 1)
    _check_count("robots", robots, 1)
    if backend not in cli.BACKENDS:
        raise ValueError(f"backend={backend!r} must be one of {cli.BACKENDS}")
    results: dict[int, dict[str, Any]] = dict(plan.done)
    todo = [i for i in range(len(plan.tasks)) if i not in results]
    inline = workers <= 1 and backend == "process"
    payload: Policy | str = plan.policy if inline or plan.spec is None else plan.spec
    bar = _Progress(len(todo), plan.policy.name, progress)
    started = time.perf_counter()
    stopped: BaseException | None = None
    # No more robots per chunk than keep every worker busy: 3 episodes on 2 workers run as
    # 2 + 1, not 3 + 0 (the figures do not depend on how the episodes are grouped).
    per_worker = -(-len(todo) // workers)  # workers >= 1: checked above
    chunks = _chunks(plan.tasks, todo, robots if inline else max(1, min(robots, per_worker)))
    stopped = _run_chunks(
        plan, chunks, results, bar, inline, payload, workers, backend, ray_address
    )
    out = _results(plan, results, workers, backend, time.perf_counter() - started, robots)
    new = len(results) - len(plan.done)
    if isinstance(stopped, KeyboardInterrupt):
        raise EvaluationInterrupted(out, new) from None
    if stopped is not None:
        raise EvaluationFailed(_failure_line(stopped, plan, todo), out, new) from stopped
    return out


class _EpisodeError(Exception):
    """A worker's error, its message naming the episode(s) it was running."""


def _named(message: str, err: BaseException) -> _EpisodeError:
    named = _EpisodeError(message)
    named.__cause__ = err
    return named


def _run_chunks(
    plan: Plan,
    chunks: list[list[int]],
    results: dict[int, dict[str, Any]],
    bar: _Progress,
    inline: bool,
    payload: Policy | str,
    workers: int,
    backend: str,
    ray_address: str | None,
) -> BaseException | None:
    """Run ``chunks`` of episodes (one episode each for ``robots=1``, else up to that many
    in lockstep) into ``results``; what stopped them, if anything (the finished episodes
    stay in ``results``)."""
    # The workers' functions by their importable name: under ``python -m baselines.evaluate``
    # this module is __main__, whose functions Ray would pickle by value, each with a copy
    # of _WORKER of its own (so the initializer's policy would not be the one run sees).
    from baselines import evaluate as worker_module

    if inline:
        worker_module._worker_init(payload, plan.policy.name, plan.trust_pickle)
        try:
            for chunk in chunks:

                def done(k: int, episode: dict[str, Any], chunk: list[int] = chunk) -> None:
                    results[chunk[k]] = episode
                    bar.update()

                worker_module._worker_run_chunk([plan.tasks[t] for t in chunk], done)
        except (KeyboardInterrupt, Exception) as err:
            return err
        finally:
            worker_module._close_inline_worker()
            bar.close()
        return None
    episodes = map_unordered(
        worker_module._worker_run_chunk,
        [[plan.tasks[t] for t in chunk] for chunk in chunks],
        workers=workers,
        backend=backend,
        initializer=worker_module._worker_init,
        initargs=(payload, plan.policy.name, plan.trust_pickle),
        ray_address=ray_address,
    )
    try:
        for k, figures in episodes:
            for t, episode in zip(chunks[k], figures, strict=True):
                results[t] = episode
                bar.update()
    except (KeyboardInterrupt, Exception) as err:
        if isinstance(err, WorkerError):
            names = [f"{plan.tasks[t][0].name}-{plan.tasks[t][1]}" for t in chunks[err.index]]
            which = (
                f"episode {names[0]}" if len(names) == 1 else f"one of episodes {', '.join(names)}"
            )
            return _named(f"{which}: {err}", err)
        return err
    finally:
        episodes.close()
        bar.close()
    return None


def _failure_line(err: BaseException, plan: Plan, todo: Sequence[int]) -> str:
    """One line naming the episode that failed (when the pool says which) and the error."""
    if isinstance(err, _EpisodeError):
        return str(err)
    return f"{type(err).__name__}: {err}"


def _results(
    plan: Plan,
    done: Mapping[int, dict[str, Any]],
    workers: int,
    backend: str,
    wall: float,
    robots: int = 1,
) -> dict[str, Any]:
    """The results dict of the finished episodes ``done`` (partial if some are missing)."""
    episodes_out = [done[i] for i in range(len(plan.tasks)) if i in done]
    identity = plan.identity()
    missing = _missing(plan.tasks, done)
    return {
        "policy": identity["policy"],
        "config": {
            **{k: identity[k] for k in ("suites", "episodes", "seed", "split", "indices")},
            "partial": bool(missing),
            "missing": missing,
            "source_digest": identity["source_digest"],
            "workers": workers,
            "backend": backend,
            "robots": robots,
            "wall_time": wall,
            "ci_method": metrics.CI_METHOD,
            "versions": versions(),
            "source": code_source(),
            "command": " ".join(sys.argv),
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        },
        "episodes": episodes_out,
        "summary": {
            s.name: metrics.summarize([e for e in episodes_out if e["suite"] == s.name])
            for s in plan.suites
        },
    }


def evaluate(
    policy: Policy | str,
    suites: Iterable[Suite | str],
    episodes: int = 5,
    seed: int = 0,
    split: str = "test",
    *,
    workers: int = 1,
    backend: str = "process",
    ray_address: str | None = None,
    name: str | None = None,
    progress: bool = True,
    max_time: float | None = None,
    resume: Mapping[str, Any] | None = None,
    trust_pickle: bool = False,
    robots: int = 1,
) -> dict[str, Any]:
    """Run ``episodes`` episodes of every suite; the results dict (see the module doc).

    ``policy``: a :class:`Policy` or a spec for :func:`load_policy`. ``max_time`` (s,
    simulated) overrides every suite's episode time limit; ``resume`` is a partial results
    dict whose episodes are kept and ``trust_pickle`` lets a pickled SB3 model load
    (:func:`plan_run`); workers, backend and robots: :func:`run_plan`.
    """
    plan = plan_run(
        policy,
        suites,
        episodes,
        seed,
        split,
        name=name,
        max_time=max_time,
        resume=resume,
        trust_pickle=trust_pickle,
    )
    return run_plan(
        plan,
        workers=workers,
        backend=backend,
        ray_address=ray_address,
        progress=progress,
        robots=robots,
    )


# --------------------------------------------------------------------------- table


TABLE_COLUMNS: tuple[tuple[str, str, float, str, str], ...] = (
    ("violations", "viol/ep", 1.0, ".2f", "forbidden-zone touchdowns per episode"),
    ("distance", "dist m", 1.0, ".2f", "forward distance covered"),
    ("speed", "m/s", 1.0, ".3f", "forward speed, distance / simulated duration"),
    ("cost_of_transport", "CoT", 1.0, ".2f", "cost of transport, energy / (m g distance)"),
    ("foothold_error_mean", "fh cm", 100.0, ".1f", "mean |actual - planned| foothold x"),
    ("trot_fraction", "trot", 1.0, ".2f", "share of gait periods in trot"),
    ("max_abs_yaw_deg", "yaw deg", 1.0, ".1f", "largest |heading|"),
    ("lateral_drift", "drift cm", 100.0, ".1f", "largest |y| of the trunk centre"),
    ("track_drift", "track cm", 100.0, ".1f", "largest |y| of the foot tracks' ground line"),
)
"""(figure, header, scale, format, meaning) of the stdout table's mean columns."""
OUTCOME_LETTERS = {
    "goal": "g",
    "stopped": "s",
    "fell": "f",
    "violation": "v",
    "timeout": "t",
    "diverged": "d",
}


def table_caption() -> str:
    """What every column of the table means (printed under it)."""
    letters = ", ".join(f"{v} {k}" for k, v in OUTCOME_LETTERS.items())
    columns = "; ".join(f"{label}: {meaning}" for _, label, _, _, meaning in TABLE_COLUMNS)
    return (
        "n: episodes; success % [CI]: success rate (impassable: stopped before the strip) "
        "with its exact (Clopper-Pearson) 95 % interval; "
        f"outcomes: {letters}; means over the episodes "
        f"(95 % CIs in the JSON, - where undefined): {columns}"
    )


def table_rows(summary: Mapping[str, Mapping[str, Any]]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the stdout table: success with its exact (Clopper-Pearson) 95 %
    CI, outcome counts, and the means of the other figures (their CIs are in the JSON)."""
    header = ["suite", "n", "success % [CI]", "outcomes"]
    header += [label for _, label, _, _, _ in TABLE_COLUMNS]
    rows = []
    for name, s in summary.items():
        sr = s["success_rate"]
        lo, hi = sr["ci95"]
        pct = [fmt_number(x, 100, ".0f") for x in (sr["mean"], lo, hi)]
        success = f"{pct[0]} [{pct[1]}-{pct[2]}]"
        outcomes = " ".join(f"{OUTCOME_LETTERS[k]}{v}" for k, v in s["outcomes"].items() if v)
        row = [name, str(s["episodes"]), success, outcomes]
        row += [fmt_number(s[key]["mean"], scale, fmt) for key, _, scale, fmt, _ in TABLE_COLUMNS]
        rows.append(row)
    return header, rows


def print_table(results: Mapping[str, Any], file: TextIO | None = None) -> None:
    """The per-suite summary as a table (rich if installed, else plain text), and the
    caption explaining its columns."""
    header, rows = table_rows(results["summary"])
    title = f"{results['policy']['name']} ({results['config']['split']} split)"
    if results["config"].get("partial"):
        title += ", partial"
    out = file or sys.stdout
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:
        print(title, file=out)
        widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
        for r in [header, *rows]:
            print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)), file=out)
        print(textwrap.fill(table_caption(), width=100), file=out)
        return
    table = Table(title=title, caption=table_caption(), caption_justify="left")
    for h in header:
        table.add_column(h, justify="left" if h == "suite" else "right")
    for r in rows:
        table.add_row(*r)
    width = None if out.isatty() else 150  # no terminal (a log, a pipe): do not wrap at 80
    Console(file=out, width=width).print(table)


# --------------------------------------------------------------------------- CLI


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m baselines.evaluate",
        description="Evaluate a frog-env policy on fixed seeded suites.",
    )
    p.add_argument(
        "--policy",
        default="scripted",
        help="scripted | blind | random | path/to/model.zip | package.module:ClassName",
    )
    p.add_argument("--name", default=None, help="label of the policy in the results")
    p.add_argument(
        "--trust-pickle",
        action="store_true",
        help="let a trained model found only in SB3's pickle form (model.zip, "
        "vecnormalize.pkl) be unpickled, which runs any code the files hold: only for runs "
        "you trust (convert them once with python -m baselines.model_io convert)",
    )
    p.add_argument(
        "--suite",
        nargs="+",
        default=None,
        choices=suite_names(),
        metavar="NAME",
        help=f"suites to run ({', '.join(suite_names())}); default flat sparse "
        "(none when --layout is given)",
    )
    p.add_argument(
        "--layout",
        nargs="+",
        type=cli.utf8_json_file,
        default=None,
        metavar="FILE",
        help="layout JSON files, run once each as the suite 'layouts'",
    )
    p.add_argument(
        "--split",
        choices=SPLITS,
        default="test",
        help="test (held out, leaderboard), validation (training's evaluation) or train",
    )
    cli.add_run_flags(p)
    p.add_argument(
        "--robots",
        type=cli.bounded_int(1, MAX_ROBOTS),
        default=DEFAULT_ROBOTS,
        metavar="K",
        help="episodes each worker runs at once, in lockstep: the controller ids batch "
        "their CPG and joint-target work across them (speed: docs/design.md); every "
        f"episode's figures are those of a run one at a time (default {DEFAULT_ROBOTS}; 1: "
        "one at a time)",
    )
    p.add_argument(
        "--out",
        type=cli.writable_file,
        default=None,
        help="results JSON (default results.json, or the --resume file)",
    )
    p.add_argument(
        "--resume",
        type=cli.utf8_json_file,
        default=None,
        metavar="PARTIAL_JSON",
        help="continue an interrupted run: run only the episodes this partial results file "
        "lacks (the other flags must be the run's)",
    )
    p.add_argument(
        "--plot",
        action="store_true",
        help="re-run episode --plot-episode with a trajectory recording and plot it",
    )
    p.add_argument("--video", action="store_true", help="also write an mp4 of that crossing")
    p.add_argument(
        "--plot-episode",
        type=cli.bounded_int(0, cli.MAX_EPISODES * len(suite_names())),
        default=None,
        metavar="K",
        help="index in the results' episode list to plot (default 0)",
    )
    p.add_argument(
        "--plot-dir",
        type=cli.writable_dir,
        default=None,
        help="directory of the plots and video (default: <out stem>_plots)",
    )
    p.add_argument(
        "--plot-full", action="store_true", help="also Fig. 4/5 over the whole run (*_full.png)"
    )
    video.add_video_arguments(p)
    return p


def _check_plot_args(args: argparse.Namespace, n_episodes: int) -> str | None:
    """The first problem of the plot flags, or None."""
    if not (args.plot or args.video):
        for flag, value in (("--plot-episode", args.plot_episode), ("--plot-dir", args.plot_dir)):
            if value is not None:
                return f"{flag} {value!r} needs --plot or --video"
        return None
    if importlib.util.find_spec("matplotlib") is None:
        return "--plot/--video needs matplotlib: pip install '.[plot]'"
    if args.video:
        try:
            video.require_video_writer()
        except video.VideoUnavailable as err:
            return str(err)
    k = 0 if args.plot_episode is None else args.plot_episode
    if k >= n_episodes:
        last = n_episodes - 1
        return f"--plot-episode {k} out of range: the run has episodes 0-{last}"
    return None


def _plan_from_args(args: argparse.Namespace) -> Plan:
    """The checked plan of the command line (ValueError naming the flag otherwise)."""
    if args.name is not None and not args.name.strip():
        raise ValueError(f"--name {args.name!r} is empty")
    suites: list[Suite] = [get_suite(n) for n in (args.suite or [])]
    if args.layout:
        try:
            suites.append(layout_files_suite(args.layout))
        except ValueError as err:
            raise ValueError(f"--layout: {err}") from None
    elif not suites:
        suites = [get_suite("flat"), get_suite("sparse")]
    try:
        policy = load_policy(args.policy, args.name, trust_pickle=args.trust_pickle)
    except PolicyLoadError as err:
        raise ValueError(f"--policy {args.policy!r}: {err}") from None
    try:
        plan = plan_run(
            policy,
            suites,
            args.episodes,
            args.seed,
            args.split,
            name=args.name,
            max_time=args.max_time,
            trust_pickle=args.trust_pickle,
        )
    except ValueError as err:
        raise ValueError(f"--suite: {err}") from None  # the only check left: duplicates
    if args.resume is None:
        return plan
    try:
        return resume_plan(plan, load_results(args.resume))
    except RecursionError:
        raise ValueError(f"--resume {args.resume!r}: JSON nested too deeply") from None
    except ValueError as err:
        raise ValueError(f"--resume {args.resume!r}: {err}") from None


def _write(results: Mapping[str, Any], out: Path, expect: Any) -> tuple[Path | None, str]:
    """Write ``results`` to ``out`` if nobody else did since ``expect``; else beside it.

    Returns the path written (None if none) and the line to print.
    """
    try:
        return write_results(results, out, expect=expect), ""
    except WriteConflict:
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S")
        beside = out.with_name(f"{out.stem}.conflict-{stamp}-{os.getpid()}{out.suffix}")
        try:
            write_results(results, beside, expect=None)
        except (OSError, WriteConflict) as err:
            return None, f"error: {out} changed by another run, and {beside}: {err}"
        return beside, (
            f"error: {out} was written by another run meanwhile; kept it, wrote this run's "
            f"results to {beside}"
        )
    except OSError as err:
        return None, f"error: cannot write {out} ({err}); the previous file is unchanged"


def _save_partial(
    stop: EvaluationInterrupted | EvaluationFailed, out: Path, expect: Any, total: int
) -> int:
    """Write the finished episodes of a stopped run (if it finished any); the exit status."""
    interrupted = isinstance(stop, EvaluationInterrupted)
    if not interrupted:
        remote = getattr(stop.__cause__, "remote_traceback", "")
        if remote:
            print(f"the worker's traceback:\n{remote.rstrip()}", file=sys.stderr)
    what = "interrupted" if interrupted else f"error: {stop}"
    if stop.new == 0:
        print(f"{what}; no episode finished, {out} left as it was", file=sys.stderr)
    else:
        written, note = _write(stop.results, out, expect)
        if written is not None:
            n = len(stop.results["episodes"])
            print(
                f"{what}; wrote {written} ({n} of {total} episodes, partial): continue with "
                f"the same flags and --resume {written}",
                file=sys.stderr,
            )
        if note:
            print(note, file=sys.stderr)
    return EXIT_INTERRUPTED if interrupted else EXIT_NOT_WRITTEN


def _usage_error(parser: argparse.ArgumentParser, message: str) -> int:
    """argparse's ``usage`` and one ``error:`` line, returned as exit status 2."""
    parser.print_usage(sys.stderr)
    print(f"{parser.prog}: error: {message}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """The command line; returns the exit status (2: bad arguments, nothing run; 130: a
    Ctrl-C, the finished episodes written if the run had started)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:  # outside the episodes: loading the policy, plotting
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        cli.check_run_args(parser, args)
        settings = video.video_settings_from(args, parser)
    except SystemExit as exit_:  # argparse's error (2) or --help (0)
        return exit_.code if isinstance(exit_.code, int) else 2
    out = Path(args.out or args.resume or "results.json")
    try:
        cli.writable_file(str(out))  # --out given was checked by argparse; this is the default
    except argparse.ArgumentTypeError as err:
        return _usage_error(parser, f"argument --out: {err}")
    try:
        plan = _plan_from_args(args)
    except ValueError as err:
        return _usage_error(parser, str(err))
    problem = _check_plot_args(args, len(plan.tasks))
    if problem is not None:
        return _usage_error(parser, problem)
    expect = file_state(out)
    try:
        results = run_plan(
            plan,
            workers=args.workers,
            backend=args.backend,
            ray_address=args.ray_address,
            progress=not args.no_progress,
            robots=args.robots,
        )
    except (EvaluationInterrupted, EvaluationFailed) as stop:
        return _save_partial(stop, out, expect, len(plan.tasks))
    written, note = _write(results, out, expect)
    print_table(results)
    if written is None or note:
        print(note, file=sys.stderr)
        return EXIT_NOT_WRITTEN
    n, wall = len(results["episodes"]), results["config"]["wall_time"]
    print(f"wrote {written} ({n} episode(s), {wall:.1f} s)")
    if args.plot or args.video:
        from baselines import plot

        plot_dir = Path(args.plot_dir or written.with_name(written.stem + "_plots"))
        paths = plot.plot_results(
            load_results(written),
            args.plot_episode or 0,
            plot_dir,
            video=args.video,
            policy=plan.policy,
            plots=args.plot,
            video_settings=settings,
            progress=not args.no_progress,
            full=args.plot_full,
        )
        for path in paths:
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
