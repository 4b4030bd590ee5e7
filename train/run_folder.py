"""What a training run leaves on disk, and how to tell a finished run from an interrupted one.

Run folder (``--out``):

======================== ===============================================================
config.json              ``args`` (resolved), ``env_id``, ``env_kwargs`` (the policy's own
                         kwargs: ``--env-kwargs``), ``normalize``, ``algo`` (``ppo``,
                         ``sac``, ``td3``: the ``train.<algo>`` module), the training and
                         validation suites, package ``versions``, ``source_digest``,
                         ``machine``, ``command``, ``created``; at the end ``wall_time_s``,
                         ``timesteps_done``, ``best_checkpoint`` and ``finished``; what
                         :func:`baselines.policies.load_sb3` reads
model.zip                the final model (SB3's format: a pickle)
vecnormalize.pkl         VecNormalize observation/reward statistics (unless ``--no-normalize``)
policy.json, policy.pt,  the same model and statistics in the form that loads without
vecnormalize.npz         unpickling (:mod:`baselines.model_io`); what evaluation reads
best/                    the checkpoint of the best validation (highest success rate, then
                         mean return; the first one wins a tie): the model files above
                         and ``config.json`` (the run's, plus ``checkpoint``), loadable
                         like the run folder
progress.csv             SB3's csv logger (rollout, train and ``eval/`` rows)
events.out.tfevents.*    TensorBoard logs of the same (``tensorboard --logdir runs``)
eval/evaluations.npz     every validation's raw returns, lengths and successes
learning_curve.csv       timesteps, validation return mean/std, success rate, episode length
learning_curve.png       validation success (95 % intervals, the baseline as a line when
                         t = 0 is the baseline) and return against timesteps
======================== ===============================================================

Every file is written atomically (:mod:`baselines.results_io`). ``config.json`` is written
at the start without ``finished`` and rewritten last with it, so a run that was interrupted,
or is still training, is recognisable: :func:`finished_reason` is what the leaderboard asks
before it reuses a run.
"""

from __future__ import annotations

import dataclasses
import io
import pickle
import shlex
import sys
from collections.abc import Mapping
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Final

import numpy as np

from baselines.curves import Curve, plot_run
from baselines.model_io import export_policy
from baselines.policies import RUN_CONFIG, VECNORMALIZE
from baselines.provenance import machine, source_digest, versions
from baselines.results_io import atomic_write_bytes, atomic_write_json, atomic_write_text
from baselines.suites import Suite
from train.callbacks import EVALUATIONS, Checkpoint
from train.config import Args

BEST_DIR: Final = "best"
"""Run subfolder of the checkpoint with the best validation (success rate, mean return)."""
MODEL: Final = "model.zip"
EVAL_DIR: Final = "eval"
LEARNING_CURVE: Final = "learning_curve"
CURVE_HEADER: Final = "timesteps,mean_return,std_return,success_rate,mean_ep_length"


def now() -> str:
    """The current UTC time as ISO 8601 to the second (``created`` and ``finished``)."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def command_line(argv: list[str] | None, algo: str = "ppo") -> str:
    """The shell command that reproduces the run (``python -m train.<algo> ...``)."""
    argv = sys.argv[1:] if argv is None else argv
    return shlex.join(["python", "-m", f"train.{algo}", *argv])


def run_config(
    args: Args | Any,
    train_suites: list[Suite],
    eval_suites: list[Suite],
    argv: list[str] | None,
    algo: str = "ppo",
) -> dict[str, Any]:
    """What ``config.json`` holds at the start of a run (no ``finished`` yet).

    ``args``: the resolved arguments (a dataclass of :mod:`train.config` or
    :mod:`train.offpolicy_config`); ``algo``: the learner's module name under ``train``,
    which :func:`baselines.policies.load_sb3` reads to know the model's class."""
    return {
        "args": dataclasses.asdict(args),
        "env_id": args.env,
        "env_kwargs": args.extra_env_kwargs,
        "normalize": args.normalize,
        "algo": algo,
        "train_suites": {s.name: s.to_dict() for s in train_suites},
        "eval_suites": {s.name: s.to_dict() for s in eval_suites},
        "versions": versions(),
        "source_digest": source_digest(),
        "machine": machine(),
        "command": command_line(argv, algo),
        "created": now(),
    }


def write_config(folder: Path, config: Mapping[str, Any]) -> Path:
    """``folder/config.json``, atomically."""
    return atomic_write_json(folder / RUN_CONFIG, config)


def finish_config(
    config: Mapping[str, Any],
    *,
    wall_time_s: float,
    timesteps_done: int,
    best: Checkpoint | None,
) -> dict[str, Any]:
    """The run's final ``config.json``: the start's plus how the run ended."""
    return {
        **config,
        "wall_time_s": round(wall_time_s, 1),
        "timesteps_done": int(timesteps_done),
        "best_checkpoint": None if best is None else best.to_dict(),
        "finished": now(),
    }


def finished_reason(config: Mapping[str, Any]) -> str | None:
    """Why a run's ``config.json`` does not describe a finished run; ``None`` if it does.

    Finished: a ``finished`` timestamp and ``timesteps_done`` at least the requested
    ``args.timesteps`` (a learner may overshoot to a whole rollout, never fall short).
    """
    if not isinstance(config.get("finished"), str):
        return "training did not finish (no 'finished' in its config.json)"
    done = config.get("timesteps_done")
    wanted = (config.get("args") or {}).get("timesteps")
    if isinstance(done, bool) or not isinstance(done, int):
        return f"training did not record its steps (timesteps_done={done!r})"
    if isinstance(wanted, int) and done < wanted:
        return f"training stopped at {done} of {wanted} steps"
    return None


def save_model(model: Any, folder: Path, env_id: str) -> None:
    """SB3's ``model.zip`` (and ``vecnormalize.pkl`` if the model trains with VecNormalize),
    then the safe form beside them (:func:`baselines.model_io.export_policy`: ``policy.json``,
    ``policy.pt``, ``vecnormalize.npz``), which is what loading reads without unpickling."""
    buf = io.BytesIO()
    model.save(buf)
    atomic_write_bytes(folder / MODEL, buf.getvalue())
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:  # VecNormalize.save() is this pickle, written in place
        atomic_write_bytes(folder / VECNORMALIZE, pickle.dumps(vec_normalize))
    export_policy(model, folder, vec_normalize, env_id=env_id)


def save_checkpoint(
    model: Any, folder: Path, config: Mapping[str, Any], checkpoint: Checkpoint
) -> None:
    """:func:`save_model` and ``config.json`` (the run's, plus ``checkpoint``) in ``folder``:
    a loadable run folder of its own. The config comes last: it names what is there."""
    folder.mkdir(parents=True, exist_ok=True)
    save_model(model, folder, str(config["env_id"]))
    write_config(folder, {**config, "checkpoint": checkpoint.to_dict()})


def write_learning_curve(out: Path, *, starts_at_baseline: bool = False) -> list[dict[str, float]]:
    """``learning_curve.csv`` (one row per evaluation) and ``learning_curve.png``
    (:func:`baselines.curves.plot_run`; ``starts_at_baseline``: the t = 0 evaluation is the
    scripted baseline, drawn as a line); the rows."""
    path = out / EVAL_DIR / EVALUATIONS
    if not path.exists():
        return []
    data = np.load(path)
    steps, results, lengths = data["timesteps"], data["results"], data["ep_lengths"]
    successes = data["successes"] if "successes" in data else np.full(results.shape, np.nan)
    rows = [
        {
            "timesteps": int(t),
            "mean_return": float(np.mean(r)),
            "std_return": float(np.std(r)),
            "success_rate": float(np.mean(s)),
            "mean_ep_length": float(np.mean(n)),
        }
        for t, r, s, n in zip(steps, results, successes, lengths, strict=True)
    ]
    lines = [CURVE_HEADER] + [
        f"{r['timesteps']},{r['mean_return']:.6g},{r['std_return']:.6g},"
        f"{r['success_rate']:.6g},{r['mean_ep_length']:.6g}"
        for r in rows
    ]
    atomic_write_text(out / f"{LEARNING_CURVE}.csv", "\n".join(lines) + "\n")
    if "successes" in data and rows:
        curve = Curve(
            label="validation success",
            timesteps=tuple(int(t) for t in steps),
            successes=tuple(int(np.sum(s)) for s in successes),
            episodes=int(successes.shape[1]),
            starts_at_baseline=starts_at_baseline,
        )
        plot_run(out, curve, [(r["mean_return"], r["std_return"]) for r in rows])
    return rows
