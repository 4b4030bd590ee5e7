"""Train PPO (Stable-Baselines3, CPU) on a frog_env id: ``python -m train.ppo``.

    python -m train.ppo --env frog_env/FrogCrossFoothold-v0 --timesteps 20000 --seed 0 \\
        --out runs/foothold_s0

Reads top to bottom: arguments (:mod:`train.config`) -> run folder and environments
(:mod:`train.runner`, :mod:`train.envs`) -> model -> validation, learning and saving
(:func:`train.runner.learn_and_save`, :mod:`train.callbacks`, :mod:`train.run_folder`, which
also describes the run folder); the off-policy learners share all but the model
(:mod:`train.offpolicy`). Training sees only the suites' ``train`` layouts and picks
its best checkpoint on their ``validation`` layouts, so the leaderboard's ``test`` split
stays held out. Defaults per env id, their wall times and what the runs learnt:
``docs/training.md``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from train.callbacks import CriticWarmup
from train.config import parse_args
from train.runner import learn_and_save, make_vec_envs, start_run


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
    from stable_baselines3 import PPO

    run = start_run(args, "ppo", argv)
    # Environments: the training mixture and the validation env, from disjoint layout splits.
    venv, eval_env = make_vec_envs(run)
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
    callbacks = [CriticWarmup(args.critic_warmup)] if args.critic_warmup else []
    return learn_and_save(model, run, venv, eval_env, rollout=args.rollout, callbacks=callbacks)


if __name__ == "__main__":
    main()
