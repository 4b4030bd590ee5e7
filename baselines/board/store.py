"""The board's episode store: every finished episode kept on disk, so a board resumes.

A board of every suite takes hours; an interrupted one should lose only the episodes in
flight. Each (entry, training seed, suite, split) has one small JSON file below
``<runs-dir>/episodes/``::

    <runs-dir>/episodes/<entry>/<label>/<suite>-<split>-<key digest, 16 hex>.json
    {"format", "key": {...}, "policy": {...}, "episodes": [episode, ...]}

``key`` is what the episodes depend on: entry, label (``seed<S>`` or ``policy``), suite
(its full recipe, the board's ``--max-time`` applied), split, the code digest
(:func:`code_digest`: :func:`baselines.provenance.source_digest` plus the policy and rollout
code) and the model digest (:func:`model_digest`: the model's own files). Other code or
another model is another file, so old episodes are never mixed with new ones. An episode is
stored under its index; the file is rewritten atomically (:mod:`baselines.results_io`) after
each chunk of episodes, and on a Ctrl-C with the chunk's finished episodes, so a rerun of the
same command evaluates only the missing indices. A suite the policy's env refuses (a
believed leg length in an env without a controller) is not run: the results name it in
``config.not_applicable`` and the board shows it as n/a.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, Final

from baselines import metrics
from baselines.evaluate import EvaluationFailed, EvaluationInterrupted, evaluate
from baselines.model_io import (
    POLICY_JSON,
    POLICY_WEIGHTS,
    SB3_MODEL,
    SB3_VECNORMALIZE,
    VECNORMALIZE_NPZ,
)
from baselines.policies import BUILTIN, Policy, load_policy
from baselines.provenance import ROOT, code_source, source_digest, versions
from baselines.results_io import atomic_write_json, jsonable
from baselines.rollout import make_env
from baselines.suites import Suite, get_suite

FORMAT: Final = "frog_env-episodes/1"
STORE_DIR: Final = "episodes"
"""Folder of the store below ``<runs-dir>``."""
EVAL_SOURCES: Final = ("baselines/policies.py", "baselines/rollout.py", "baselines/model_io.py")
"""Code outside :data:`baselines.provenance.SOURCE_GLOBS` that an episode depends on (the
builtin policies, the episode loop, the safe model loader)."""
CHUNK_EPISODES: Final = 25
"""Indices per suite and evaluation call (each call starts a worker pool, seconds): the
store is written after each call, so a killed board (SIGKILL, power) loses at most one
chunk; a Ctrl-C loses only the episodes in flight."""

Evaluate = Callable[..., dict[str, Any]]


class StoreError(ValueError):
    """A store file that is not one of this board's (the message names it)."""


def _sha256(*parts: bytes) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(hashlib.sha256(part).digest())
    return h.hexdigest()


def code_digest() -> str:
    """:func:`~baselines.provenance.source_digest` and :data:`EVAL_SOURCES`, in one hash."""
    parts = [source_digest().encode()]
    for rel in EVAL_SOURCES:
        path = ROOT / rel
        parts += [rel.encode(), path.read_bytes() if path.is_file() else b""]
    return _sha256(*parts)


def model_digest(spec: str) -> str:
    """What identifies the policy of ``spec`` beyond the code: a builtin's name; a trained
    model's own files (the safe form, or SB3's pickles when only they exist); a
    ``module:Class``'s module file."""
    if spec in BUILTIN:
        return f"builtin:{spec}"
    path = Path(spec)
    if spec.endswith(".zip") or path.is_file() or path.is_dir():
        folder = path if path.is_dir() else path.parent
        names = (POLICY_JSON, POLICY_WEIGHTS, VECNORMALIZE_NPZ, "config.json")
        if not (folder / POLICY_JSON).is_file():
            names = (SB3_MODEL, SB3_VECNORMALIZE, "config.json")
        parts = [b"model"]
        for name in names:
            f = folder / name
            parts += [name.encode(), f.read_bytes() if f.is_file() else b""]
        if (folder / "config.json").is_file():  # only what loading reads: not its timings
            cfg = json.loads((folder / "config.json").read_text("utf-8"))
            keep = {k: cfg.get(k) for k in ("env_id", "env_kwargs", "normalize")}
            parts[-1] = json.dumps(keep, sort_keys=True).encode()
        return _sha256(*parts)
    module = spec.partition(":")[0]
    found = importlib.util.find_spec(module)
    origin = Path(found.origin) if found is not None and found.origin else None
    source = origin.read_bytes() if origin is not None and origin.is_file() else b""
    return _sha256(b"class", spec.encode(), source)


def suite_for(name: str, max_time: float | None) -> Suite:
    """The named suite with the board's episode time limit applied (as evaluate does)."""
    suite = get_suite(name)
    return suite if max_time is None else replace(suite, max_time=float(max_time))


class EpisodeStore:
    """The store of one board's runs folder (see the module doc)."""

    def __init__(self, runs_dir: Path, code: str | None = None) -> None:
        self.root = Path(runs_dir) / STORE_DIR
        self.code = code_digest() if code is None else code

    def key(self, entry: str, label: str, spec: str, suite: Suite, split: str) -> dict[str, Any]:
        """What the episodes of (entry, label, suite, split) depend on."""
        return {
            "entry": entry,
            "label": label,
            "suite": jsonable(suite.to_dict()),
            "split": split,
            "code_digest": self.code,
            "model_digest": model_digest(spec),
        }

    def path(self, key: Mapping[str, Any]) -> Path:
        digest = _sha256(json.dumps(key, sort_keys=True).encode())[:16]
        suite = key["suite"]["name"]
        return self.root / key["entry"] / key["label"] / f"{suite}-{key['split']}-{digest}.json"

    def load(self, key: Mapping[str, Any]) -> tuple[dict[int, dict[str, Any]], Any]:
        """The stored episodes of ``key`` by index, and the policy record (None if none)."""
        path = self.path(key)
        if not path.is_file():
            return {}, None
        try:
            data = json.loads(path.read_text("utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            raise StoreError(f"{path}: unreadable episode store file ({err})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise StoreError(f"{path}: not an episode store file (format {FORMAT!r})")
        if data.get("key") != jsonable(key):
            raise StoreError(f"{path}: holds the episodes of another key; delete it")
        episodes: dict[int, dict[str, Any]] = {}
        for ep in data.get("episodes", []):
            index = ep.get("index") if isinstance(ep, dict) else None
            if isinstance(index, bool) or not isinstance(index, int) or index in episodes:
                raise StoreError(f"{path}: episode index {index!r} is not a new int")
            if ep.get("suite") != key["suite"]["name"] or ep.get("split") != key["split"]:
                raise StoreError(f"{path}: episode {index} is of another suite or split")
            episodes[index] = ep
        return episodes, data.get("policy")

    def save(
        self, key: Mapping[str, Any], episodes: Mapping[int, dict[str, Any]], policy: Any
    ) -> Path:
        """Write every episode of ``key`` (sorted by index), atomically."""
        data = {
            "format": FORMAT,
            "key": jsonable(key),
            "policy": jsonable(policy),
            "episodes": [episodes[i] for i in sorted(episodes)],
        }
        return atomic_write_json(self.path(key), data)


_REFUSALS: dict[str, str | None] = {}


def not_applicable(policy: Policy, suite: Suite) -> str | None:
    """Why ``policy``'s env refuses ``suite`` (e.g. a believed leg length, a perturbation of
    the controller's kinematics, in an env without a controller), or None if it runs it.
    Asked of the env itself (built once per env id, env kwargs and suite)."""
    memo = json.dumps(jsonable([policy.env_id, policy.env_kwargs, suite.to_dict()]), sort_keys=True)
    if memo not in _REFUSALS:
        try:
            make_env(policy, suite).close()
            _REFUSALS[memo] = None
        except ValueError as err:
            _REFUSALS[memo] = str(err)
    return _REFUSALS[memo]


def _runs_of(indices: Sequence[int], size: int) -> list[tuple[int, int]]:
    """(first index, count) runs of consecutive ``indices``, none crossing a multiple of
    ``size`` (so the suites missing the same window share one evaluation call)."""
    chunks: list[tuple[int, int]] = []
    for i in sorted(indices):
        if chunks and sum(chunks[-1]) == i and i % size != 0:
            chunks[-1] = (chunks[-1][0], chunks[-1][1] + 1)
        else:
            chunks.append((i, 1))
    return chunks


def chunk_calls(
    missing: Mapping[str, Sequence[int]], size: int
) -> list[tuple[int, int, list[str]]]:
    """The evaluation calls of the ``missing`` indices of each suite: (first index, count,
    suites), every suite of a call missing the same window of at most ``size`` indices."""
    calls: dict[tuple[int, int], list[str]] = {}
    for suite, indices in missing.items():
        for run in _runs_of(indices, size):
            calls.setdefault(run, []).append(suite)
    return [(first, count, suites) for (first, count), suites in sorted(calls.items())]


def evaluate_stored(
    store: EpisodeStore,
    entry: str,
    label: str,
    spec: str,
    suite_episodes: Mapping[str, int],
    *,
    max_time: float | None,
    workers: int,
    backend: str,
    ray_address: str | None,
    progress: bool,
    trust_pickle: bool,
    split: str = "test",
    run: Evaluate | None = None,
    robots: int = 1,
) -> dict[str, Any]:
    """One policy's results on test episodes ``0..n-1`` of every suite, evaluating only the
    episodes the store lacks, in chunks (:func:`chunk_calls`: one worker pool per window
    of :data:`CHUNK_EPISODES` indices, for every suite missing it), each chunk's stored as
    it finishes.

    A Ctrl-C (:class:`~baselines.evaluate.EvaluationInterrupted`) or a failed episode
    stores the chunk's finished episodes, then goes on up. The results dict has the shape
    of :func:`baselines.evaluate.evaluate`'s, built from the store. ``run``: the evaluation
    (default :func:`baselines.evaluate.evaluate`).
    """
    run = evaluate if run is None else run
    skipped: dict[str, str] = {}
    loaded = load_policy(spec, entry, trust_pickle=trust_pickle)
    keys: dict[str, dict[str, Any]] = {}
    done: dict[str, dict[int, dict[str, Any]]] = {}
    for name in suite_episodes:
        suite = suite_for(name, max_time)
        reason = not_applicable(loaded, suite)
        if reason is not None:
            skipped[name] = reason
            continue
        keys[name] = store.key(entry, label, spec, suite, split)
        done[name] = store.load(keys[name])[0]
    missing = {
        name: [i for i in range(suite_episodes[name]) if i not in done[name]] for name in keys
    }

    def keep(results: Mapping[str, Any]) -> None:
        for name in {e["suite"] for e in results["episodes"]}:
            new = {int(e["index"]): e for e in results["episodes"] if e["suite"] == name}
            done[name].update(new)
            store.save(keys[name], done[name], results["policy"])

    for first, count, suites in chunk_calls(missing, CHUNK_EPISODES):
        try:
            res = run(
                spec,
                suites,
                count,
                seed=first,
                split=split,
                workers=workers,
                backend=backend,
                ray_address=ray_address,
                name=entry,
                progress=progress,
                max_time=max_time,
                trust_pickle=trust_pickle,
                robots=robots,
            )
        except (EvaluationInterrupted, EvaluationFailed) as stop:
            keep(stop.results)
            raise
        keep(res)
    per_suite: dict[str, dict[int, dict[str, Any]]] = {name: {} for name in skipped}
    policy: Any = None
    for name, key in keys.items():
        stored, policy = store.load(key)  # as a rerun reads them: NaN as null
        per_suite[name] = {i: stored[i] for i in range(suite_episodes[name])}
    if policy is None:  # no suite applies
        policy = {"name": entry, "spec": spec, "env_id": loaded.env_id}
        policy["env_kwargs"] = jsonable(loaded.env_kwargs)
    return _results(store, policy, per_suite, suite_episodes, max_time, split, skipped)


def _results(
    store: EpisodeStore,
    policy: Any,
    per_suite: Mapping[str, Mapping[int, dict[str, Any]]],
    suite_episodes: Mapping[str, int],
    max_time: float | None,
    split: str,
    skipped: Mapping[str, str],
) -> dict[str, Any]:
    """A results dict (as :func:`baselines.evaluate.evaluate` returns) of stored episodes;
    ``config.not_applicable``: ``{suite: why}`` of the suites the policy's env refuses."""
    episodes = [jsonable(ep) for s in suite_episodes for _, ep in sorted(per_suite[s].items())]
    return {
        "policy": policy,
        "config": {
            "suites": {s: suite_for(s, max_time).to_dict() for s in suite_episodes},
            "episodes": dict(suite_episodes),
            "seed": 0,
            "split": split,
            "indices": {s: sorted(per_suite[s]) for s in suite_episodes},
            "not_applicable": dict(skipped),
            "partial": False,
            "missing": {},
            "code_digest": store.code,
            "store": str(store.root),
            "ci_method": metrics.CI_METHOD,
            "versions": versions(),
            "source": code_source(),
        },
        "episodes": episodes,
        "summary": {
            s: metrics.summarize([e for e in episodes if e["suite"] == s]) for s in suite_episodes
        },
    }
