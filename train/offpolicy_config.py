"""The arguments of an off-policy run (``python -m train.sac``, ``python -m train.td3``).

Frozen dataclasses as in :mod:`train.config`: every field is a flag (``_`` -> ``-``), a
field left ``None`` is filled from the class's per-env-id table, and every value is
range-checked (a one-line argparse error naming the flag and value). :class:`OffPolicyArgs`
holds what SAC and TD3 share: the fields of every learner (:func:`train.flags.shared`) and
the replay settings; :class:`SACArgs` and :class:`TD3Args` add each one's exploration.

Exploration on the residual ids is kept at the scale of useful corrections, as in PPO's
foothold default: on ``FrogCrossFoothold-v0`` action 1.0 moves a foothold by
``STEP_RESIDUAL_SCALE`` = 0.10 m, so a noise std of 0.05 is 5 mm (SAC: e^-3 = 0.050 before
the tanh; TD3: 0.05). How the budgets were sized: ``docs/training.md``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Final

from baselines.policies import AMPLITUDE_ID, CROSS_ID, FOOTHOLD_ID
from train.config import FOOTHOLD_ENV_KWARGS, TRAIN_ENV_KWARGS
from train.flags import (
    GAMMA,
    GOAL_X,
    LOCKSTEP,
    NET_ARCH,
    PER_ENV,
    Rule,
    RunArgs,
    at_least,
    check_env_and_suites,
    check_rules,
    flag,
    non_negative,
    parse_into,
    positive,
    shared,
)
from train.flags import build_parser as build_flag_parser

ALGOS: Final = ("sac", "td3")
"""The off-policy learners, by ``train.<algo>`` module name."""

REPLAY_DEFAULTS: Final[dict[str, dict[str, Any]]] = {
    FOOTHOLD_ID: {
        "timesteps": 6_144,
        "learning_rate": 3e-4,
        "batch_size": 128,
        "buffer_size": 50_000,
        "learning_starts": 512,
        "eval_freq": 3_072,
        "eval_episodes": 24,
        "env_kwargs": FOOTHOLD_ENV_KWARGS,
    },
    AMPLITUDE_ID: {
        "timesteps": 60_000,
        "learning_rate": 3e-4,
        "batch_size": 256,
        "buffer_size": 100_000,
        "learning_starts": 5_000,
        "eval_freq": 20_000,
        "eval_episodes": 4,
        "env_kwargs": TRAIN_ENV_KWARGS,
    },
    CROSS_ID: {
        "timesteps": 60_000,
        "learning_rate": 3e-4,
        "batch_size": 256,
        "buffer_size": 100_000,
        "learning_starts": 5_000,
        "eval_freq": 20_000,
        "eval_episodes": 4,
        "env_kwargs": TRAIN_ENV_KWARGS,
    },
}
"""Per-id defaults SAC and TD3 share (budget, replay, validation, env kwargs). The foothold
budget is sized from measured step costs to fit 15 minutes with its validations; the other
ids' from the gradient steps' cost alone (their env steps are 20 ms control steps, cheap
beside a gradient step): ``docs/training.md``."""


def _with(extra: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """:data:`REPLAY_DEFAULTS` with a learner's own per-id defaults added."""
    return {env_id: {**table, **extra[env_id]} for env_id, table in REPLAY_DEFAULTS.items()}


SAC_ENV_DEFAULTS: Final = _with(
    {
        # residual ids: PPO's noise (foothold: e^-3 = 5 mm; amplitude: e^-1 x 0.05 rad),
        # held near it by the entropy target, from a small alpha (a normalised reward of ~1
        # per step would drown in SB3's starting alpha = 1 x an entropy of ~6 nats)
        FOOTHOLD_ID: {"ent_coef": "auto_0.01", "target_entropy": "initial", "log_std_init": -3.0},
        AMPLITUDE_ID: {"ent_coef": "auto_0.01", "target_entropy": "initial", "log_std_init": -1.0},
        CROSS_ID: {"ent_coef": "auto", "target_entropy": "auto", "log_std_init": -1.0},
    }
)
"""Per-id values of :class:`SACArgs`' fields left ``None``."""
TD3_ENV_DEFAULTS: Final = _with(
    {
        FOOTHOLD_ID: {
            "action_noise_std": 0.05,
            "target_policy_noise": 0.05,
            "target_noise_clip": 0.1,
        },
        # amplitude, from scratch: the TD3 paper's (and SB3's) target noise; amplitude's
        # exploration is PPO's e^-1
        AMPLITUDE_ID: {
            "action_noise_std": 0.37,
            "target_policy_noise": 0.2,
            "target_noise_clip": 0.5,
        },
        CROSS_ID: {"action_noise_std": 0.1, "target_policy_noise": 0.2, "target_noise_clip": 0.5},
    }
)
"""Per-id values of :class:`TD3Args`' fields left ``None``."""


@dataclass(frozen=True)
class OffPolicyArgs(RunArgs):
    """What every off-policy run takes (each field is a flag, ``_`` -> ``-``)."""

    FALLBACK_ID = CROSS_ID

    env: str = shared("env")
    timesteps: int | None = shared("timesteps")
    seed: int = shared("seed")
    out: str = shared("out")
    suites: tuple[str, ...] = shared("suites")
    eval_suites: tuple[str, ...] = shared("eval_suites")
    goal_x: float | None = shared("goal_x")
    n_envs: int = shared("n_envs")
    lockstep: int = shared("lockstep")
    learning_rate: float | None = shared("learning_rate")
    batch_size: int | None = field(
        default=None, metadata=flag("minibatch size of a gradient step", PER_ENV)
    )
    buffer_size: int | None = field(
        default=None, metadata=flag("replay buffer capacity (transitions)", PER_ENV)
    )
    learning_starts: int | None = field(
        default=None,
        metadata=flag(
            "steps collected before the first gradient step; unlike SB3's uniform random "
            "actions, they are the policy's own, with its exploration noise (on the residual "
            "ids: the paper's controller plus that noise)",
            PER_ENV,
        ),
    )
    train_freq: int = field(default=1, metadata=flag("steps collected per env between two updates"))
    gradient_steps: int = field(
        default=-1,
        metadata=flag(
            "gradient steps per update; -1: one per step collected (train_freq x n_envs)"
        ),
    )
    tau: float = field(
        default=0.005, metadata=flag("soft (Polyak) update coefficient of the target networks")
    )
    gamma: float = shared("gamma")
    net_arch: tuple[int, ...] = shared(
        "net_arch", help_="hidden layers of the actor and of each of the two critics"
    )
    normalize: bool = shared("normalize")
    zero_init_actor: bool = shared("zero_init_actor")
    eval_freq: int | None = shared("eval_freq")
    eval_episodes: int | None = shared("eval_episodes")
    env_kwargs: str | None = shared("env_kwargs")
    progress: bool = shared("progress")

    @property
    def rollout(self) -> int:
        """Steps collected between two updates over all envs (``train_freq * n_envs``)."""
        return self.train_freq * self.n_envs


@dataclass(frozen=True)
class SACArgs(OffPolicyArgs):
    """Arguments of a SAC run."""

    ENV_DEFAULTS = SAC_ENV_DEFAULTS

    ent_coef: str | None = field(
        default=None,
        metadata=flag(
            "entropy coefficient alpha: 'auto' (learnt, from 1), 'auto_X' (learnt, from X) or "
            "a fixed number >= 0",
            PER_ENV,
        ),
    )
    target_entropy: str | None = field(
        default=None,
        metadata=flag(
            "entropy target of a learnt alpha (nats): 'auto' (SB3's -n_actions), 'initial' "
            "(that of the initial noise, n_actions x (ln(2 pi e)/2 + log_std_init), so alpha "
            "holds the noise near its initial scale) or a number",
            PER_ENV,
        ),
    )
    log_std_init: float | None = field(
        default=None,
        metadata=flag(
            "initial log std of the exploration noise (before the tanh): actor.log_std's "
            "weights are zeroed and its bias set to this, the same noise in every state",
            PER_ENV,
        ),
    )


@dataclass(frozen=True)
class TD3Args(OffPolicyArgs):
    """Arguments of a TD3 run."""

    ENV_DEFAULTS = TD3_ENV_DEFAULTS

    action_noise_std: float | None = field(
        default=None,
        metadata=flag(
            "std of the Gaussian exploration noise added to the action (action units; 0: none)",
            PER_ENV,
        ),
    )
    target_policy_noise: float | None = field(
        default=None,
        metadata=flag("std of the noise smoothing the target policy's action", PER_ENV),
    )
    target_noise_clip: float | None = field(
        default=None, metadata=flag("that noise is clipped to +- this", PER_ENV)
    )
    policy_delay: int = field(
        default=2, metadata=flag("critic updates per actor (and target network) update")
    )


LOG_STD_RANGE: Final = (-20.0, 2.0)
"""SB3's SAC clamps the actor's log std to this range (``sac.policies.LOG_STD_MIN/MAX``)."""


def _number(text: str) -> float | None:
    """``text`` as a float, or None if it is not one."""
    try:
        return float(text)
    except ValueError:
        return None


def ent_coef_ok(text: str) -> bool:
    """``auto``, ``auto_X`` with X > 0, or a number >= 0 (all finite)."""
    if text == "auto":
        return True
    value = _number(text.removeprefix("auto_"))
    if value is None:
        return False
    return 0 < value < math.inf if text.startswith("auto_") else 0 <= value < math.inf


def target_entropy_ok(text: str) -> bool:
    """``auto``, ``initial`` or a finite number."""
    value = _number(text)
    return text in ("auto", "initial") or (value is not None and math.isfinite(value))


RULES: Final[tuple[Rule, ...]] = (
    *(
        at_least(name, 1)
        for name in ("timesteps", "n_envs", "batch_size", "buffer_size", "train_freq")
    ),
    LOCKSTEP,
    at_least("eval_episodes", 1),
    at_least("learning_starts", 0),
    ("gradient_steps", lambda v: v >= 1 or v == -1, ">= 1, or -1 (one per step collected)"),
    positive("learning_rate"),
    ("tau", lambda v: 0 < v <= 1, "in (0, 1]"),
    at_least("eval_freq", 0),
    at_least("seed", 0),
    GAMMA,
    GOAL_X,
    NET_ARCH,
)
"""The ranges SAC and TD3 share, checked in this order (NaN breaks every rule)."""
SAC_RULES: Final[tuple[Rule, ...]] = (
    ("ent_coef", ent_coef_ok, "'auto', 'auto_X' with X > 0, or a number >= 0"),
    ("target_entropy", target_entropy_ok, "'auto', 'initial' or a finite number"),
    ("log_std_init", lambda v: LOG_STD_RANGE[0] <= v <= LOG_STD_RANGE[1], "in [-20, 2]"),
)
TD3_RULES: Final[tuple[Rule, ...]] = (
    non_negative("action_noise_std"),
    non_negative("target_policy_noise"),
    non_negative("target_noise_clip"),
    at_least("policy_delay", 1),
)
ARGS: Final[dict[str, tuple[type[OffPolicyArgs], tuple[Rule, ...]]]] = {
    "sac": (SACArgs, SAC_RULES),
    "td3": (TD3Args, TD3_RULES),
}
"""Each learner's argument class and its own rules."""
_NAMES: Final = {"sac": "SAC", "td3": "TD3"}


def build_parser(algo: str) -> argparse.ArgumentParser:
    """The ``python -m train.<algo>`` parser; each flag's help states its default once."""
    cls, _ = ARGS[algo]
    return build_flag_parser(
        cls,
        prog=f"python -m train.{algo}",
        description=f"Train {_NAMES[algo]} (Stable-Baselines3, CPU) on a frog_env id, on the "
        "train split of the suites, choosing the best checkpoint on their validation split.",
    )


def parse_args(algo: str, argv: list[str] | None = None) -> OffPolicyArgs:
    """The resolved arguments of a ``train.<algo>`` command line (``parser.error`` on a
    bad value)."""
    if algo not in ARGS:
        raise ValueError(f"algo={algo!r} is not one of {', '.join(ALGOS)}")
    cls, own = ARGS[algo]
    parser = build_parser(algo)
    args = parse_into(cls, parser, argv)
    check_rules(parser, args, (*RULES, *own))
    check_env_and_suites(parser, args)
    return args
