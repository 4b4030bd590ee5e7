"""The arguments of a PPO run: one frozen dataclass, its per-env defaults and its parser.

Every field of :class:`Args` is a ``python -m train.ppo`` flag (``_`` -> ``-``; the fields
every learner has come from :mod:`train.flags`, which also builds the parser). A field left
``None`` is filled from :data:`ENV_DEFAULTS` for the chosen env id (a flag given on the
command line wins), because the three ids need very different budgets: one step of
``FrogCrossFoothold-v0`` is a whole gait period, one step of ``FrogCross-v0`` a 20 ms control
step. How the defaults were reached is in ``docs/training.md``.

A rollout is ``n_steps`` x ``n_envs`` steps and PPO collects whole rollouts, so a run ends
at the first multiple of it at or past ``timesteps``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from typing import Any, Final

from baselines.policies import AMPLITUDE_ID, CROSS_ID, FOOTHOLD_ID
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
    finite,
    flag,
    non_negative,
    parse_into,
    positive,
    shared,
)
from train.flags import build_parser as build_flag_parser

TRAIN_ENV_KWARGS: Final = '{"fall_penalty": 300.0}'
"""Default ``--env-kwargs``: a fall costs 300 instead of the env's 50, more than the
forbidden-zone touchdowns (-10 each) the scripted baseline collects in a whole episode, so
that falling early is never the cheap way out (with 50, PPO learnt to fall)."""

FOOTHOLD_ENV_KWARGS: Final = '{"fall_penalty": 300.0, "violation_penalty": 100.0}'
"""Default ``--env-kwargs`` of ``FrogCrossFoothold-v0``: its forward term pays about +400 for
an 8 m crossing, so a forbidden-zone touchdown costs a quarter of a crossing and a fall 300:
a crossing with a violation, which the leaderboard counts as a failure, is worth clearly
less than a clean one."""

ENV_DEFAULTS: Final[dict[str, dict[str, Any]]] = {
    FOOTHOLD_ID: {
        "timesteps": 8_192,
        "n_steps": 128,
        "batch_size": 64,
        "eval_freq": 4_096,
        "eval_episodes": 24,
        "log_std_init": -3.0,
        "learning_rate": 1e-4,
        "target_kl": 0.02,
        "env_kwargs": FOOTHOLD_ENV_KWARGS,
    },
    AMPLITUDE_ID: {
        "timesteps": 150_000,
        "n_steps": 1024,
        "batch_size": 256,
        "eval_freq": 25_000,
        "eval_episodes": 4,
        "log_std_init": -1.0,
        "learning_rate": 3e-4,
        "target_kl": 0.0,
        "env_kwargs": TRAIN_ENV_KWARGS,
    },
    CROSS_ID: {
        "timesteps": 300_000,
        "n_steps": 1024,
        "batch_size": 256,
        "eval_freq": 50_000,
        "eval_episodes": 4,
        "log_std_init": -1.0,
        "learning_rate": 3e-4,
        "target_kl": 0.0,
        "env_kwargs": TRAIN_ENV_KWARGS,
    },
}
"""Per-id values of the fields left ``None``."""
FALLBACK_DEFAULTS: Final = ENV_DEFAULTS[CROSS_ID]
"""Defaults of an id not in :data:`ENV_DEFAULTS`."""


def _flag(help_: str, default_text: str | None = None) -> dict[str, str]:
    """Field metadata of a PPO-only flag (:func:`train.flags.flag`)."""
    return flag(help_, default_text)


@dataclass(frozen=True)
class Args(RunArgs):
    """Arguments of a PPO run (each field is a command-line flag, ``_`` -> ``-``)."""

    ENV_DEFAULTS = ENV_DEFAULTS
    FALLBACK_ID = CROSS_ID

    env: str = shared("env")
    timesteps: int | None = shared("timesteps")
    seed: int = shared("seed", help_="training seed (torch, PPO, layout draws)")
    out: str = shared("out", default_text="runs/<env>__ppo__<seed>__<time>")
    suites: tuple[str, ...] = shared("suites")
    eval_suites: tuple[str, ...] = shared("eval_suites")
    goal_x: float | None = shared("goal_x")
    n_envs: int = shared("n_envs")
    lockstep: int = shared("lockstep")
    n_steps: int | None = field(default=None, metadata=_flag("PPO rollout length per env", PER_ENV))
    batch_size: int | None = field(default=None, metadata=_flag("PPO minibatch size", PER_ENV))
    n_epochs: int = field(default=10, metadata=_flag("PPO epochs per update"))
    learning_rate: float | None = shared("learning_rate")
    gamma: float = shared("gamma")
    gae_lambda: float = field(default=0.95, metadata=_flag("GAE lambda"))
    clip_range: float = field(default=0.2, metadata=_flag("PPO clip range"))
    target_kl: float | None = field(
        default=None,
        metadata=_flag("stop an update's epochs once approx_kl > 1.5 x this; 0: no limit", PER_ENV),
    )
    ent_coef: float = field(default=0.0, metadata=_flag("entropy bonus"))
    log_std_init: float | None = field(
        default=None, metadata=_flag("initial log std of actions", PER_ENV)
    )
    net_arch: tuple[int, ...] = shared("net_arch")
    normalize: bool = shared("normalize")
    zero_init_actor: bool = shared("zero_init_actor")
    critic_warmup: int = field(
        default=0,
        metadata=_flag(
            "PPO updates at the start that train only the value function (the actor, e.g. "
            "the zero-initialised residual, is held still)"
        ),
    )
    eval_freq: int | None = shared("eval_freq")
    eval_episodes: int | None = shared("eval_episodes")
    env_kwargs: str | None = shared("env_kwargs")
    progress: bool = shared("progress")

    @property
    def rollout(self) -> int:
        """Steps of one PPO rollout over all envs (``n_steps * n_envs``; resolved args)."""
        return int(self.n_steps) * self.n_envs  # type: ignore[arg-type]


POSITIVE_INTS: Final = (
    "timesteps", "n_envs", "n_steps", "batch_size", "n_epochs", "eval_episodes",
)  # fmt: skip
"""Fields that must be >= 1 once resolved."""
RULES: Final[tuple[Rule, ...]] = (
    *(at_least(name, 1) for name in POSITIVE_INTS),
    LOCKSTEP,
    positive("learning_rate"),
    non_negative("target_kl", ">= 0 (0: no limit)"),
    at_least("eval_freq", 0),
    at_least("seed", 0),
    at_least("critic_warmup", 0),
    GAMMA,
    ("gae_lambda", lambda v: 0 <= v <= 1, "in [0, 1]"),
    positive("clip_range"),
    non_negative("ent_coef"),
    finite("log_std_init"),
    GOAL_X,
    NET_ARCH,
)
"""The range of every numeric flag, checked in this order (NaN breaks every rule)."""


def build_parser() -> argparse.ArgumentParser:
    """The ``python -m train.ppo`` parser; each flag's help states its default once."""
    return build_flag_parser(
        Args,
        prog="python -m train.ppo",
        description="Train PPO (Stable-Baselines3, CPU) on a frog_env id, on the train split "
        "of the suites, choosing the best checkpoint on their validation split.",
    )


def parse_args(argv: list[str] | None = None) -> Args:
    """The resolved :class:`Args` of a command line (``parser.error`` on a bad value)."""
    parser = build_parser()
    args = parse_into(Args, parser, argv)
    check_rules(parser, args, RULES)
    check_env_and_suites(parser, args)
    return args
