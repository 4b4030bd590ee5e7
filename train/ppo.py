"""Train PPO (Stable-Baselines3, CPU) on a frog_env id: ``python -m train.ppo``.

    python -m train.ppo --env frog_env/FrogCrossFoothold-v0 --timesteps 20000 --seed 0 \\
        --out runs/foothold_s0

Reads top to bottom: arguments (:mod:`train.config`) -> environments (:mod:`train.envs`) ->
model -> validation (:mod:`train.callbacks`) -> learn -> save (:mod:`train.run_folder`, which
also describes the run folder). Training sees only the suites' ``train`` layouts and picks
its best checkpoint on their ``validation`` layouts, so the leaderboard's ``test`` split
stays held out. Defaults per env id, their wall times and what the runs learnt:
``docs/training.md``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from train.callbacks import Checkpoint, CriticWarmup, ValidationCallback
from train.config import parse_args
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


def zero_mean_action(policy: Any) -> None:
    """Zero the weights and bias of the policy's mean-action layer (``action_net``).

    The untrained policy's deterministic action is then exactly 0 whatever the observation,
    so on the residual ids the t = 0 checkpoint is the paper's controller bit for bit and
    learning starts from the baseline (as residual policy learning does); exploration comes
    from the action noise alone (``log_std_init``).
    """
    import torch

    with torch.no_grad():
        policy.action_net.weight.zero_()
        policy.action_net.bias.zero_()


def main(argv: list[str] | None = None) -> Path:
    """Train; returns the run folder."""
    args = parse_args(argv)
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList, ProgressBarCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    started = time.perf_counter()
    torch.set_num_threads(1)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out = Path(args.out or f"runs/{args.env.split('/')[-1]}__ppo__{args.seed}__{stamp}")
    out.mkdir(parents=True, exist_ok=True)
    train_suites = load_suites(args.suites, args.goal_x)
    eval_suites = load_suites(args.eval_suites, args.goal_x)
    config = run_config(args, train_suites, eval_suites, argv)
    write_config(out, config)  # no "finished" yet: an interrupted run is never taken as done

    # Environments: the training mixture and the validation env, from disjoint layout splits.
    extra = args.extra_env_kwargs
    thunks = [
        make_env(args.env, extra, train_suites, "train", "random", r) for r in range(args.n_envs)
    ]
    venv: Any = SubprocVecEnv(thunks) if args.n_envs > 1 else DummyVecEnv(thunks)
    eval_env: Any = DummyVecEnv([make_env(args.env, extra, eval_suites, "validation", "cycle")])
    if args.normalize:
        venv = VecNormalize(venv, gamma=args.gamma)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False, gamma=args.gamma)

    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=args.n_steps,  # type: ignore[arg-type]
        batch_size=args.batch_size,  # type: ignore[arg-type]
        n_epochs=args.n_epochs,
        learning_rate=args.learning_rate,  # type: ignore[arg-type]
        gamma=args.gamma,
        gae_lambda=args.gae_lambda,
        clip_range=args.clip_range,
        target_kl=args.target_kl or None,
        ent_coef=args.ent_coef,
        policy_kwargs={"log_std_init": args.log_std_init, "net_arch": list(args.net_arch)},
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    if args.zero_init_actor:
        zero_mean_action(model.policy)
    model.set_logger(configure(str(out), ["csv", "tensorboard"]))

    def keep_best(checkpoint: Checkpoint) -> None:
        save_checkpoint(model, out / BEST_DIR, config, checkpoint)

    validation = ValidationCallback(
        eval_env,
        n_eval_episodes=args.eval_episodes,  # type: ignore[arg-type]
        # the callback is called once per vec-env step, i.e. every n_envs steps
        eval_freq=max(args.eval_freq // args.n_envs, 1) if args.eval_freq else 0,  # type: ignore[operator]
        total_timesteps=args.timesteps,  # type: ignore[arg-type]
        rollout=args.rollout,
        log_dir=out / EVAL_DIR,
        on_new_best=keep_best,
    )
    callbacks: list[Any] = [validation]
    if args.critic_warmup:
        callbacks.append(CriticWarmup(args.critic_warmup))
    if args.progress:
        callbacks.append(ProgressBarCallback())
    try:
        model.learn(total_timesteps=args.timesteps, callback=CallbackList(callbacks))  # type: ignore[arg-type]
        save_model(model, out, args.env)
    finally:
        venv.close()
        eval_env.close()
    rows = write_learning_curve(out)
    config = finish_config(
        config,
        wall_time_s=time.perf_counter() - started,
        timesteps_done=model.num_timesteps,
        best=validation.best,
    )
    write_config(out, config)  # last: marks the run as finished
    if rows:
        first, last = rows[0], rows[-1]
        print(
            f"validation return {first['mean_return']:.2f} (t={first['timesteps']}) -> "
            f"{last['mean_return']:.2f} (t={last['timesteps']}); success "
            f"{first['success_rate']:.2f} -> {last['success_rate']:.2f}"
        )
    if validation.best is not None:
        b = validation.best
        print(
            f"best validation checkpoint: t={b.timesteps}, success {b.success_rate:.2f}, "
            f"return {b.mean_return:.2f} -> {out / BEST_DIR}"
        )
    print(f"run saved to {out} ({config['wall_time_s']:.0f} s)")
    return out


if __name__ == "__main__":
    main()
