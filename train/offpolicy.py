"""Train SAC or TD3 (Stable-Baselines3, CPU) on a frog_env id: ``python -m train.sac`` and
``python -m train.td3``.

    python -m train.sac --env frog_env/FrogCrossFoothold-v0 --seed 0 --out runs/sac_s0
    python -m train.td3 --env frog_env/FrogCrossFoothold-v0 --seed 0 --out runs/td3_s0

Everything but the model is ``train.ppo``'s (:mod:`train.runner`): the training mixture of
the suites' ``train`` layouts, the validation on their ``validation`` layouts and the best
checkpoint, the run folder (:mod:`train.run_folder`, ``config.json`` with ``algo``), the
learning curve, and the model saved in SB3's and the safe form (:mod:`baselines.model_io`).

Both learners start from the baseline: with ``--zero-init-actor`` (the default) the
actor's output layer is zero, so the untrained deterministic action is exactly 0 (SAC:
``actor.mu`` = 0, tanh(0) = 0, rescaled to 0 on the symmetric Box; TD3: the last linear
layer of ``actor.mu``, copied into ``actor_target``): on the residual ids the t = 0
checkpoint is the paper's controller bit for bit. Exploration is at the scale of useful
corrections (SAC: ``--log-std-init``, held by ``--target-entropy``; TD3:
``--action-noise-std``), also during the ``--learning-starts`` warm-up, which acts with the
policy rather than SB3's uniform draws over the whole action space (on the foothold id:
+-0.10 m per leg, a random policy). Arguments: :mod:`train.offpolicy_config`; defaults and
their timing: ``docs/training.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any, Final

import numpy as np
import torch
from stable_baselines3 import SAC, TD3
from stable_baselines3.common.noise import NormalActionNoise

from train.offpolicy_config import ALGOS, OffPolicyArgs, SACArgs, TD3Args, parse_args
from train.run_folder import write_config
from train.runner import learn_and_save, make_vec_envs, start_run

HALF_LOG_2_PI_E: Final = 0.5 * math.log(2 * math.pi * math.e)
"""Entropy of a unit Gaussian (nats): one of std ``s`` has this plus ``log s``."""


class _PolicyWarmup:
    """Warm-up with the policy: during SB3's ``learning_starts`` steps an off-policy
    algorithm acts uniformly at random over the action space; this mixin makes it act as
    after them (the policy's sample, plus any action noise), so the replay buffer starts
    with the baseline plus exploration noise. The first gradient step still waits for
    ``learning_starts`` (SB3's ``learn`` checks it separately)."""

    def _sample_action(
        self, learning_starts: int, action_noise: Any = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        del learning_starts
        return super()._sample_action(0, action_noise, n_envs)  # type: ignore[misc]


class WarmSAC(_PolicyWarmup, SAC):
    """SB3's SAC, warming up with its own policy (:class:`_PolicyWarmup`)."""


class WarmTD3(_PolicyWarmup, TD3):
    """SB3's TD3, warming up with its own policy and action noise (:class:`_PolicyWarmup`)."""


def zero_sac_mean(actor: Any) -> None:
    """Zero SAC's mean-action layer (``actor.mu``): the deterministic action is then
    tanh(0) = 0, rescaled to exactly 0 on a Box symmetric about 0, whatever the
    observation."""
    with torch.no_grad():
        actor.mu.weight.zero_()
        actor.mu.bias.zero_()


def set_sac_log_std(actor: Any, log_std: float) -> None:
    """Start SAC's exploration noise at std e^``log_std`` in every state: the weights of
    ``actor.log_std`` (a linear layer of the latent, without gSDE) zeroed, its bias set.
    SB3 leaves it randomly initialised (std ~1: on the foothold id, 0.1 m per leg)."""
    with torch.no_grad():
        actor.log_std.weight.zero_()
        actor.log_std.bias.fill_(log_std)


def td3_output_layer(actor: Any) -> torch.nn.Linear:
    """The last linear layer of TD3's actor (``actor.mu``: MLP, then tanh)."""
    layers = [m for m in actor.mu if isinstance(m, torch.nn.Linear)]
    return layers[-1]


def zero_td3_output(policy: Any) -> None:
    """Zero the last linear layer of TD3's actor and copy the actor into ``actor_target``
    (SB3 copies it only when building), so both output tanh(0) = 0 -> action 0."""
    layer = td3_output_layer(policy.actor)
    with torch.no_grad():
        layer.weight.zero_()
        layer.bias.zero_()
    policy.actor_target.load_state_dict(policy.actor.state_dict())


def sac_target_entropy(text: str, log_std_init: float, n_actions: int) -> str | float:
    """``--target-entropy`` as SB3 takes it: ``"auto"``, the entropy of the initial noise
    (``"initial"``: ``n_actions`` Gaussians of std e^``log_std_init``, the tanh's
    correction is negligible at that size) or the number given."""
    if text == "auto":
        return "auto"
    if text == "initial":
        return n_actions * (HALF_LOG_2_PI_E + log_std_init)
    return float(text)


def _common_kwargs(args: OffPolicyArgs) -> dict[str, Any]:
    """The SB3 keyword arguments SAC and TD3 share."""
    return {
        "learning_rate": args.learning_rate,
        "buffer_size": args.buffer_size,
        "learning_starts": args.learning_starts,
        "batch_size": args.batch_size,
        "tau": args.tau,
        "gamma": args.gamma,
        "train_freq": (args.train_freq, "step"),
        "gradient_steps": args.gradient_steps,
        "policy_kwargs": {"net_arch": list(args.net_arch)},
        "seed": args.seed,
        "device": "cpu",
        "verbose": 0,
    }


def build_sac(args: SACArgs, venv: Any) -> WarmSAC:
    """SAC on ``venv`` with the exploration of ``args`` (and the zero actor output if
    ``zero_init_actor``)."""
    n_actions = int(np.prod(venv.action_space.shape))
    ent_coef = str(args.ent_coef)
    model = WarmSAC(
        "MlpPolicy",
        venv,
        ent_coef=ent_coef if ent_coef.startswith("auto") else float(ent_coef),
        target_entropy=sac_target_entropy(
            str(args.target_entropy),
            float(args.log_std_init),  # type: ignore[arg-type]
            n_actions,
        ),
        **_common_kwargs(args),
    )
    set_sac_log_std(model.actor, float(args.log_std_init))  # type: ignore[arg-type]
    if args.zero_init_actor:
        zero_sac_mean(model.actor)
    return model


def build_td3(args: TD3Args, venv: Any) -> WarmTD3:
    """TD3 on ``venv`` with Gaussian action noise of ``action_noise_std`` (none at 0) and
    the target smoothing of ``args`` (and the zero actor output if ``zero_init_actor``)."""
    n_actions = int(np.prod(venv.action_space.shape))
    std = float(args.action_noise_std)  # type: ignore[arg-type]
    noise = NormalActionNoise(np.zeros(n_actions), np.full(n_actions, std)) if std > 0 else None
    model = WarmTD3(
        "MlpPolicy",
        venv,
        action_noise=noise,
        policy_delay=args.policy_delay,
        target_policy_noise=float(args.target_policy_noise),  # type: ignore[arg-type]
        target_noise_clip=float(args.target_noise_clip),  # type: ignore[arg-type]
        **_common_kwargs(args),
    )
    if args.zero_init_actor:
        zero_td3_output(model.policy)
    return model


BUILDERS: Final[dict[str, Callable[[Any, Any], Any]]] = {"sac": build_sac, "td3": build_td3}


def learner_settings(model: Any) -> dict[str, Any]:
    """What the model was built with beyond the arguments (``config.json``'s ``learner``):
    the algorithm, and SAC's entropy target in nats (``"initial"`` resolved)."""
    out: dict[str, Any] = {"algorithm": "SAC" if isinstance(model, SAC) else "TD3"}
    if isinstance(model, SAC):
        out["target_entropy"] = float(model.target_entropy)
    return out


def main(algo: str, argv: list[str] | None = None) -> Path:
    """Train ``algo`` (``sac`` or ``td3``); returns the run folder."""
    if algo not in ALGOS:
        raise ValueError(f"algo={algo!r} is not one of {', '.join(ALGOS)}")
    args = parse_args(algo, argv)
    run = start_run(args, algo, argv)
    venv, eval_env = make_vec_envs(run)
    model = BUILDERS[algo](args, venv)
    run = replace(run, config={**run.config, "learner": learner_settings(model)})
    write_config(run.out, run.config)
    return learn_and_save(model, run, venv, eval_env, rollout=args.rollout)
