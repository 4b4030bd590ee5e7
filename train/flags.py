"""Command lines from frozen dataclasses: the machinery every ``python -m train.<algo>`` shares.

A learner's arguments are one frozen dataclass whose fields are its flags (``_`` -> ``-``);
a field left ``None`` is filled from a per-env-id table (a flag given on the command line
wins). This module holds what the learners have in common, so that each one states only
its own fields, defaults and ranges:

* :func:`shared`: the fields every learner has (env, budget, layouts, validation, ...), one
  definition each, so their flags read the same in ``train.ppo`` and the off-policy ones;
* :class:`RunArgs`: methods of every argument class (``resolved``, ``extra_env_kwargs``);
* :func:`build_parser`: the argparse parser of a dataclass, each flag's help stating its
  default once;
* :func:`parse_into`, :func:`check_rules`, :func:`check_env_and_suites`: the dataclass of a
  command line, and one-line ``parser.error`` for a bad value, naming the flag and value.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar, Final, TypeVar

import gymnasium as gym

from baselines.policies import FOOTHOLD_ID
from train.envs import load_suites

PER_ENV: Final = "per env id, see below"
"""How ``--help`` shows the default of a field filled from the per-env-id table."""
DEFAULT_SUITES: Final = ("sparse", "dense", "ditch", "noisy")
"""Training and validation suites of every learner."""
_CASTS: Final = {"int": int, "float": float, "str": str}

T = TypeVar("T")


def flag(help_: str, default_text: str | None = None) -> dict[str, str]:
    """Field metadata: the flag's help and, where the default is not the field's own value,
    how ``--help`` should show it."""
    return {"help": help_} if default_text is None else {"help": help_, "default": default_text}


@dataclass(frozen=True)
class FlagSpec:
    """One shared field: its default, help and (if not the default itself) default text."""

    default: Any
    help: str
    default_text: str | None = None


SHARED: Final[dict[str, FlagSpec]] = {
    "env": FlagSpec(FOOTHOLD_ID, "gymnasium env id"),
    "timesteps": FlagSpec(None, "total env steps", PER_ENV),
    "seed": FlagSpec(0, "training seed (torch, the learner, layout draws)"),
    "out": FlagSpec("", "run folder", "runs/<env>__<algo>__<seed>__<time>"),
    "suites": FlagSpec(DEFAULT_SUITES, "training layouts: the train split of these suites, mixed"),
    "eval_suites": FlagSpec(
        DEFAULT_SUITES, "validation-split suites of the periodic evaluation (round robin)"
    ),
    "goal_x": FlagSpec(
        None, "goal line (m) of generated training/validation layouts", "the suite's, 8"
    ),
    "n_envs": FlagSpec(2, "parallel envs (env processes of train.vec_lockstep if > 1)"),
    "lockstep": FlagSpec(
        0,
        "envs per env process, stepped in lockstep with their controller's array work "
        "batched (train.vec_lockstep: ceil(n_envs / lockstep) processes); 1: one env per "
        "process; 0: ceil(n_envs / usable CPUs), one process per core",
        "0 (one process per core)",
    ),
    "learning_rate": FlagSpec(None, "Adam learning rate", PER_ENV),
    "gamma": FlagSpec(0.98, "discount"),
    "net_arch": FlagSpec((64, 64), "hidden layers of the policy and value nets"),
    "normalize": FlagSpec(True, "VecNormalize obs and reward"),
    "zero_init_actor": FlagSpec(
        True,
        "zero the last layer of the mean action, so the untrained policy's deterministic "
        "action is 0: on the residual ids, the paper's controller exactly",
    ),
    "eval_freq": FlagSpec(None, "evaluate every N total steps, 0: only at start and end", PER_ENV),
    "eval_episodes": FlagSpec(None, "validation episodes per evaluation", PER_ENV),
    "env_kwargs": FlagSpec(None, "JSON dict of extra env kwargs", PER_ENV),
    "progress": FlagSpec(True, "show a progress bar"),
}
"""The fields every learner has, by name (:func:`shared` makes the dataclass field)."""


def shared(name: str, *, help_: str | None = None, default_text: str | None = None) -> Any:
    """The dataclass field of the shared flag ``name`` (:data:`SHARED`), with its help or
    default text replaced where a learner says it more precisely (e.g. PPO's seed)."""
    spec = SHARED[name]
    meta = flag(help_ or spec.help, default_text or spec.default_text)
    return field(default=spec.default, metadata=meta)


class RunArgs:
    """Methods of every argument dataclass (a mixin without fields, so it leaves each
    class's field order, hence its ``--help`` and ``config.json``, as the class states it)."""

    ENV_DEFAULTS: ClassVar[Mapping[str, Mapping[str, Any]]] = {}
    """Per-id values of the fields left ``None``."""
    FALLBACK_ID: ClassVar[str] = ""
    """The id whose defaults an id not in :attr:`ENV_DEFAULTS` gets."""

    env: str
    env_kwargs: str | None

    def resolved(self: T) -> T:
        """A copy with every ``None`` field filled from :attr:`ENV_DEFAULTS`."""
        tables = type(self).ENV_DEFAULTS  # type: ignore[attr-defined]
        table = tables.get(self.env, tables[type(self).FALLBACK_ID])  # type: ignore[attr-defined]
        return replace(self, **{k: v for k, v in table.items() if getattr(self, k) is None})  # type: ignore[type-var]

    @property
    def extra_env_kwargs(self) -> dict[str, Any]:
        """``env_kwargs`` parsed: the policy's own env settings (JSON object)."""
        return dict(json.loads(self.env_kwargs))  # type: ignore[arg-type]


def _default_text(f: Any) -> str:
    if "default" in f.metadata:
        return str(f.metadata["default"])
    if isinstance(f.default, bool):
        return f"--{'' if f.default else 'no-'}{f.name.replace('_', '-')}"
    if isinstance(f.default, tuple):
        return " ".join(str(v) for v in f.default)
    return repr(f.default) if f.default == "" else str(f.default)


def epilog(env_defaults: Mapping[str, Mapping[str, Any]]) -> str:
    """``--help``'s closing paragraph: the per-env defaults of the flags left unset."""
    return "Per-env defaults of the flags left unset (ENV_DEFAULTS): " + "; ".join(
        f"{env_id}: " + ", ".join(f"{k}={v}" for k, v in table.items())
        for env_id, table in env_defaults.items()
    )


def build_parser(cls: type, prog: str, description: str) -> argparse.ArgumentParser:
    """The parser of the dataclass ``cls``: one flag per field (``_`` -> ``-``; a bool is a
    ``--x``/``--no-x`` pair, a tuple takes one or more values), its help stating the default."""
    parser = argparse.ArgumentParser(
        prog=prog, description=description, epilog=epilog(cls.ENV_DEFAULTS)
    )
    for f in fields(cls):
        name = f"--{f.name.replace('_', '-')}"
        kind = str(f.type).replace(" | None", "")
        help_ = f"{f.metadata['help']} (default: {_default_text(f)})"
        if kind.startswith("tuple"):
            elem = _CASTS[kind.removeprefix("tuple[").split(",")[0]]
            parser.add_argument(name, nargs="+", type=elem, default=list(f.default), help=help_)
        elif kind == "bool":
            group = parser.add_mutually_exclusive_group()
            group.add_argument(name, dest=f.name, action="store_true", help=help_)
            group.add_argument(
                f"--no-{name[2:]}",
                dest=f.name,
                action="store_false",
                help=f"the opposite of {name}",
            )
            parser.set_defaults(**{f.name: f.default})
        else:
            parser.add_argument(name, type=_CASTS[kind], default=f.default, help=help_)
    return parser


def parse_into(cls: type[T], parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> T:
    """The resolved ``cls`` of a command line (argparse's own errors for a malformed value)."""
    ns = parser.parse_args(argv)
    values = {f.name: getattr(ns, f.name) for f in fields(cls)}  # type: ignore[arg-type]
    for f in fields(cls):  # type: ignore[arg-type]
        if str(f.type).startswith("tuple"):
            values[f.name] = tuple(values[f.name])
    return cls(**values).resolved()  # type: ignore[attr-defined]


Rule = tuple[str, Callable[[Any], bool], str]
"""(field, whether its value is fine, the rule in words): ``--field must be RULE, got V``."""


def at_least(name: str, low: int) -> Rule:
    """An integer field that must be ``>= low``."""
    return (name, lambda v: v >= low, f">= {low}")


def positive(name: str) -> Rule:
    """A number that must be > 0 and finite (NaN fails every comparison)."""
    return (name, lambda v: 0 < v < math.inf, "> 0")


def non_negative(name: str, rule: str = ">= 0") -> Rule:
    """A number that must be >= 0 and finite."""
    return (name, lambda v: 0 <= v < math.inf, rule)


def finite(name: str) -> Rule:
    """A number that must be finite."""
    return (name, math.isfinite, "finite")


GAMMA: Final[Rule] = ("gamma", lambda v: 0 < v <= 1, "in (0, 1]")
GOAL_X: Final[Rule] = ("goal_x", lambda v: v is None or 0 < v < math.inf, "> 0")
NET_ARCH: Final[Rule] = ("net_arch", lambda v: min(v) >= 1, "sizes >= 1")
LOCKSTEP: Final[Rule] = ("lockstep", lambda v: v >= 0, ">= 1, or 0 (one process per core)")


def check_rules(parser: argparse.ArgumentParser, args: Any, rules: Sequence[Rule]) -> None:
    """``parser.error`` (one line, naming the flag and value) on the first broken rule."""
    for name, ok, rule in rules:
        if not ok(getattr(args, name)):
            parser.error(f"--{name.replace('_', '-')} must be {rule}, got {getattr(args, name)}")


def check_env_and_suites(parser: argparse.ArgumentParser, args: Any) -> None:
    """``parser.error`` for an unregistered env id, ``--env-kwargs`` that is not a JSON
    object, or an unknown training or validation suite."""
    if args.env not in gym.registry:
        parser.error(f"--env {args.env!r} is not a registered gymnasium id")
    try:
        extra = json.loads(args.env_kwargs)
    except json.JSONDecodeError as err:
        parser.error(f"--env-kwargs is not valid JSON ({err}): {args.env_kwargs!r}")
    if not isinstance(extra, dict):
        parser.error(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
    try:
        for suites in (args.suites, args.eval_suites):
            load_suites(suites, args.goal_x)
    except ValueError as err:
        parser.error(str(err))
