"""What acts in an evaluation: the :class:`Policy` protocol, the built-in entries, loaders.

A policy names the env it runs on (``env_id``, ``env_kwargs``: merged over the suite's env
settings, except the ones the suite fixes: terrain, perception, ``terminate_on_violation``),
is reset with the episode's seed, and maps an observation to an action.

:func:`load_policy` accepts:

* ``"scripted"``: the paper's controller, ``FrogCrossFoothold-v0`` with a zero residual;
* ``"blind"``: the same env with ``planner_mode="blind"`` (CPG trot, no planner);
* ``"random"``: uniform residuals in [-1, 1]^4 on ``FrogCrossFoothold-v0``, seeded per episode;
* a path to an SB3 PPO model ``.zip`` in a run folder holding ``config.json`` (``env_id``,
  ``env_kwargs``, ``normalize``) and, if ``normalize`` is true, ``vecnormalize.pkl``;
* ``"package.module:ClassName"``: a user's policy class, constructed with no arguments.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Final, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

FOOTHOLD_ID: Final = "frog_env/FrogCrossFoothold-v0"
AMPLITUDE_ID: Final = "frog_env/FrogCrossAmplitude-v0"
CROSS_ID: Final = "frog_env/FrogCross-v0"
RESIDUAL_IDS: Final = (FOOTHOLD_ID, AMPLITUDE_ID)
"""Ids that run the scripted controller inside (they accept ``record_trajectory``)."""
BUILTIN: Final = ("scripted", "blind", "random")
RUN_CONFIG: Final = "config.json"
VECNORMALIZE: Final = "vecnormalize.pkl"


class PolicyLoadError(ValueError):
    """A policy spec that cannot be loaded; the message names the file or spec."""


@runtime_checkable
class Policy(Protocol):
    """What :func:`baselines.evaluate.evaluate` needs from an entry."""

    name: str
    """Label in results and tables."""
    env_id: str
    """Gymnasium id the policy acts in."""
    env_kwargs: Mapping[str, Any]
    """Env settings of the policy (merged over the suite's; the suite's fixed keys win)."""

    def reset(self, seed: int | None) -> None:
        """Start of an episode; ``seed`` is the episode's env seed."""

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """The action for ``obs``."""


class ScriptedPolicy:
    """The paper's controller: ``FrogCrossFoothold-v0`` with a zero step residual."""

    env_id = FOOTHOLD_ID
    spec = "scripted"

    def __init__(self, name: str = "scripted") -> None:
        self.name = name
        self.env_kwargs: dict[str, Any] = {}

    def reset(self, seed: int | None) -> None:
        del seed

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        del obs
        return np.zeros(4, dtype=np.float32)


class BlindPolicy(ScriptedPolicy):
    """CPG trot with no planner: ``FrogCrossFoothold-v0``, ``planner_mode="blind"``, zero action."""

    spec = "blind"

    def __init__(self, name: str = "blind") -> None:
        super().__init__(name)
        self.env_kwargs = {"planner_mode": "blind"}


class RandomResidualPolicy:
    """Uniform step residuals in [-1, 1]^4 on ``FrogCrossFoothold-v0``, seeded per episode."""

    env_id = FOOTHOLD_ID
    spec = "random"

    def __init__(self, name: str = "random", seed: int = 0) -> None:
        self.name = name
        self.env_kwargs: dict[str, Any] = {}
        self._rng = np.random.default_rng(seed)

    def reset(self, seed: int | None) -> None:
        self._rng = np.random.default_rng(seed)

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        del obs
        return self._rng.uniform(-1.0, 1.0, size=4).astype(np.float32)


class SB3Policy:
    """A trained SB3 model acting in a plain gym env, with its VecNormalize statistics.

    The observation is normalised with ``vecnorm.normalize_obs`` (frozen statistics,
    ``training=False``) before ``model.predict(..., deterministic=True)``.
    """

    def __init__(
        self,
        model: Any,
        env_id: str,
        env_kwargs: Mapping[str, Any],
        vecnorm: Any | None = None,
        name: str = "sb3",
        spec: str | None = None,
        deterministic: bool = True,
    ) -> None:
        self.model, self.vecnorm = model, vecnorm
        self.env_id, self.env_kwargs = env_id, dict(env_kwargs)
        self.name, self.spec, self.deterministic = name, spec, deterministic

    def reset(self, seed: int | None) -> None:
        del seed

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        x = obs if self.vecnorm is None else self.vecnorm.normalize_obs(obs)
        action, _ = self.model.predict(x, deterministic=self.deterministic)
        return np.asarray(action, dtype=np.float32)


# --------------------------------------------------------------------------- loading


def _read_run_config(model_path: Path) -> dict[str, Any]:
    cfg_path = model_path.parent / RUN_CONFIG
    if not cfg_path.is_file():
        raise PolicyLoadError(
            f"{cfg_path}: run config missing next to the model {model_path} (it must hold "
            f"env_id, env_kwargs and normalize)"
        )
    try:
        cfg = json.loads(cfg_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise PolicyLoadError(f"{cfg_path}: unreadable run config: {err}") from err
    if not isinstance(cfg, dict):
        raise PolicyLoadError(f"{cfg_path}: run config must be a JSON object")
    if not isinstance(cfg.get("env_id"), str):
        raise PolicyLoadError(f"{cfg_path}: 'env_id' (a gymnasium id string) is missing")
    if not isinstance(cfg.get("env_kwargs", {}), dict):
        raise PolicyLoadError(f"{cfg_path}: 'env_kwargs' must be a JSON object")
    if not isinstance(cfg.get("normalize"), bool):
        raise PolicyLoadError(f"{cfg_path}: 'normalize' (true/false) is missing")
    return cfg


def _describe(space: Any) -> str:
    """A short description of a space: ``Box(103,) float32`` rather than its bounds."""
    shape, dtype = getattr(space, "shape", None), getattr(space, "dtype", None)
    if shape is not None and dtype is not None:
        return f"{type(space).__name__}{tuple(shape)} {dtype}"
    return str(space)


def _spaces_match(a: Any, b: Any) -> bool:
    try:
        return bool(a == b)
    except Exception:  # exotic spaces: treat as different
        return False


def load_sb3(path: str | Path, name: str | None = None) -> SB3Policy:
    """Load a PPO model ``.zip`` with its run folder's config and VecNormalize statistics.

    Refuses, with a :class:`PolicyLoadError` naming the file: a missing model, a corrupt or
    unreadable zip, a missing or bad ``config.json``, a missing ``vecnormalize.pkl`` when the
    run was trained with normalisation, and observation/action spaces that differ from the
    env's.
    """
    import gymnasium as gym
    from stable_baselines3 import PPO

    import frog_env  # noqa: F401  (registers the ids)

    model_path = Path(path)
    if not model_path.is_file():
        raise PolicyLoadError(f"{model_path}: model file not found")
    cfg = _read_run_config(model_path)
    env_id, env_kwargs = cfg["env_id"], dict(cfg.get("env_kwargs", {}))
    vn_path = model_path.parent / VECNORMALIZE
    if cfg["normalize"] and not vn_path.is_file():
        raise PolicyLoadError(
            f"{vn_path}: missing; the model {model_path} was trained with VecNormalize "
            f"(normalize=true in {model_path.parent / RUN_CONFIG}) and cannot run without "
            f"its statistics"
        )
    # Schedules are not needed to act, and may not unpickle across versions.
    custom = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
    try:
        model = PPO.load(model_path, device="cpu", custom_objects=custom)
    except Exception as err:  # zip, pickle, torch errors alike
        raise PolicyLoadError(
            f"{model_path}: cannot load the SB3 PPO model ({type(err).__name__}: {err})"
        ) from err
    try:
        env = gym.make(env_id, **env_kwargs)
    except Exception as err:
        raise PolicyLoadError(
            f"{model_path.parent / RUN_CONFIG}: cannot make env {env_id!r} with its "
            f"env_kwargs ({type(err).__name__}: {err})"
        ) from err
    try:
        for kind in ("observation_space", "action_space"):
            ours, theirs = getattr(env, kind), getattr(model, kind)
            if not _spaces_match(ours, theirs):
                a, b = _describe(theirs), _describe(ours)
                if a == b:  # same shape and dtype: the bounds differ, show them
                    a, b = str(theirs), str(ours)
                raise PolicyLoadError(
                    f"{model_path}: the model's {kind} {a} does not match {env_id}'s {b} "
                    f"(env_id from {model_path.parent / RUN_CONFIG})"
                )
        vecnorm = _load_vecnormalize(vn_path, env) if cfg["normalize"] else None
    finally:
        env.close()
    label = name or cfg.get("name") or model_path.parent.name or model_path.stem
    return SB3Policy(model, env_id, env_kwargs, vecnorm, name=str(label), spec=str(model_path))


def _load_vecnormalize(path: Path, env: Any) -> Any:
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    try:
        vecnorm = VecNormalize.load(str(path), DummyVecEnv([lambda: env]))
    except Exception as err:  # pickle errors, space mismatch
        raise PolicyLoadError(
            f"{path}: cannot load the VecNormalize statistics ({type(err).__name__}: {err})"
        ) from err
    vecnorm.training = False
    vecnorm.norm_reward = False
    return vecnorm


def load_class(spec: str, name: str | None = None) -> Policy:
    """``"package.module:ClassName"``: import, construct with no arguments, check the protocol."""
    module_name, _, class_name = spec.partition(":")
    if not module_name or not class_name:
        raise PolicyLoadError(f"{spec!r}: expected 'package.module:ClassName'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise PolicyLoadError(f"{spec!r}: cannot import module {module_name!r}: {err}") from err
    cls = getattr(module, class_name, None)
    if cls is None or not callable(cls):
        raise PolicyLoadError(f"{spec!r}: module {module_name!r} has no class {class_name!r}")
    try:
        policy = cls()
    except Exception as err:
        raise PolicyLoadError(f"{spec!r}: {class_name}() failed: {err}") from err
    missing = [a for a in ("env_id", "reset", "act") if not hasattr(policy, a)]
    if missing:
        raise PolicyLoadError(f"{spec!r}: the policy lacks {', '.join(missing)} (see Policy)")
    if not hasattr(policy, "env_kwargs"):
        policy.env_kwargs = {}
    if name is not None or not isinstance(getattr(policy, "name", None), str):
        policy.name = name or class_name
    if getattr(policy, "spec", None) is None:
        policy.spec = spec
    return policy


def load_policy(spec: str, name: str | None = None) -> Policy:
    """A policy from a spec (see the module docstring), optionally renamed ``name``."""
    if spec in BUILTIN:
        cls = {"scripted": ScriptedPolicy, "blind": BlindPolicy, "random": RandomResidualPolicy}
        return cls[spec](name or spec)
    path = Path(spec)
    if spec.endswith(".zip") or path.is_file():
        return load_sb3(path, name)
    if ":" in spec:
        return load_class(spec, name)
    raise PolicyLoadError(
        f"{spec!r}: unknown policy; expected one of {', '.join(BUILTIN)}, a model .zip path, "
        f"or 'package.module:ClassName'"
    )


def policy_spec(policy: Policy) -> str | None:
    """The spec that rebuilds ``policy`` with :func:`load_policy` (None if unknown)."""
    spec = getattr(policy, "spec", None)
    return spec if isinstance(spec, str) else None


__all__ = [
    "AMPLITUDE_ID",
    "BUILTIN",
    "CROSS_ID",
    "FOOTHOLD_ID",
    "RESIDUAL_IDS",
    "BlindPolicy",
    "Policy",
    "PolicyLoadError",
    "RandomResidualPolicy",
    "SB3Policy",
    "ScriptedPolicy",
    "load_class",
    "load_policy",
    "load_sb3",
    "policy_spec",
]
