"""The arguments of a PPO run: one frozen dataclass, its per-env defaults and its parser.

Every field of :class:`Args` is a ``python -m train.ppo`` flag (``_`` -> ``-``). A field left
``None`` is filled from :data:`ENV_DEFAULTS` for the chosen env id (a flag given on the
command line wins), because the three ids need very different budgets: one step of
``FrogCrossFoothold-v0`` is a whole gait period, one step of ``FrogCross-v0`` a 20 ms control
step. How the defaults were reached is in ``docs/training.md``.

A rollout is ``n_steps`` x ``n_envs`` steps and PPO collects whole rollouts, so a run ends
at the first multiple of it at or past ``timesteps``.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Final

import gymnasium as gym

from baselines.policies import AMPLITUDE_ID, CROSS_ID, FOOTHOLD_ID
from train.envs import load_suites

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
PER_ENV: Final = "per env id, see below"
"""How ``--help`` shows the default of a field filled from :data:`ENV_DEFAULTS`."""


def _flag(help_: str, default_text: str | None = None) -> dict[str, str]:
    """Field metadata: the flag's help and, where the default is not the field's own value,
    how ``--help`` should show it."""
    return {"help": help_} if default_text is None else {"help": help_, "default": default_text}


@dataclass(frozen=True)
class Args:
    """Arguments of a PPO run (each field is a command-line flag, ``_`` -> ``-``)."""

    env: str = field(default=FOOTHOLD_ID, metadata=_flag("gymnasium env id"))
    timesteps: int | None = field(default=None, metadata=_flag("total env steps", PER_ENV))
    seed: int = field(default=0, metadata=_flag("training seed (torch, PPO, layout draws)"))
    out: str = field(default="", metadata=_flag("run folder", "runs/<env>__ppo__<seed>__<time>"))
    suites: tuple[str, ...] = field(
        default=("sparse", "dense", "ditch", "noisy"),
        metadata=_flag("training layouts: the train split of these suites, mixed"),
    )
    eval_suites: tuple[str, ...] = field(
        default=("sparse", "dense", "ditch", "noisy"),
        metadata=_flag("validation-split suites of the periodic evaluation (round robin)"),
    )
    goal_x: float | None = field(
        default=None,
        metadata=_flag("goal line (m) of generated training/validation layouts", "the suite's, 8"),
    )
    n_envs: int = field(default=2, metadata=_flag("parallel envs (SubprocVecEnv if > 1)"))
    n_steps: int | None = field(default=None, metadata=_flag("PPO rollout length per env", PER_ENV))
    batch_size: int | None = field(default=None, metadata=_flag("PPO minibatch size", PER_ENV))
    n_epochs: int = field(default=10, metadata=_flag("PPO epochs per update"))
    learning_rate: float | None = field(default=None, metadata=_flag("Adam learning rate", PER_ENV))
    gamma: float = field(default=0.98, metadata=_flag("discount"))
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
    net_arch: tuple[int, ...] = field(
        default=(64, 64), metadata=_flag("hidden layers of the policy and value nets")
    )
    normalize: bool = field(default=True, metadata=_flag("VecNormalize obs and reward"))
    zero_init_actor: bool = field(
        default=True,
        metadata=_flag(
            "zero the last layer of the mean action, so the untrained policy's deterministic "
            "action is 0: on the residual ids, the paper's controller exactly"
        ),
    )
    critic_warmup: int = field(
        default=0,
        metadata=_flag(
            "PPO updates at the start that train only the value function (the actor, e.g. "
            "the zero-initialised residual, is held still)"
        ),
    )
    eval_freq: int | None = field(
        default=None,
        metadata=_flag("evaluate every N total steps, 0: only at start and end", PER_ENV),
    )
    eval_episodes: int | None = field(
        default=None, metadata=_flag("validation episodes per evaluation", PER_ENV)
    )
    env_kwargs: str | None = field(
        default=None, metadata=_flag("JSON dict of extra env kwargs", PER_ENV)
    )
    progress: bool = field(default=True, metadata=_flag("show a progress bar"))

    def resolved(self) -> Args:
        """A copy with every ``None`` field filled from :data:`ENV_DEFAULTS`."""
        table = ENV_DEFAULTS.get(self.env, FALLBACK_DEFAULTS)
        return replace(self, **{k: v for k, v in table.items() if getattr(self, k) is None})

    @property
    def extra_env_kwargs(self) -> dict[str, Any]:
        """``env_kwargs`` parsed: the policy's own env settings (JSON object)."""
        return dict(json.loads(self.env_kwargs))  # type: ignore[arg-type]

    @property
    def rollout(self) -> int:
        """Steps of one PPO rollout over all envs (``n_steps * n_envs``; resolved args)."""
        return int(self.n_steps) * self.n_envs  # type: ignore[arg-type]


_CASTS: Final = {"int": int, "float": float, "str": str}
POSITIVE_INTS: Final = ("timesteps", "n_envs", "n_steps", "batch_size", "n_epochs", "eval_episodes")
"""Fields that must be >= 1 once resolved."""


def _default_text(f: Any) -> str:
    if "default" in f.metadata:
        return str(f.metadata["default"])
    if isinstance(f.default, bool):
        return f"--{'' if f.default else 'no-'}{f.name.replace('_', '-')}"
    if isinstance(f.default, tuple):
        return " ".join(str(v) for v in f.default)
    return repr(f.default) if f.default == "" else str(f.default)


def build_parser() -> argparse.ArgumentParser:
    """The ``python -m train.ppo`` parser; each flag's help states its default once."""
    parser = argparse.ArgumentParser(
        prog="python -m train.ppo",
        description="Train PPO (Stable-Baselines3, CPU) on a frog_env id, on the train split "
        "of the suites, choosing the best checkpoint on their validation split.",
        epilog="Per-env defaults of the flags left unset (ENV_DEFAULTS): "
        + "; ".join(
            f"{env_id}: " + ", ".join(f"{k}={v}" for k, v in table.items())
            for env_id, table in ENV_DEFAULTS.items()
        ),
    )
    for f in fields(Args):
        flag = f"--{f.name.replace('_', '-')}"
        kind = str(f.type).replace(" | None", "")
        help_ = f"{f.metadata['help']} (default: {_default_text(f)})"
        if kind.startswith("tuple"):
            elem = _CASTS[kind.removeprefix("tuple[").split(",")[0]]
            parser.add_argument(flag, nargs="+", type=elem, default=list(f.default), help=help_)
        elif kind == "bool":
            group = parser.add_mutually_exclusive_group()
            group.add_argument(flag, dest=f.name, action="store_true", help=help_)
            group.add_argument(
                f"--no-{flag[2:]}",
                dest=f.name,
                action="store_false",
                help=f"the opposite of {flag}",
            )
            parser.set_defaults(**{f.name: f.default})
        else:
            parser.add_argument(flag, type=_CASTS[kind], default=f.default, help=help_)
    return parser


def parse_args(argv: list[str] | None = None) -> Args:
    """The resolved :class:`Args` of a command line (``parser.error`` on a bad value)."""
    parser = build_parser()
    ns = parser.parse_args(argv)
    values = {f.name: getattr(ns, f.name) for f in fields(Args)}
    for name in ("suites", "eval_suites", "net_arch"):
        values[name] = tuple(values[name])
    args = Args(**values).resolved()
    for name in POSITIVE_INTS:
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if not 0 < args.learning_rate < math.inf:  # type: ignore[operator]
        parser.error(f"--learning-rate must be > 0, got {args.learning_rate}")
    if not 0 <= args.target_kl < math.inf:  # type: ignore[operator]
        parser.error(f"--target-kl must be >= 0 (0: no limit), got {args.target_kl}")
    if args.eval_freq < 0:  # type: ignore[operator]
        parser.error(f"--eval-freq must be >= 0, got {args.eval_freq}")
    if args.seed < 0:
        parser.error(f"--seed must be >= 0, got {args.seed}")
    if args.critic_warmup < 0:
        parser.error(f"--critic-warmup must be >= 0, got {args.critic_warmup}")
    for name, ok, rule in (
        ("gamma", 0 < args.gamma <= 1, "in (0, 1]"),
        ("gae_lambda", 0 <= args.gae_lambda <= 1, "in [0, 1]"),
        ("clip_range", 0 < args.clip_range < math.inf, "> 0"),
        ("ent_coef", 0 <= args.ent_coef < math.inf, ">= 0"),
        ("log_std_init", math.isfinite(args.log_std_init), "finite"),  # type: ignore[arg-type]
        ("goal_x", args.goal_x is None or 0 < args.goal_x < math.inf, "> 0"),
        ("net_arch", min(args.net_arch) >= 1, "sizes >= 1"),
    ):
        if not ok:  # NaN fails every comparison, so it lands here too
            parser.error(f"--{name.replace('_', '-')} must be {rule}, got {getattr(args, name)}")
    if args.env not in gym.registry:
        parser.error(f"--env {args.env!r} is not a registered gymnasium id")
    try:
        extra = json.loads(args.env_kwargs)  # type: ignore[arg-type]
    except json.JSONDecodeError as err:
        parser.error(f"--env-kwargs is not valid JSON ({err}): {args.env_kwargs!r}")
    if not isinstance(extra, dict):
        parser.error(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
    try:
        for suites in (args.suites, args.eval_suites):
            load_suites(suites, args.goal_x)
    except ValueError as err:
        parser.error(str(err))
    return args
