"""Golden trajectories: the controller and physics stay bit-identical through refactors.

Issue 24 batches the scripted controller and splits it into stage objects; every published
figure stays valid only if no trajectory changes. ``tests/golden/trajectories.json`` holds,
for each case below, SHA-256 digests recorded at commit 94ea2e3 (before the refactors) of

* ``qpos``: the float64 bytes of ``data.qpos`` after the reset and after every env step;
* ``footholds``: the controller's ``footholds`` records (leg, planned x, actual x);
* ``gaits``: the controller's ``periods`` (gait and reason of each period);

plus the step count, the final trunk x and simulated time, and running ``qpos`` digests at
checkpoints, which say in which env steps the trajectory first left the recorded one. Only
the physical trajectory is hashed, not rewards or info (new info keys, env kwargs or
counted-only rules such as a slide violation must not break it).

``tests/golden/extended.json`` (recorded at commit 1bc4a55, before the controller split of
issue 24 part 2) covers what that file does not: the scripted baseline under each robustness
suite's perturbations, non-zero residual actions on both residual ids, and the blind planner
mode (plus pushed test episode 1: episode 0 falls within 4 s), each cut at
``EXTENDED_MAX_TIME`` simulated seconds.

Re-record only from the pre-refactor code (the recorder imports ``frog_env`` and
``baselines`` from ``--root``, default the working directory)::

    cd /tmp/base_wt && /work/main/.venv/bin/python /work/main/tests/test_golden.py \\
        --out /work/main/tests/golden/trajectories.json
    cd /tmp/base_wt && /work/main/.venv/bin/python /work/main/tests/test_golden.py \\
        --set extended --out /work/main/tests/golden/extended.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import struct
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal

import numpy as np
import pytest

GOLDEN_DIR: Final = Path(__file__).resolve().parent / "golden"
GOLDEN_FILE: Final = GOLDEN_DIR / "trajectories.json"
EXTENDED_FILE: Final = GOLDEN_DIR / "extended.json"
MAX_SIM_TIME: Final = 40.0
"""Simulated seconds after which a golden episode is cut (keeps the whole file under a
minute on one core)."""
EXTENDED_MAX_TIME: Final = 30.0
"""The cut of the extended cases (``EXTENDED_FILE``): about as long again for nine more."""
ACTION_SEED: Final = 24
"""Seed of the fixed action sequence of the ``FrogCross-v0`` case (issue 24)."""
ACTION_SCALE: Final = 0.3
"""Uniform actions in [-ACTION_SCALE, ACTION_SCALE]^8: the robot moves its joints without
falling at once."""
DIGEST_CHARS: Final = 16
"""Hex characters kept of each qpos checkpoint digest."""
SUITE_NAMES: Final = ("flat", "sparse", "dense", "ditch", "noisy", "impassable", "fig6")
"""The suites of ``baselines.suites`` when the golden file was recorded."""
FOOTHOLD_ID: Final = "frog_env/FrogCrossFoothold-v0"
AMPLITUDE_ID: Final = "frog_env/FrogCrossAmplitude-v0"
CROSS_ID: Final = "frog_env/FrogCross-v0"
FIXED_KEYS: Final = ("terrain", "perception", "terminate_on_violation")
"""Env settings a suite fixes over a policy's (``baselines.rollout.SUITE_FIXED_KEYS``)."""


@dataclass(frozen=True)
class Case:
    """One golden episode: an env id on test layout ``index`` of a suite, with its actions."""

    name: str
    env_id: str
    suite: str
    index: int
    actions: Literal["scripted", "zero", "seeded"]
    """``scripted``: ``baselines.policies.ScriptedPolicy``; ``zero``: zero actions of the
    env's shape; ``seeded``: uniform actions from ``ACTION_SEED``."""
    checkpoint_every: int
    """Env steps between qpos checkpoint digests."""
    env_kwargs: tuple[tuple[str, Any], ...] = ()
    """Env kwargs of the case over the suite's (e.g. ``planner_mode``)."""


CASES: Final[tuple[Case, ...]] = (
    *(Case(f"scripted-{s}", FOOTHOLD_ID, s, 0, "scripted", 1) for s in SUITE_NAMES),
    Case("amplitude-zero-dense", AMPLITUDE_ID, "dense", 0, "zero", 50),
    Case("cross-seeded-dense", CROSS_ID, "dense", 0, "seeded", 50),
)
"""The cases of ``GOLDEN_FILE``."""
ROBUST_NAMES: Final = ("payload", "slippery", "weak", "pushed", "miscalibrated", "robust")
"""``baselines.suites.ROBUST_SUITES`` when the extended file was recorded."""
EXTENDED_CASES: Final[tuple[Case, ...]] = (
    *(Case(f"scripted-{s}", FOOTHOLD_ID, s, 0, "scripted", 1) for s in ROBUST_NAMES),
    Case("scripted-pushed-1", FOOTHOLD_ID, "pushed", 1, "scripted", 1),
    Case("foothold-seeded-dense", FOOTHOLD_ID, "dense", 0, "seeded", 1),
    Case("amplitude-seeded-dense", AMPLITUDE_ID, "dense", 0, "seeded", 50),
    Case("blind-dense", FOOTHOLD_ID, "dense", 0, "zero", 1, (("planner_mode", "blind"),)),
)
"""The cases of ``EXTENDED_FILE``: perturbed runs, non-zero residuals, the blind mode."""
CASE_SETS: Final = {
    "trajectories": (GOLDEN_FILE, CASES, MAX_SIM_TIME),
    "extended": (EXTENDED_FILE, EXTENDED_CASES, EXTENDED_MAX_TIME),
}
"""Recorder ``--set`` name -> (golden file, its cases, default cut in simulated s)."""


class _Digests:
    """Running SHA-256 of the qpos stream with checkpoint digests."""

    def __init__(self, every: int) -> None:
        self.every, self.steps = every, 0
        self.hash = hashlib.sha256()
        self.checkpoints: list[str] = []

    def add(self, qpos: np.ndarray) -> None:
        self.hash.update(np.ascontiguousarray(qpos, dtype="<f8").tobytes())

    def step(self, qpos: np.ndarray) -> None:
        self.add(qpos)
        self.steps += 1
        if self.steps % self.every == 0:
            self.checkpoints.append(self.hash.hexdigest()[:DIGEST_CHARS])


def _footholds_digest(records: Sequence[Any]) -> str:
    h = hashlib.sha256()
    for r in records:
        h.update(struct.pack("<qdd", int(r.leg), float(r.planned_x), float(r.actual_x)))
    return h.hexdigest()


def _gaits_digest(periods: Sequence[Any]) -> str:
    h = hashlib.sha256()
    for p in periods:
        h.update(f"{p.gait}\t{p.reason}\n".encode())
    return h.hexdigest()


def run_case(case: Case, max_time: float = MAX_SIM_TIME) -> dict[str, Any]:
    """The digests of one case with the ``frog_env`` and ``baselines`` importable now."""
    import gymnasium as gym

    import frog_env  # noqa: F401  (registers the ids)
    from baselines.policies import ScriptedPolicy
    from baselines.suites import get_suite

    suite = get_suite(case.suite)
    policy = ScriptedPolicy()
    own = {k: v for k, v in policy.env_kwargs.items() if k not in FIXED_KEYS}
    if case.actions == "scripted" and policy.env_id != case.env_id:
        raise ValueError(f"case {case.name}: ScriptedPolicy runs {policy.env_id}")
    env = gym.make(case.env_id, **{**suite.env_kwargs, **own, **dict(case.env_kwargs)})
    seed = suite.episode_seed(case.index)
    rng = np.random.default_rng(ACTION_SEED)
    shape = env.action_space.shape
    try:
        obs, _ = env.reset(seed=seed, options={"layout": suite.layout(case.index)})
        policy.reset(seed)
        data = env.unwrapped.data
        qpos = _Digests(case.checkpoint_every)
        qpos.add(data.qpos)
        limit = min(max_time, suite.max_time)
        while True:
            if case.actions == "scripted":
                action = policy.act(obs)
            elif case.actions == "zero":
                action = np.zeros(shape, dtype=np.float32)
            else:
                action = rng.uniform(-ACTION_SCALE, ACTION_SCALE, size=shape).astype(np.float32)
            obs, _, terminated, truncated, _ = env.step(action)
            qpos.step(data.qpos)
            if terminated or truncated or float(data.time) >= limit:
                break
        ctl = getattr(env.unwrapped, "controller", None)
        out: dict[str, Any] = {
            "env_id": case.env_id,
            "suite": case.suite,
            "index": case.index,
            "seed": seed,
            "actions": case.actions,
            "max_time": limit,
            "steps": qpos.steps,
            "final_x": float(data.qpos[0]),
            "final_time": float(data.time),
            "qpos": qpos.hash.hexdigest(),
            "qpos_checkpoint_every": case.checkpoint_every,
            "qpos_checkpoints": qpos.checkpoints,
        }
        if ctl is not None:
            out |= {
                "footholds": _footholds_digest(ctl.footholds),
                "n_footholds": len(ctl.footholds),
                "gaits": _gaits_digest(ctl.periods),
                "n_periods": len(ctl.periods),
                "gait_sequence": "".join(p.gait[0] for p in ctl.periods),
            }
        return out
    finally:
        env.close()


def differences(name: str, golden: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """One line per stream or figure of ``now`` that differs from ``golden``."""
    lines = []
    old_cp, new_cp = golden["qpos_checkpoints"], now["qpos_checkpoints"]
    if golden["qpos"] != now["qpos"]:
        every = golden["qpos_checkpoint_every"]
        first = next(
            (k for k, (a, b) in enumerate(zip(old_cp, new_cp, strict=False)) if a != b),
            min(len(old_cp), len(new_cp)),
        )
        lo, hi = first * every + 1, (first + 1) * every
        where = f"env step {hi}" if every == 1 else f"env steps {lo}-{hi}"
        lines.append(f"{name}: qpos stream differs, first in {where} (counted from the reset)")
    for key in ("footholds", "gaits"):
        if golden.get(key) != now.get(key):
            lines.append(f"{name}: {key} stream differs")
    for key in ("steps", "final_x", "final_time", "n_footholds", "n_periods", "gait_sequence"):
        if golden.get(key) != now.get(key):
            lines.append(f"{name}: {key} {golden.get(key)!r} -> {now.get(key)!r}")
    return lines


def _load_golden(path: Path = GOLDEN_FILE) -> dict[str, Any]:
    return json.loads(path.read_text(encoding="utf-8"))


@pytest.mark.parametrize("set_name", sorted(CASE_SETS))
def test_golden_covers_every_suite(set_name: str) -> None:
    """The files hold the scripted baseline on every suite plus the two other ids, and each
    robustness suite, non-zero residuals and the blind mode."""
    path, set_cases, _ = CASE_SETS[set_name]
    cases = _load_golden(path)["cases"]
    assert sorted(cases) == sorted(c.name for c in set_cases)
    for case in set_cases:
        assert cases[case.name]["env_id"] == case.env_id
        assert cases[case.name]["suite"] == case.suite


def test_extended_cases_cover_the_robust_suites() -> None:
    """Every robustness suite of ``baselines.suites`` has its extended case."""
    from baselines.suites import ROBUST_SUITES

    assert tuple(s.name for s in ROBUST_SUITES) == ROBUST_NAMES


def test_differences_name_the_stream_and_step() -> None:
    """A changed stream is reported by name, the qpos one with its first differing step."""
    golden = {
        "qpos": "a",
        "qpos_checkpoint_every": 1,
        "qpos_checkpoints": ["c0", "c1", "c2"],
        "footholds": "f",
        "gaits": "g",
        "steps": 3,
    }
    now = {**golden, "qpos": "b", "qpos_checkpoints": ["c0", "x1", "x2"], "gaits": "h"}
    assert differences("k", golden, now) == [
        "k: qpos stream differs, first in env step 2 (counted from the reset)",
        "k: gaits stream differs",
    ]
    coarse = {**golden, "qpos_checkpoint_every": 50}
    line = differences("k", coarse, {**coarse, "qpos": "b", "qpos_checkpoints": ["c0", "c1"]})
    assert line == ["k: qpos stream differs, first in env steps 101-150 (counted from the reset)"]
    assert differences("k", golden, dict(golden)) == []


ALL_CASES: Final = tuple((path, c) for path, cases, _ in CASE_SETS.values() for c in cases)


@pytest.mark.slow  # about 3 s of CPU per case, 25 s for all (kept in the default run)
@pytest.mark.parametrize(("path", "case"), ALL_CASES, ids=[c.name for _, c in ALL_CASES])
def test_trajectory_matches_golden(path: Path, case: Case) -> None:
    golden = _load_golden(path)
    recorded = golden["cases"][case.name]
    now = run_case(case, golden["max_time"])
    diff = differences(case.name, recorded, now)
    if diff and golden["versions"] != _versions():
        diff.append(f"(versions differ: recorded {golden['versions']}, now {_versions()})")
    assert not diff, f"trajectory changed since {golden['commit'][:7]}:\n" + "\n".join(diff)


# --------------------------------------------------------------------------- recorder


def _versions() -> dict[str, str]:
    """Versions whose change alone may change the bits (MuJoCo's solver, numpy's maths)."""
    import gymnasium
    import mujoco

    return {
        "python": sys.version.split()[0],
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "gymnasium": gymnasium.__version__,
    }


def _commit(root: Path) -> str:
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True
        )
    except OSError:
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 else "unknown"


def _dirty(root: Path) -> bool:
    out = subprocess.run(
        ["git", "-C", str(root), "status", "--porcelain", "--", "frog_env", "baselines"],
        capture_output=True,
        text=True,
    )
    return out.returncode != 0 or bool(out.stdout.strip())


def main(argv: Sequence[str] | None = None) -> int:
    """Record the golden file from the code under ``--root`` (default: the working dir)."""
    parser = argparse.ArgumentParser(
        prog="tests/test_golden.py", description="record golden trajectory digests"
    )
    parser.add_argument("--out", required=True, help="golden JSON file to write")
    parser.add_argument(
        "--set", default="trajectories", choices=sorted(CASE_SETS), help="cases to record"
    )
    parser.add_argument("--root", default=".", help="checkout whose frog_env is recorded")
    parser.add_argument("--max-time", type=float, help="simulated s (default: the set's, 40 or 30)")
    args = parser.parse_args(argv)
    if args.max_time is None:
        args.max_time = CASE_SETS[args.set][2]
    root = Path(args.root).resolve()
    if not (root / "frog_env" / "__init__.py").is_file():
        parser.error(f"--root: {str(root)!r} holds no frog_env package")
    if not (math.isfinite(args.max_time) and args.max_time > 0):
        parser.error(f"--max-time must be a finite number > 0, got {args.max_time!r}")
    sys.path.insert(0, str(root))
    import frog_env

    where = Path(frog_env.__file__).resolve()
    print(f"frog_env from {where}")
    if not where.is_relative_to(root):
        parser.error(f"--root: frog_env imports from {where}, not from {root}")
    cases = {}
    for case in CASE_SETS[args.set][1]:
        cases[case.name] = run_case(case, args.max_time)
        r = cases[case.name]
        print(f"{case.name:24s} {r['steps']:5d} steps  x {r['final_x']:.3f}  t {r['final_time']}")
    golden = {
        "commit": _commit(root),
        "dirty": _dirty(root),
        "frog_env_file": str(where),
        "max_time": args.max_time,
        "versions": _versions(),
        "cases": cases,
    }
    text = json.dumps(golden, indent=1, sort_keys=True) + "\n"
    out = Path(args.out)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
