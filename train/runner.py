"""The steps of a training run that every learner (``train.ppo``, ``train.sac``,
``train.td3``) shares, so that they differ only in how the model is built.

:func:`start_run` makes the run folder and writes its first ``config.json``;
:func:`make_vec_envs` builds the training mixture and the validation env (disjoint layout
splits, VecNormalize if asked); :func:`learn_and_save` wires the periodic validation and the
best checkpoint (:class:`train.callbacks.ValidationCallback`), learns, saves the model in
both forms, writes the learning curve and marks the run finished (:mod:`train.run_folder`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from baselines.curves import starts_at_baseline
from baselines.suites import Suite
from train.callbacks import Checkpoint, ValidationCallback
from train.envs import load_suites, make_env
from train.run_folder import (
    BEST_DIR,
    EVAL_DIR,
    finish_config,
    run_config,
    save_checkpoint,
    save_model,
    write_config,
    write_learning_curve,
)


@dataclass(frozen=True)
class Run:
    """A started run: its resolved arguments, learner, folder, first config and layouts."""

    args: Any
    algo: str
    out: Path
    config: dict[str, Any]
    train_suites: list[Suite]
    eval_suites: list[Suite]
    started: float
    """``time.perf_counter()`` at the start (``wall_time_s``)."""


def start_run(args: Any, algo: str, argv: list[str] | None) -> Run:
    """Create the run folder (``--out``, default ``runs/<env>__<algo>__<seed>__<time>``)
    and write its ``config.json`` without ``finished``: an interrupted run is never taken as
    done. Torch gets one thread: the envs' worker processes need the other core.
    ``--lockstep 0`` is resolved here (:func:`train.vec_lockstep.per_process`), so the run's
    config records the grouping it ran with."""
    import torch

    from train.vec_lockstep import per_process

    started = time.perf_counter()
    args = replace(args, lockstep=per_process(args.n_envs, args.lockstep))
    torch.set_num_threads(1)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out = Path(args.out or f"runs/{args.env.split('/')[-1]}__{algo}__{args.seed}__{stamp}")
    out.mkdir(parents=True, exist_ok=True)
    train_suites = load_suites(args.suites, args.goal_x)
    eval_suites = load_suites(args.eval_suites, args.goal_x)
    config = run_config(args, train_suites, eval_suites, argv, algo)
    write_config(out, config)
    return Run(args, algo, out, config, train_suites, eval_suites, started)


def make_vec_envs(run: Run) -> tuple[Any, Any]:
    """(training vec env, validation vec env): ``n_envs`` training mixtures of the train
    split (more than one: ``lockstep`` per env process, stepped in lockstep,
    :class:`train.vec_lockstep.LockstepSubprocVecEnv`) and one validation env cycling
    through the validation split; both in VecNormalize when ``normalize`` (the validation
    one frozen, its statistics copied from training before each evaluation)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    args = run.args
    extra = args.extra_env_kwargs
    thunks = [
        make_env(args.env, extra, run.train_suites, "train", "random", r)
        for r in range(args.n_envs)
    ]
    venv: Any
    if args.n_envs > 1:
        from train.vec_lockstep import LockstepSubprocVecEnv

        venv = LockstepSubprocVecEnv(thunks, per_process=args.lockstep)
    else:
        venv = DummyVecEnv(thunks)
    eval_env: Any = DummyVecEnv([make_env(args.env, extra, run.eval_suites, "validation", "cycle")])
    if args.normalize:
        venv = VecNormalize(venv, gamma=args.gamma)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False, gamma=args.gamma)
    return venv, eval_env


def learn_and_save(
    model: Any,
    run: Run,
    venv: Any,
    eval_env: Any,
    *,
    rollout: int,
    callbacks: Sequence[Any] = (),
) -> Path:
    """Learn ``args.timesteps`` steps with the periodic validation (``rollout``: the steps
    the learner collects between two updates, over all envs, so that a validation due in the
    final one is skipped) and ``callbacks``; then save, write the learning curve and the
    finished ``config.json``, print a summary. Returns the run folder. The envs are closed."""
    from stable_baselines3.common.callbacks import CallbackList, ProgressBarCallback
    from stable_baselines3.common.logger import configure

    args, out = run.args, run.out
    model.set_logger(configure(str(out), ["csv", "tensorboard"]))

    def keep_best(checkpoint: Checkpoint) -> None:
        save_checkpoint(model, out / BEST_DIR, run.config, checkpoint)

    validation = ValidationCallback(
        eval_env,
        n_eval_episodes=args.eval_episodes,
        # the callback is called once per vec-env step, i.e. every n_envs steps
        eval_freq=max(args.eval_freq // args.n_envs, 1) if args.eval_freq else 0,
        total_timesteps=args.timesteps,
        rollout=rollout,
        log_dir=out / EVAL_DIR,
        on_new_best=keep_best,
    )
    every: list[Any] = [validation, *callbacks]
    if args.progress:
        every.append(ProgressBarCallback())
    try:
        model.learn(total_timesteps=args.timesteps, callback=CallbackList(every))
        save_model(model, out, args.env)
    finally:
        venv.close()
        eval_env.close()
    rows = write_learning_curve(
        out,
        starts_at_baseline=starts_at_baseline(str(run.config["env_id"]), args.zero_init_actor),
    )
    config = finish_config(
        run.config,
        wall_time_s=time.perf_counter() - run.started,
        timesteps_done=model.num_timesteps,
        best=validation.best,
    )
    write_config(out, config)  # last: marks the run as finished
    _print_summary(rows, validation.best, out, config["wall_time_s"])
    return out


def _print_summary(
    rows: list[dict[str, float]], best: Checkpoint | None, out: Path, wall_time_s: float
) -> None:
    """The first and last validation, the best checkpoint and where the run is."""
    if rows:
        first, last = rows[0], rows[-1]
        print(
            f"validation return {first['mean_return']:.2f} (t={first['timesteps']}) -> "
            f"{last['mean_return']:.2f} (t={last['timesteps']}); success "
            f"{first['success_rate']:.2f} -> {last['success_rate']:.2f}"
        )
    if best is not None:
        print(
            f"best validation checkpoint: t={best.timesteps}, success {best.success_rate:.2f}, "
            f"return {best.mean_return:.2f} -> {out / BEST_DIR}"
        )
    print(f"run saved to {out} ({wall_time_s:.0f} s)")
