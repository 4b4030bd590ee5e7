"""What acts in an evaluation: the :class:`Policy` protocol, the built-in entries, loaders.

A policy names the env it runs on (``env_id``, ``env_kwargs``: merged over the suite's env
settings, except the ones the suite fixes: terrain, perception, ``terminate_on_violation``),
is reset with the episode's seed, and maps an observation to an action.

:func:`load_policy` accepts:

* ``"scripted"``: the paper's controller, ``FrogCrossFoothold-v0`` with a zero residual;
* ``"blind"``: the same env with ``planner_mode="blind"`` (CPG trot, no planner);
* ``"random"``: uniform residuals in [-1, 1]^4 on ``FrogCrossFoothold-v0``, seeded per episode;
* a trained SB3 model (PPO, or SAC/TD3 of ``train.sac``/``train.td3``): the path of its
  ``model.zip``, ``policy.json`` or run folder, which holds ``config.json`` (``env_id``,
  ``env_kwargs``, ``normalize``, ``algo``) and the safe form of
  :mod:`baselines.model_io` (``policy.json``, ``policy.pt`` and, if ``normalize`` is true,
  ``vecnormalize.npz``). Nothing is unpickled: SB3's own ``model.zip`` and
  ``vecnormalize.pkl`` alone are refused unless ``trust_pickle=True`` (see :func:`load_sb3`);
* an rl-zoo3 run (``logs/ppo/<env>_<n>/`` of ``python -m rl_zoo3.train``), its final model
  zip or ``best_model.zip``: env and normalisation from its ``args.yml``/``config.yml``
  (plain data only), pickles refused likewise until ``model_io convert`` writes the safe form;
* ``"package.module:ClassName"``: a user's policy class, constructed with no arguments.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from baselines import model_io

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
    """A trained SB3 policy acting in a plain gym env, with its VecNormalize statistics.

    ``model``: an ``ActorCriticPolicy`` or SAC/TD3 actor rebuilt from the safe form, or an
    unpickled SB3 model (``trust_pickle``); ``vecnorm``: :class:`baselines.model_io.NormStats`
    or a VecNormalize.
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


def _read_run_config(folder: Path, model_path: Path) -> dict[str, Any]:
    cfg_path = folder / RUN_CONFIG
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


@dataclass(frozen=True)
class _RunFiles:
    """Where one trained model's files are.

    ``spec``: the path as given; ``safe``: the folder of ``config.json`` and the safe form
    (``policy.json``, ``policy.pt``, ``vecnormalize.npz``); ``zip_path``/``pkl_path``: SB3's
    pickles; ``convert``: the folder ``python -m baselines.model_io convert`` takes;
    ``cfg_path``/``env_source``: the files ``normalize`` and ``env_id`` were read from.
    """

    spec: Path
    safe: Path
    zip_path: Path
    pkl_path: Path
    convert: Path
    cfg_path: Path
    env_source: Path


def _model_folder(path: Path) -> tuple[Path, Path]:
    """``(folder, zip)`` of a model spec: a ``.zip``, a ``policy.json`` or a run folder."""
    if path.is_dir():
        return path, path / model_io.SB3_MODEL
    if path.name == model_io.POLICY_JSON:
        return path.parent, path.parent / model_io.SB3_MODEL
    return path.parent, path


def _run_files(model_path: Path) -> _RunFiles:
    """The files of a run folder of ``train.ppo`` (or of :func:`model_io.export_policy`)."""
    folder, zip_path = _model_folder(model_path)
    cfg_path = folder / RUN_CONFIG
    pkl_path = folder / VECNORMALIZE
    return _RunFiles(model_path, folder, zip_path, pkl_path, folder, cfg_path, cfg_path)


def _zoo_files(model_path: Path, zoo: model_io.ZooModel, converted: bool) -> _RunFiles:
    """The files of an rl-zoo3 model: its config from the safe folder's ``config.json`` once
    converted, else from the zoo's ``config.yml`` (normalize) and ``args.yml`` (env id)."""
    cfg_path = zoo.safe_folder / RUN_CONFIG if converted else zoo.params / model_io.ZOO_CONFIG
    env_source = cfg_path if converted else zoo.params / model_io.ZOO_ARGS
    safe, pkl = zoo.safe_folder, zoo.vecnormalize
    return _RunFiles(model_path, safe, zoo.zip_path, pkl, zoo.run, cfg_path, env_source)


def _unsafe_refusal(pickle_path: Path, files: _RunFiles, safe_name: str) -> PolicyLoadError:
    return PolicyLoadError(
        f"{pickle_path}: only in SB3's pickle form (no {files.safe / safe_name}), and unpickling "
        f"runs any code the file holds; convert a run you trust once with `python -m "
        f"baselines.model_io convert {files.convert} --trust-pickle`, or pass --trust-pickle "
        f"(trust_pickle=True)"
    )


def _make_env(env_id: str, env_kwargs: Mapping[str, Any], cfg_path: Path) -> Any:
    import gymnasium as gym

    import frog_env  # noqa: F401  (registers the ids)

    try:
        return gym.make(env_id, **env_kwargs)
    except Exception as err:
        raise PolicyLoadError(
            f"{cfg_path}: cannot make env {env_id!r} with its env_kwargs "
            f"({type(err).__name__}: {err})"
        ) from err


def _check_spaces(
    env: Any, env_id: str, spaces: Mapping[str, Any], model_path: Path, source: str
) -> None:
    """PolicyLoadError naming ``model_path`` if a model space differs from the env's."""
    for kind, theirs in spaces.items():
        ours = getattr(env, kind)
        if not _spaces_match(ours, theirs):
            a, b = _describe(theirs), _describe(ours)
            if a == b:  # same shape and dtype: the bounds differ, show them
                a, b = str(theirs), str(ours)
            raise PolicyLoadError(
                f"{model_path}: the model's {kind} {a} does not match {env_id}'s {b} ({source})"
            )


def load_sb3(path: str | Path, name: str | None = None, *, trust_pickle: bool = False) -> SB3Policy:
    """A trained SB3 policy from its run folder, without unpickling anything by default.

    ``path``: the run's ``model.zip``, its ``policy.json`` or the folder; or an rl-zoo3 run
    (:class:`baselines.model_io.ZooModel`: the run folder, a model zip in it, or the safe form
    a conversion wrote). The folder's ``config.json`` (for an unconverted zoo run, its
    ``args.yml`` and ``config.yml``, read as plain data) gives ``env_id``, ``env_kwargs`` and
    ``normalize``. The policy is rebuilt from the safe form (:mod:`baselines.model_io`:
    ``policy.json``, ``policy.pt``, ``vecnormalize.npz``); SB3's model zip, if there, must
    hold the same weights (its ``policy.pth``, read with ``weights_only=True``). A model or
    statistics found only as a pickle (a bare model zip, ``vecnormalize.pkl``) are refused
    unless ``trust_pickle``.

    Refuses, with a :class:`PolicyLoadError` naming the file: a missing model, a corrupt or
    unreadable file, a missing or bad ``config.json`` (or zoo yml), missing statistics when
    the run was trained with normalisation, NaN or inf in a weight or statistic, and
    observation/action spaces that differ from the env's.
    """
    if not isinstance(trust_pickle, bool):
        raise TypeError(f"trust_pickle must be True or False, got {trust_pickle!r}")
    model_path = Path(path)
    if not model_path.exists():
        raise PolicyLoadError(f"{model_path}: model file not found")
    try:
        zoo = model_io.find_zoo_model(model_path)
    except model_io.ModelFileError as err:
        raise PolicyLoadError(str(err)) from None
    if zoo is not None:
        return _load_zoo(model_path, zoo, name, trust_pickle)
    files = _run_files(model_path)
    if model_path.is_dir() and not (files.cfg_path.is_file() or files.zip_path.is_file()):
        raise PolicyLoadError(
            f"{model_path}: not a run folder (no {RUN_CONFIG} of train.ppo, no "
            f"<env>/{model_io.ZOO_ARGS} of rl_zoo3.train)"
        )
    cfg = _read_run_config(files.safe, model_path)
    if (files.safe / model_io.POLICY_JSON).is_file():
        return _load_safe(files, cfg, name, trust_pickle)
    if not trust_pickle:
        raise _unsafe_refusal(files.zip_path, files, model_io.POLICY_JSON)
    return _load_pickled(files, cfg, name)


def _load_zoo(
    model_path: Path, zoo: model_io.ZooModel, name: str | None, trust_pickle: bool
) -> SB3Policy:
    """An rl-zoo3 model: its safe form if converted, else its pickles under ``trust_pickle``."""
    if (zoo.safe_folder / model_io.POLICY_JSON).is_file():
        files = _zoo_files(model_path, zoo, converted=True)
        return _load_safe(files, _read_run_config(zoo.safe_folder, model_path), name, trust_pickle)
    if not zoo.zip_path.is_file():
        raise PolicyLoadError(
            f"{zoo.zip_path}: model file not found (rl_zoo3.train saves it when training ends)"
        )
    try:
        cfg = model_io.zoo_run_config(zoo, model_io.read_zoo_config(zoo))
    except model_io.ModelFileError as err:
        raise PolicyLoadError(str(err)) from None
    files = _zoo_files(model_path, zoo, converted=False)
    if not trust_pickle:
        raise _unsafe_refusal(files.zip_path, files, model_io.POLICY_JSON)
    return _load_pickled(files, cfg, name)


def _label(name: str | None, cfg: Mapping[str, Any], folder: Path, model_path: Path) -> str:
    return str(name or cfg.get("name") or folder.name or model_path.stem)


def _load_safe(
    files: _RunFiles, cfg: Mapping[str, Any], name: str | None, trust_pickle: bool
) -> SB3Policy:
    """The safe form (no unpickling, except a ``vecnormalize.pkl`` under ``trust_pickle``)."""
    import torch

    env_id, env_kwargs = cfg["env_id"], dict(cfg.get("env_kwargs", {}))
    model_path, zip_path, folder = files.spec, files.zip_path, files.safe
    cfg_path, json_path = files.cfg_path, folder / model_io.POLICY_JSON
    weights_path = folder / model_io.POLICY_WEIGHTS
    npz_path, pkl_path = folder / model_io.VECNORMALIZE_NPZ, files.pkl_path
    try:
        pcfg = model_io.read_policy_config(json_path)
        if not cfg["normalize"] and pcfg.normalization is not None:
            raise PolicyLoadError(
                f"{json_path}: normalization {pcfg.normalization!r}, but {cfg_path} says "
                f"normalize=false"
            )
        if not weights_path.is_file():
            raise PolicyLoadError(f"{weights_path}: missing (named by {json_path})")
        state = model_io.load_weights(weights_path)
        if zip_path.is_file():  # of SAC/TD3, its actor (policy.pt holds no more)
            theirs = model_io.prediction_state(
                model_io.sb3_zip_weights(zip_path, pcfg.algorithm), pcfg.algorithm
            )
            same = theirs.keys() == state.keys() and all(
                torch.equal(theirs[k], state[k]) for k in state
            )
            if not same:
                raise PolicyLoadError(
                    f"{zip_path}: its policy weights differ from {weights_path} (the safe files "
                    f"are of another model: export or convert this one again)"
                )
        policy = model_io.build_policy(pcfg, state, weights_path)
        vecnorm: Any = None
        if cfg["normalize"] and pcfg.normalization is None and npz_path.is_file():
            raise PolicyLoadError(
                f"{json_path}: normalization null, but {cfg_path} says normalize=true and "
                f"{npz_path} exists (from another export?)"
            )
        if cfg["normalize"]:
            if npz_path.is_file():
                vecnorm = model_io.load_norm_stats(npz_path, pcfg.observation_space.shape)
            elif pkl_path.is_file() and not trust_pickle:
                raise _unsafe_refusal(pkl_path, files, model_io.VECNORMALIZE_NPZ)
            elif not pkl_path.is_file():
                raise PolicyLoadError(
                    f"{npz_path}: missing; the model {model_path} was trained with "
                    f"VecNormalize (normalize=true in {cfg_path}) and cannot run without its "
                    f"statistics"
                )
    except model_io.ModelFileError as err:
        raise PolicyLoadError(str(err)) from err
    env = _make_env(env_id, env_kwargs, files.env_source)
    try:
        spaces = {"observation_space": policy.observation_space}
        spaces["action_space"] = policy.action_space
        _check_spaces(
            env, env_id, spaces, model_path, f"spaces from {json_path}, env_id from {cfg_path}"
        )
        if pcfg.env_id is not None and pcfg.env_id != env_id:  # same spaces, other env
            raise PolicyLoadError(
                f"{json_path}: env_id {pcfg.env_id!r} differs from {cfg_path}'s {env_id!r}"
            )
        if cfg["normalize"] and vecnorm is None:  # trusted pickle statistics
            vecnorm = _load_vecnormalize(pkl_path, env)
    finally:
        env.close()
    label = _label(name, cfg, folder, model_path)
    return SB3Policy(policy, env_id, env_kwargs, vecnorm, name=label, spec=str(model_path))


def _load_pickled(files: _RunFiles, cfg: Mapping[str, Any], name: str | None) -> SB3Policy:
    """SB3's own files, unpickled: only under ``trust_pickle``; the class is the run's
    ``algo`` (:func:`baselines.model_io.run_algorithm`)."""
    env_id, env_kwargs = cfg["env_id"], dict(cfg.get("env_kwargs", {}))
    model_path, zip_path, vn_path = files.spec, files.zip_path, files.pkl_path
    if not zip_path.is_file():
        raise PolicyLoadError(f"{zip_path}: model file not found")
    if cfg["normalize"] and not vn_path.is_file():
        raise PolicyLoadError(
            f"{vn_path}: missing; the model {model_path} was trained with VecNormalize "
            f"(normalize=true in {files.cfg_path}) and cannot run without its statistics"
        )
    try:
        algorithm = model_io.run_algorithm(cfg, files.cfg_path)
        model, _ = model_io.load_trusted_sb3(zip_path, None, algorithm)
        model_io.check_finite_weights(model.policy.state_dict(), zip_path)
    except model_io.ModelFileError as err:
        raise PolicyLoadError(str(err)) from err
    env = _make_env(env_id, env_kwargs, files.env_source)
    try:
        spaces = {"observation_space": model.observation_space}
        spaces["action_space"] = model.action_space
        _check_spaces(env, env_id, spaces, model_path, f"env_id from {files.env_source}")
        vecnorm = _load_vecnormalize(vn_path, env) if cfg["normalize"] else None
    finally:
        env.close()
    label = _label(name, cfg, files.safe, model_path)
    return SB3Policy(model, env_id, env_kwargs, vecnorm, name=label, spec=str(model_path))


def _load_vecnormalize(path: Path, env: Any) -> Any:
    """A pickled VecNormalize (trusted), frozen, its statistics checked for NaN."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    try:
        vecnorm = VecNormalize.load(str(path), DummyVecEnv([lambda: env]))
    except Exception as err:  # pickle errors, space mismatch
        raise PolicyLoadError(
            f"{path}: cannot load the VecNormalize statistics ({type(err).__name__}: {err})"
        ) from err
    try:
        model_io.check_finite_stats(model_io.stats_from_vecnormalize(vecnorm), path)
    except model_io.ModelFileError as err:
        raise PolicyLoadError(str(err)) from err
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


def load_policy(spec: str, name: str | None = None, *, trust_pickle: bool = False) -> Policy:
    """A policy from a spec (see the module docstring), optionally renamed ``name``.

    ``trust_pickle``: let a trained model found only in SB3's pickle form be unpickled
    (:func:`load_sb3`); it has no effect on the other kinds of spec.
    """
    if not isinstance(trust_pickle, bool):
        raise TypeError(f"trust_pickle must be True or False, got {trust_pickle!r}")
    if spec in BUILTIN:
        cls = {"scripted": ScriptedPolicy, "blind": BlindPolicy, "random": RandomResidualPolicy}
        return cls[spec](name or spec)
    path = Path(spec)
    if spec.endswith(".zip") or path.is_file() or path.is_dir():
        return load_sb3(path, name, trust_pickle=trust_pickle)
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
