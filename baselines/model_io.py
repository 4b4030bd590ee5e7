"""Trained policies in a form that loading can never turn into running code.

SB3's own files are pickles: ``model.zip``'s ``data`` entry holds cloudpickled objects (the
spaces, the policy class, the schedules) and ``vecnormalize.pkl`` is a whole pickled
``VecNormalize``; unpickling either runs whatever code the file's author put in it. This
module writes, beside them, a form read with plain parsers only:

=================== ========================================================================
``policy.json``      algorithm, policy class and the keyword arguments that rebuild it
                     (net_arch, activation name, ortho_init, log_std_init, ...), the
                     observation and action spaces (shape, dtype, bounds), the env id
``policy.pt``        what acting needs, read with ``torch.load(weights_only=True)``: PPO/A2C:
                     the policy's ``state_dict``; SAC/TD3: its actor's (``policy.actor``),
                     the critics and target networks left out
``vecnormalize.npz`` the VecNormalize statistics as arrays (obs and return running mean, var,
                     count; clip_obs, clip_reward, epsilon, gamma, norm_obs, norm_reward),
                     read with ``np.load(allow_pickle=False)``
=================== ========================================================================

:func:`export_policy` writes them (each file atomically, ``policy.json`` last);
:func:`baselines.policies.load_sb3` reads them. An old run folder that only holds SB3's files
is converted once, by someone who trusts where it came from::

    python -m baselines.model_io convert RUN_DIR --trust-pickle
"""

from __future__ import annotations

import argparse
import io
import json
import math
import pickle
import sys
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Final

import numpy as np
from numpy.typing import NDArray

from baselines.results_io import atomic_write_bytes, atomic_write_text

POLICY_JSON: Final = "policy.json"
POLICY_WEIGHTS: Final = "policy.pt"
VECNORMALIZE_NPZ: Final = "vecnormalize.npz"
SB3_MODEL: Final = "model.zip"
SB3_VECNORMALIZE: Final = "vecnormalize.pkl"
FORMAT: Final = "frog_env-policy/1"
"""``policy.json``'s ``format``: bumped when a field changes meaning."""
POLICY_CLASSES: Final = {
    "PPO": "ActorCriticPolicy",
    "A2C": "ActorCriticPolicy",
    "SAC": "SACPolicy",
    "TD3": "TD3Policy",
}
"""The SB3 algorithms this module exports and loads, and the policy class (SB3's
``MlpPolicy``) each one must have."""
ALGORITHMS: Final = tuple(POLICY_CLASSES)
ACTOR_ONLY: Final = ("SAC", "TD3")
"""Algorithms whose safe form holds only the actor (``policy.actor``): prediction reads
nothing else, and the loader rebuilds the actor alone (SB3's ``sac.policies.Actor`` or
``td3.policies.Actor``, whose ``predict`` squashes and rescales as the full policy does)."""
ACTIVATIONS: Final = (
    "Tanh",
    "ReLU",
    "ELU",
    "LeakyReLU",
    "GELU",
    "SiLU",
    "Mish",
    "SELU",
    "CELU",
    "Sigmoid",
    "Softplus",
    "Softsign",
    "ReLU6",
    "Hardtanh",
    "Identity",
)
"""``torch.nn`` activations a ``policy.json`` may name (looked up by name, nothing else)."""
POLICY_KWARGS: Final = (
    "net_arch",
    "activation_fn",
    "ortho_init",
    "log_std_init",
    "share_features_extractor",
    "normalize_images",
    "features_extractor_class",
)
"""The ``policy_kwargs`` of ``policy.json``: what rebuilding an ``ActorCriticPolicy`` needs."""
ACTOR_KWARGS: Final = ("net_arch", "activation_fn", "normalize_images", "features_extractor_class")
"""The ``policy_kwargs`` of a SAC/TD3 ``policy.json``: what rebuilding the actor needs
(``net_arch``: the actor's hidden layers)."""
TOP_KEYS: Final = (
    "format",
    "algorithm",
    "policy_class",
    "policy_kwargs",
    "observation_space",
    "action_space",
    "env_id",
    "weights",
    "normalization",
    "versions",
)
NPZ_SCALARS: Final = (
    "obs_count",
    "ret_mean",
    "ret_var",
    "ret_count",
    "clip_obs",
    "clip_reward",
    "epsilon",
    "gamma",
)
NPZ_FLAGS: Final = ("norm_obs", "norm_reward")


class ModelFileError(ValueError):
    """A model file that cannot be read or exported; the message names the file."""


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class BoxSpace:
    """A ``gymnasium.spaces.Box`` as plain data (bounds as float lists, +-inf allowed)."""

    shape: tuple[int, ...]
    dtype: str
    low: tuple[float, ...]
    high: tuple[float, ...]

    def to_gym(self) -> Any:
        from gymnasium import spaces

        low = np.array(self.low, dtype=np.float64).reshape(self.shape).astype(self.dtype)
        high = np.array(self.high, dtype=np.float64).reshape(self.shape).astype(self.dtype)
        return spaces.Box(low=low, high=high, shape=self.shape, dtype=np.dtype(self.dtype))


@dataclass(frozen=True)
class PolicyConfig:
    """What ``policy.json`` holds, checked."""

    algorithm: str
    policy_class: str
    policy_kwargs: Mapping[str, Any]
    observation_space: BoxSpace
    action_space: BoxSpace
    env_id: str | None
    weights: str
    normalization: str | None


@dataclass(frozen=True, eq=False)
class NormStats:
    """VecNormalize's frozen observation statistics, applied as SB3 applies them.

    ``normalize_obs`` is ``VecNormalize.normalize_obs``: clip((obs - mean) / sqrt(var + eps),
    -clip_obs, clip_obs) as float32, or the observation unchanged when ``norm_obs`` is false.
    """

    obs_mean: NDArray[np.float64] | None
    obs_var: NDArray[np.float64] | None
    obs_count: float | None
    ret_mean: float
    ret_var: float
    ret_count: float
    clip_obs: float
    clip_reward: float
    epsilon: float
    gamma: float
    norm_obs: bool
    norm_reward: bool
    training: ClassVar[bool] = False
    """Never updated while acting (VecNormalize's ``training=False``)."""

    def normalize_obs(self, obs: NDArray[Any]) -> NDArray[np.float32]:
        if not self.norm_obs:
            return np.array(obs, copy=True)
        assert self.obs_mean is not None and self.obs_var is not None
        x = (obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon)
        return np.clip(x, -self.clip_obs, self.clip_obs).astype(np.float32)


# --------------------------------------------------------------------------- export


def _bound(value: float, what: str) -> float | str:
    if math.isnan(value):
        raise ModelFileError(f"{what}: a bound is NaN")
    return value if math.isfinite(value) else ("inf" if value > 0 else "-inf")


def box_to_json(space: Any, what: str) -> dict[str, Any]:
    """A Box space as JSON data; ModelFileError for any other space."""
    from gymnasium import spaces

    if not isinstance(space, spaces.Box):
        raise ModelFileError(f"{what}: only Box spaces can be exported, got {space}")
    return {
        "type": "Box",
        "shape": [int(n) for n in space.shape],
        "dtype": str(space.dtype),
        "low": [_bound(float(v), what) for v in space.low.ravel()],
        "high": [_bound(float(v), what) for v in space.high.ravel()],
    }


def _sb3_policy_class(algorithm: str) -> type:
    """SB3's ``MlpPolicy`` class of ``algorithm`` (one of :data:`ALGORITHMS`)."""
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.sac.policies import SACPolicy
    from stable_baselines3.td3.policies import TD3Policy

    classes = {"ActorCriticPolicy": ActorCriticPolicy, "SACPolicy": SACPolicy}
    return {**classes, "TD3Policy": TD3Policy}[POLICY_CLASSES[algorithm]]


def algorithm_of(model: Any) -> str:
    """The SB3 algorithm ``model`` is (one of :data:`ALGORITHMS`; a subclass counts as its
    SB3 base, e.g. ``train.offpolicy.WarmSAC`` as SAC); ModelFileError for any other."""
    for cls in type(model).__mro__:
        if cls.__name__ in ALGORITHMS and cls.__module__.startswith("stable_baselines3."):
            return cls.__name__
    raise ModelFileError(f"model: {type(model).__name__} is not one of {', '.join(ALGORITHMS)}")


def _activation_name(act: Any, where: str) -> str:
    """The ``torch.nn`` name of an activation class (ModelFileError if not one of ours)."""
    import torch.nn as nn

    if not (
        isinstance(act, type) and act.__name__ in ACTIVATIONS and getattr(nn, act.__name__) is act
    ):
        raise ModelFileError(
            f"{where}: activation_fn {act!r} is not one of {', '.join(ACTIVATIONS)}"
        )
    return act.__name__


def _check_flatten_extractor(policy: Any) -> None:
    """ModelFileError unless the policy's features extractor is a plain FlattenExtractor."""
    from stable_baselines3.common.torch_layers import FlattenExtractor

    if policy.features_extractor_class is not FlattenExtractor or policy.features_extractor_kwargs:
        raise ModelFileError(
            f"policy: features_extractor_class {policy.features_extractor_class.__name__} "
            f"(kwargs {policy.features_extractor_kwargs}) is not FlattenExtractor without kwargs"
        )


def _policy_kwargs(policy: Any, algorithm: str) -> dict[str, Any]:
    """The ``policy_kwargs`` of ``policy.json`` for ``algorithm``'s policy, checked to be
    one this module rebuilds exactly (class, activation, extractor, no gSDE)."""
    expected = _sb3_policy_class(algorithm)
    if type(policy) is not expected:
        raise ModelFileError(
            f"policy: only SB3's {expected.__name__} (MlpPolicy) can be exported for "
            f"{algorithm}, got {type(policy).__name__}"
        )
    _check_flatten_extractor(policy)
    if algorithm in ACTOR_ONLY:
        return _actor_kwargs(policy.actor)
    act = _activation_name(policy.activation_fn, "policy")
    if policy.use_sde:
        raise ModelFileError("policy: use_sde=True (gSDE) policies are not supported")
    net_arch = policy.net_arch
    if isinstance(net_arch, dict):
        net_arch = {k: [int(n) for n in v] for k, v in net_arch.items()}
    else:
        net_arch = [int(n) for n in net_arch]
    return {
        "net_arch": net_arch,
        "activation_fn": act,
        "ortho_init": bool(policy.ortho_init),
        "log_std_init": float(policy.log_std_init),
        "share_features_extractor": bool(policy.share_features_extractor),
        "normalize_images": bool(policy.normalize_images),
        "features_extractor_class": "FlattenExtractor",
    }


def _actor_kwargs(actor: Any) -> dict[str, Any]:
    """The ``policy_kwargs`` that rebuild a SAC/TD3 actor (its own hidden layers)."""
    if getattr(actor, "use_sde", False):
        raise ModelFileError("policy: use_sde=True (gSDE) policies are not supported")
    return {
        "net_arch": [int(n) for n in actor.net_arch],
        "activation_fn": _activation_name(actor.activation_fn, "policy.actor"),
        "normalize_images": bool(actor.normalize_images),
        "features_extractor_class": "FlattenExtractor",
    }


def prediction_state(state: Mapping[str, Any], algorithm: str) -> dict[str, Any]:
    """The part of an SB3 policy's ``state_dict`` that acting needs, as ``policy.pt``
    holds it: all of it for PPO/A2C; for SAC/TD3 the actor's tensors (``actor.*``, the
    prefix removed; not ``actor_target``, the critics or their targets)."""
    if algorithm not in ACTOR_ONLY:
        return dict(state)
    return {k.removeprefix("actor."): v for k, v in state.items() if k.startswith("actor.")}


def stats_from_vecnormalize(vec_normalize: Any) -> NormStats:
    """The statistics of an SB3 ``VecNormalize`` (ModelFileError for dict observations)."""
    norm_obs = bool(vec_normalize.norm_obs)
    obs_mean = obs_var = obs_count = None
    if norm_obs:
        rms = vec_normalize.obs_rms
        if isinstance(rms, dict):
            raise ModelFileError("vec_normalize: dict observations are not supported")
        obs_mean = np.asarray(rms.mean, dtype=np.float64)
        obs_var = np.asarray(rms.var, dtype=np.float64)
        obs_count = float(rms.count)
    ret = vec_normalize.ret_rms
    return NormStats(
        obs_mean=obs_mean,
        obs_var=obs_var,
        obs_count=obs_count,
        ret_mean=float(np.asarray(ret.mean)),
        ret_var=float(np.asarray(ret.var)),
        ret_count=float(ret.count),
        clip_obs=float(vec_normalize.clip_obs),
        clip_reward=float(vec_normalize.clip_reward),
        epsilon=float(vec_normalize.epsilon),
        gamma=float(vec_normalize.gamma),
        norm_obs=norm_obs,
        norm_reward=bool(vec_normalize.norm_reward),
    )


def _npz_bytes(stats: NormStats) -> bytes:
    arrays: dict[str, NDArray[Any]] = {
        name: np.asarray(getattr(stats, name), dtype=np.float64) for name in NPZ_SCALARS
    }
    arrays.update({name: np.asarray(getattr(stats, name), dtype=np.bool_) for name in NPZ_FLAGS})
    if stats.norm_obs:
        arrays["obs_mean"] = np.asarray(stats.obs_mean, dtype=np.float64)
        arrays["obs_var"] = np.asarray(stats.obs_var, dtype=np.float64)
    else:
        del arrays["obs_count"]
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=False, **arrays)
    return buf.getvalue()


def export_policy(
    model: Any,
    folder: str | Path,
    vec_normalize: Any | None = None,
    *,
    env_id: str | None = None,
) -> list[Path]:
    """Write ``policy.pt``, ``vecnormalize.npz`` (if normalised) and ``policy.json`` to ``folder``.

    ``model``: an SB3 PPO/A2C/SAC/TD3 model with an ``MlpPolicy`` (of SAC and TD3 only the
    actor is written: :func:`prediction_state`); ``vec_normalize``: its
    ``VecNormalize`` (default: ``model.get_vec_normalize_env()``, None if it has none);
    ``env_id``: recorded in ``policy.json`` and checked against the run's ``config.json`` at
    load time. Each file is written atomically and ``policy.json`` last, so a folder holding
    it holds the rest. Returns the paths written.
    """
    import stable_baselines3 as sb3
    import torch

    algorithm = algorithm_of(model)
    if env_id is not None and not isinstance(env_id, str):
        raise TypeError(f"env_id must be a str or None, got {env_id!r}")
    policy = model.policy
    kwargs = _policy_kwargs(policy, algorithm)
    spaces = {
        "observation_space": box_to_json(policy.observation_space, "observation_space"),
        "action_space": box_to_json(policy.action_space, "action_space"),
    }
    if vec_normalize is None:
        vec_normalize = model.get_vec_normalize_env()
    out = Path(folder)
    written: list[Path] = []
    acting = prediction_state(policy.state_dict(), algorithm)
    state = {k: v.detach().cpu().clone() for k, v in acting.items()}
    check_finite_weights(state, "model.policy")
    buf = io.BytesIO()
    torch.save(state, buf)
    written.append(atomic_write_bytes(out / POLICY_WEIGHTS, buf.getvalue()))
    normalization = None
    if vec_normalize is not None:
        stats = stats_from_vecnormalize(vec_normalize)
        check_finite_stats(stats, "vec_normalize")
        written.append(atomic_write_bytes(out / VECNORMALIZE_NPZ, _npz_bytes(stats)))
        normalization = VECNORMALIZE_NPZ
    doc = {
        "format": FORMAT,
        "algorithm": algorithm,
        "policy_class": POLICY_CLASSES[algorithm],
        "policy_kwargs": kwargs,
        **spaces,
        "env_id": env_id,
        "weights": POLICY_WEIGHTS,
        "normalization": normalization,
        "versions": {"stable_baselines3": sb3.__version__, "torch": torch.__version__},
    }
    text = json.dumps(doc, indent=2, allow_nan=False) + "\n"
    written.append(atomic_write_text(out / POLICY_JSON, text))
    return written


# --------------------------------------------------------------------------- checks


def check_finite_weights(state: Mapping[str, Any], where: str | Path) -> None:
    """ModelFileError naming ``where`` and the first tensor holding NaN or inf."""
    import torch

    for name, tensor in state.items():
        if not isinstance(tensor, torch.Tensor):
            raise ModelFileError(
                f"{where}: entry {name!r} is a {type(tensor).__name__}, not a tensor"
            )
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            bad = "NaN" if bool(torch.isnan(tensor).any()) else "inf"
            raise ModelFileError(f"{where}: tensor {name!r} holds {bad}")


def check_finite_stats(stats: NormStats, where: str | Path) -> None:
    """ModelFileError naming ``where`` and the first statistic that is NaN, inf or out of range."""
    for name in ("obs_mean", "obs_var", *NPZ_SCALARS):
        value = getattr(stats, name)
        if value is None:
            continue
        arr = np.asarray(value, dtype=np.float64)
        if not np.isfinite(arr).all():
            bad = "NaN" if np.isnan(arr).any() else "inf"
            raise ModelFileError(f"{where}: array {name!r} holds {bad}")
    for name in ("obs_var", "ret_var", "epsilon"):
        value = getattr(stats, name)
        if value is not None and (np.asarray(value) < 0).any():
            raise ModelFileError(f"{where}: array {name!r} holds negative values")
    for name in ("obs_count", "ret_count", "clip_obs"):
        value = getattr(stats, name)
        if value is not None and not value > 0:
            raise ModelFileError(f"{where}: {name} must be > 0, got {value}")


# --------------------------------------------------------------------------- reading


def _require(cond: bool, path: Path, msg: str) -> None:
    if not cond:
        raise ModelFileError(f"{path}: {msg}")


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _read_bound(v: Any, path: Path, where: str) -> float:
    if _is_number(v):
        return float(v)
    _require(v in ("inf", "-inf"), path, f"{where}: bound {v!r} is not a number, 'inf' or '-inf'")
    return math.inf if v == "inf" else -math.inf


def _read_box(doc: Any, path: Path, key: str) -> BoxSpace:
    _require(isinstance(doc, dict), path, f"{key!r} must be a JSON object")
    keys = {"type", "shape", "dtype", "low", "high"}
    _require(set(doc) == keys, path, f"{key!r} must have exactly the keys {sorted(keys)}")
    _require(doc["type"] == "Box", path, f"{key}.type {doc['type']!r} is not 'Box'")
    shape = doc["shape"]
    ok = isinstance(shape, list) and all(_is_int(n) and n > 0 for n in shape)
    _require(ok, path, f"{key}.shape {shape!r} is not a list of positive ints")
    _require(
        doc["dtype"] in ("float32", "float64"), path, f"{key}.dtype {doc['dtype']!r} not float"
    )
    size = math.prod(shape)
    bounds = []
    for side in ("low", "high"):
        values = doc[side]
        ok = isinstance(values, list) and len(values) == size
        _require(ok, path, f"{key}.{side} must be a list of {size} bounds")
        bounds.append(tuple(_read_bound(v, path, f"{key}.{side}") for v in values))
    return BoxSpace(tuple(shape), doc["dtype"], bounds[0], bounds[1])


def _layers(v: Any) -> bool:
    """A list of positive layer sizes."""
    return isinstance(v, list) and all(_is_int(n) and n > 0 for n in v)


def _read_shared_kwargs(doc: Any, path: Path, keys: Sequence[str]) -> None:
    """Checks of the ``policy_kwargs`` keys every policy class has: exactly ``keys``, a
    known activation, ``normalize_images`` a bool, the FlattenExtractor."""
    _require(isinstance(doc, dict), path, "'policy_kwargs' must be a JSON object")
    _require(
        set(doc) == set(keys),
        path,
        f"'policy_kwargs' must have exactly the keys {', '.join(keys)}",
    )
    act = doc["activation_fn"]
    _require(
        act in ACTIVATIONS,
        path,
        f"policy_kwargs.activation_fn {act!r} is not one of {', '.join(ACTIVATIONS)}",
    )
    _require(
        isinstance(doc["normalize_images"], bool),
        path,
        f"policy_kwargs.normalize_images {doc['normalize_images']!r} is not true/false",
    )
    fec = doc["features_extractor_class"]
    _require(
        fec == "FlattenExtractor",
        path,
        f"policy_kwargs.features_extractor_class {fec!r} is not 'FlattenExtractor'",
    )


def _read_policy_kwargs(doc: Any, path: Path) -> dict[str, Any]:
    """An ``ActorCriticPolicy``'s ``policy_kwargs``, checked."""
    _read_shared_kwargs(doc, path, POLICY_KWARGS)
    arch = doc["net_arch"]
    ok = _layers(arch) or (isinstance(arch, dict) and set(arch) == {"pi", "vf"})
    ok = ok and (not isinstance(arch, dict) or all(_layers(v) for v in arch.values()))
    _require(
        ok, path, f"policy_kwargs.net_arch {arch!r} is not [ints] or {{'pi': [...], 'vf': [...]}}"
    )
    for name in ("ortho_init", "share_features_extractor"):
        _require(
            isinstance(doc[name], bool),
            path,
            f"policy_kwargs.{name} {doc[name]!r} is not true/false",
        )
    lsi = doc["log_std_init"]
    _require(
        _is_number(lsi) and math.isfinite(lsi),
        path,
        f"policy_kwargs.log_std_init {lsi!r} is not a finite number",
    )
    return dict(doc)


def _read_actor_kwargs(doc: Any, path: Path) -> dict[str, Any]:
    """A SAC/TD3 actor's ``policy_kwargs`` (:data:`ACTOR_KWARGS`), checked."""
    _read_shared_kwargs(doc, path, ACTOR_KWARGS)
    arch = doc["net_arch"]
    _require(_layers(arch), path, f"policy_kwargs.net_arch {arch!r} is not a list of ints > 0")
    return dict(doc)


def read_policy_config(path: str | Path) -> PolicyConfig:
    """``policy.json`` parsed and checked (ModelFileError naming the file and the field)."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ModelFileError(f"{path}: unreadable policy config: {err}") from err
    _require(isinstance(doc, dict), path, "policy config must be a JSON object")
    _require(
        set(doc) == set(TOP_KEYS),
        path,
        f"policy config must have exactly the keys {', '.join(TOP_KEYS)}",
    )
    _require(doc["format"] == FORMAT, path, f"format {doc['format']!r} is not {FORMAT!r}")
    algorithm = doc["algorithm"]
    _require(
        isinstance(algorithm, str) and algorithm in ALGORITHMS,
        path,
        f"algorithm {algorithm!r} is not one of {', '.join(ALGORITHMS)}",
    )
    _require(
        doc["policy_class"] == POLICY_CLASSES[algorithm],
        path,
        f"policy_class {doc['policy_class']!r} is not {POLICY_CLASSES[algorithm]!r} "
        f"(the policy of {algorithm})",
    )
    env_id = doc["env_id"]
    _require(
        env_id is None or isinstance(env_id, str),
        path,
        f"env_id {env_id!r} is not a string or null",
    )
    _require(
        doc["weights"] == POLICY_WEIGHTS,
        path,
        f"weights {doc['weights']!r} is not {POLICY_WEIGHTS!r}",
    )
    norm = doc["normalization"]
    _require(
        norm in (None, VECNORMALIZE_NPZ),
        path,
        f"normalization {norm!r} is not null or {VECNORMALIZE_NPZ!r}",
    )
    read_kwargs = _read_actor_kwargs if algorithm in ACTOR_ONLY else _read_policy_kwargs
    action_space = _read_box(doc["action_space"], path, "action_space")
    bounded = all(math.isfinite(v) for v in (*action_space.low, *action_space.high))
    _require(
        algorithm not in ACTOR_ONLY or bounded,
        path,
        f"action_space: {algorithm}'s actor squashes its actions into the bounds, which must "
        f"be finite",
    )
    return PolicyConfig(
        algorithm=algorithm,
        policy_class=doc["policy_class"],
        policy_kwargs=read_kwargs(doc["policy_kwargs"], path),
        observation_space=_read_box(doc["observation_space"], path, "observation_space"),
        action_space=action_space,
        env_id=env_id,
        weights=doc["weights"],
        normalization=norm,
    )


def load_weights(path: str | Path) -> dict[str, Any]:
    """A state dict read with ``torch.load(weights_only=True)``: tensors only, all finite."""
    import torch

    path = Path(path)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # the restricted unpickler refuses anything but tensors
        first = str(err).strip().splitlines()[0] if str(err).strip() else ""
        raise ModelFileError(
            f"{path}: cannot load the weights ({type(err).__name__}: {first})"
        ) from err
    _require(isinstance(state, dict), path, f"holds a {type(state).__name__}, not a state dict")
    check_finite_weights(state, path)
    return dict(state)


def sb3_zip_weights(path: str | Path, algorithm: str = "PPO") -> dict[str, Any]:
    """The policy state dict inside SB3's ``model.zip`` (its ``policy.pth`` entry), read with
    ``torch.load(weights_only=True)``; the zip's pickled ``data`` entry is never opened.
    ``algorithm`` only names the model in an error."""
    import torch

    path = Path(path)
    try:
        with zipfile.ZipFile(path) as archive, archive.open("policy.pth") as fh:
            state = torch.load(io.BytesIO(fh.read()), map_location="cpu", weights_only=True)
    except Exception as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else ""
        raise ModelFileError(
            f"{path}: cannot load the SB3 {algorithm} model ({type(err).__name__}: {first})"
        ) from err
    _require(isinstance(state, dict), path, "policy.pth is not a state dict")
    return dict(state)


def load_norm_stats(path: str | Path, obs_shape: Sequence[int]) -> NormStats:
    """``vecnormalize.npz`` read with ``allow_pickle=False``, checked against ``obs_shape``."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except Exception as err:
        raise ModelFileError(
            f"{path}: cannot load the normalisation statistics ({type(err).__name__}: {err})"
        ) from err
    for name in NPZ_FLAGS:
        ok = name in arrays and arrays[name].shape == () and arrays[name].dtype == np.bool_
        _require(ok, path, f"{name!r} must be a boolean scalar")
    norm_obs = bool(arrays["norm_obs"])
    expected = set(NPZ_SCALARS) | set(NPZ_FLAGS)
    expected = expected | {"obs_mean", "obs_var"} if norm_obs else expected - {"obs_count"}
    _require(
        set(arrays) == expected, path, f"must hold exactly the arrays {', '.join(sorted(expected))}"
    )
    for name in set(NPZ_SCALARS) & expected:
        arr = arrays[name]
        ok = arr.shape == () and arr.dtype.kind == "f"
        _require(ok, path, f"{name!r} must be a float scalar, got {arr.dtype} {arr.shape}")
    obs_mean = obs_var = None
    if norm_obs:
        for name in ("obs_mean", "obs_var"):
            arr = arrays[name]
            ok = arr.shape == tuple(obs_shape) and arr.dtype.kind == "f"
            _require(
                ok,
                path,
                f"{name!r} is {arr.dtype} {arr.shape}, expected floats of shape {tuple(obs_shape)}",
            )
        obs_mean = arrays["obs_mean"].astype(np.float64)
        obs_var = arrays["obs_var"].astype(np.float64)
    scalars = {n: float(arrays[n]) for n in NPZ_SCALARS if n in arrays}
    stats = NormStats(
        obs_mean=obs_mean,
        obs_var=obs_var,
        obs_count=scalars.get("obs_count"),
        ret_mean=scalars["ret_mean"],
        ret_var=scalars["ret_var"],
        ret_count=scalars["ret_count"],
        clip_obs=scalars["clip_obs"],
        clip_reward=scalars["clip_reward"],
        epsilon=scalars["epsilon"],
        gamma=scalars["gamma"],
        norm_obs=norm_obs,
        norm_reward=bool(arrays["norm_reward"]),
    )
    check_finite_stats(stats, path)
    return stats


def build_policy(config: PolicyConfig, state: Mapping[str, Any], weights_path: Path) -> Any:
    """The module that acts, rebuilt from ``config`` with the weights ``state`` (cpu, eval
    mode): an SB3 ``ActorCriticPolicy`` (PPO/A2C) or the SAC/TD3 actor; ModelFileError
    naming ``weights_path`` if a key or shape differs. Either one's ``predict`` gives the
    actions of the trained model's ``predict``."""
    import torch.nn as nn

    kw = dict(config.policy_kwargs)
    kw["activation_fn"] = getattr(nn, kw["activation_fn"])
    obs_space, action_space = config.observation_space.to_gym(), config.action_space.to_gym()
    if config.algorithm in ACTOR_ONLY:
        policy = _build_actor(config.algorithm, obs_space, action_space, kw)
    else:
        from stable_baselines3.common.policies import ActorCriticPolicy
        from stable_baselines3.common.torch_layers import FlattenExtractor

        kw["features_extractor_class"] = FlattenExtractor
        # the lr schedule is not needed to act
        policy = ActorCriticPolicy(obs_space, action_space, lambda _: 0.0, **kw)
    _load_exact(policy, state, weights_path)
    policy.set_training_mode(False)
    return policy


def _build_actor(algorithm: str, obs_space: Any, action_space: Any, kw: dict[str, Any]) -> Any:
    """SB3's SAC or TD3 actor (``sac.policies.Actor``, ``td3.policies.Actor``) with a
    FlattenExtractor, as SB3's ``MlpPolicy`` makes it (SAC without gSDE)."""
    from stable_baselines3.common.torch_layers import FlattenExtractor
    from stable_baselines3.sac.policies import Actor as SACActor
    from stable_baselines3.td3.policies import Actor as TD3Actor

    extractor = FlattenExtractor(obs_space)
    cls = SACActor if algorithm == "SAC" else TD3Actor
    return cls(
        obs_space,
        action_space,
        net_arch=list(kw["net_arch"]),
        features_extractor=extractor,
        features_dim=extractor.features_dim,
        activation_fn=kw["activation_fn"],
        normalize_images=kw["normalize_images"],
    )


def _load_exact(module: Any, state: Mapping[str, Any], weights_path: Path) -> None:
    """Load ``state`` into ``module`` when its keys and shapes are exactly the module's;
    ModelFileError naming ``weights_path`` and the first tensor that differs."""
    ours = module.state_dict()
    missing = [k for k in ours if k not in state]
    extra = [k for k in state if k not in ours]
    if missing:
        raise ModelFileError(
            f"{weights_path}: tensor {missing[0]!r} is missing (policy.json's net has it)"
        )
    if extra:
        raise ModelFileError(f"{weights_path}: tensor {extra[0]!r} is not in policy.json's net")
    for k, v in ours.items():
        got = tuple(state[k].shape)
        _require(
            got == tuple(v.shape),
            weights_path,
            f"tensor {k!r} has shape {got}, the net needs {tuple(v.shape)}",
        )
    module.load_state_dict(state, strict=True)


# --------------------------------------------------------------------------- rl-zoo3 runs


ZOO_ARGS: Final = "args.yml"
ZOO_CONFIG: Final = "config.yml"
ZOO_BEST: Final = "best_model.zip"
ZOO_ALGOS: Final = ("ppo",)
"""rl-zoo3 algorithms whose model this module loads (SB3 PPO, an ``ActorCriticPolicy``)."""
ZOO_WRAPPER_KEYS: Final = ("env_wrapper", "vec_env_wrapper", "frame_stack")
"""``config.yml`` keys that change what the policy observes: refused, not reproduced."""
YAML_ORDERED_DICT: Final = "tag:yaml.org,2002:python/object/apply:collections.OrderedDict"
YAML_TUPLE: Final = "tag:yaml.org,2002:python/tuple"
"""The only python tags read (as plain data) in rl-zoo3's yml files: ``yaml.dump`` writes
``args.yml`` and ``config.yml`` as OrderedDicts, and tuple values as python tuples."""


@dataclass(frozen=True)
class ZooModel:
    """One model of an rl-zoo3 run folder, as ``rl_zoo3.train`` lays it out.

    ``run``: ``logs/<algo>/<env_name>_<n>/``; ``env_name``: the env id with ``/`` as ``-``,
    the name of the params folder ``run/<env_name>/`` (``args.yml``, ``config.yml``,
    ``vecnormalize.pkl``); ``zip_path``: the final ``run/<env_name>.zip``, ``best_model.zip``
    or a checkpoint ``rl_model_<k>_steps.zip``, all acting with the params folder's statistics
    (as ``rl_zoo3.enjoy`` does). The safe form of the final model goes into ``run``, that of
    any other into ``run/<zip stem>/``.
    """

    run: Path
    env_name: str
    zip_path: Path

    @property
    def params(self) -> Path:
        return self.run / self.env_name

    @property
    def vecnormalize(self) -> Path:
        return self.params / SB3_VECNORMALIZE

    @property
    def is_final(self) -> bool:
        return self.zip_path.stem == self.env_name

    @property
    def safe_folder(self) -> Path:
        return self.run if self.is_final else self.run / self.zip_path.stem

    @property
    def label(self) -> str:
        return self.run.name if self.is_final else f"{self.run.name}/{self.zip_path.stem}"


@dataclass(frozen=True)
class ZooConfig:
    """What the training env of an rl-zoo3 run was, from its ``args.yml`` and ``config.yml``."""

    algo: str
    env_id: str
    env_kwargs: Mapping[str, Any]
    normalize: bool


class _YamlRefused(Exception):
    """A YAML node the zoo reader will not construct (a python tag, a bad OrderedDict)."""

    def __init__(self, node: Any, what: str) -> None:
        super().__init__(f"{what} at line {node.start_mark.line + 1}")


def _yaml_loader() -> type:
    """``yaml.SafeLoader`` plus rl-zoo3's OrderedDict and tuple tags, built as plain data
    (nothing is imported or called); any other tag raises :class:`_YamlRefused`."""
    import yaml

    class ZooLoader(yaml.SafeLoader):
        pass

    def ordered_dict(loader: Any, node: Any) -> dict[Any, Any]:
        args = loader.construct_sequence(node, deep=True) if node.id == "sequence" else None
        pairs = args[0] if isinstance(args, list) and len(args) == 1 else None
        ok = isinstance(pairs, list) and all(isinstance(p, list) and len(p) == 2 for p in pairs)
        if not ok:
            raise _YamlRefused(node, f"tag {node.tag!r} not holding a list of [key, value] pairs")
        keys = [p[0] for p in pairs]
        if len(set(map(repr, keys))) != len(keys):
            raise _YamlRefused(node, f"tag {node.tag!r} with a repeated key")
        return dict(pairs)

    def as_tuple(loader: Any, node: Any) -> tuple[Any, ...]:
        return tuple(loader.construct_sequence(node, deep=True))

    def refuse(loader: Any, node: Any) -> None:
        raise _YamlRefused(node, f"refused the tag {node.tag!r} (only plain data is read)")

    ZooLoader.add_constructor(YAML_ORDERED_DICT, ordered_dict)
    ZooLoader.add_constructor(YAML_TUPLE, as_tuple)
    ZooLoader.add_constructor(None, refuse)
    return ZooLoader


def read_zoo_yaml(path: str | Path) -> dict[str, Any]:
    """An rl-zoo3 ``args.yml``/``config.yml`` as a dict, read without running anything.

    ``yaml.safe_load`` semantics, plus the two tags ``yaml.dump`` writes for plain data
    (``OrderedDict`` -> dict, tuple); any other tag (``!!python/object``, ``!!python/name``,
    ...) is a ModelFileError naming the file, the tag and its line.
    """
    path = Path(path)
    try:
        import yaml
    except ImportError as err:
        raise ModelFileError(f"{path}: reading it needs PyYAML (the zoo extra)") from err
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ModelFileError(f"{path}: unreadable ({type(err).__name__}: {err})") from err
    try:
        doc = yaml.load(text, Loader=_yaml_loader())  # a SafeLoader subclass
    except _YamlRefused as err:
        raise ModelFileError(f"{path}: {err}") from None
    except yaml.YAMLError as err:
        raise ModelFileError(f"{path}: not valid YAML ({' '.join(str(err).split())})") from None
    _require(isinstance(doc, dict), path, f"holds a {type(doc).__name__}, not a mapping")
    return doc


def zoo_params_folder(folder: Path) -> Path | None:
    """``folder/<env_name>/`` if ``folder`` is an rl-zoo3 run (a subfolder holding
    ``args.yml``), else None; ModelFileError if several subfolders hold one."""
    if not folder.is_dir():
        return None
    found = sorted(p for p in folder.iterdir() if p.is_dir() and (p / ZOO_ARGS).is_file())
    if len(found) > 1:
        names = ", ".join(p.name for p in found)
        raise ModelFileError(f"{folder}: several rl-zoo3 params folders ({names}), expected one")
    return found[0] if found else None


def find_zoo_model(path: str | Path) -> ZooModel | None:
    """The rl-zoo3 model ``path`` names, or None if it is not in an rl-zoo3 run.

    Accepted: the run folder (its final model), its params folder, a model zip of the run,
    and the safe form a conversion wrote (``run/best_model/`` or its ``policy.json``).
    """
    path = Path(path)
    if path.name == POLICY_JSON and path.is_file():
        return find_zoo_model(path.parent)
    if path.is_dir():
        params = zoo_params_folder(path)
        if params is not None:
            return ZooModel(path, params.name, path / f"{params.name}.zip")
        try:  # the folder may be one the run's conversion wrote, or its params folder
            params = zoo_params_folder(path.parent)
        except ModelFileError:  # a parent that is no zoo run is not this spec's concern
            return None
        if params is None:
            return None
        if path.resolve() == params.resolve():
            return ZooModel(path.parent, params.name, path.parent / f"{params.name}.zip")
        zip_path = path.parent / f"{path.name}.zip"
        return ZooModel(path.parent, params.name, zip_path) if zip_path.is_file() else None
    if path.suffix == ".zip":
        params = zoo_params_folder(path.parent)
        if params is not None:
            return ZooModel(path.parent, params.name, path)
    return None


def zoo_models(run: Path) -> list[ZooModel]:
    """The models ``rl_zoo3.train`` saved in ``run``: final, ``best_model.zip``, checkpoints."""
    params = zoo_params_folder(run)
    if params is None:
        return []
    names = [f"{params.name}.zip", ZOO_BEST]
    names += sorted(p.name for p in run.glob("rl_model_*_steps.zip"))
    return [ZooModel(run, params.name, run / n) for n in names if (run / n).is_file()]


def _env_name(env_id: str) -> str:
    """rl-zoo3's folder name of ``env_id`` (``huggingface_sb3.EnvironmentName``)."""
    name = env_id.replace("/", "-")
    return name.split(":")[1] if name.count(":") == 1 else name


def read_zoo_config(model: ZooModel) -> ZooConfig:
    """The training env of ``model``'s run, as ``rl_zoo3.train`` made it.

    ``args.yml``: ``algo`` (must be ppo) and ``env`` (the gym id); ``config.yml``:
    ``normalize`` (true, or a string/dict of VecNormalize kwargs, both meaning normalised)
    and ``env_kwargs``; without that key, ``args.yml``'s ``env_kwargs`` (the command line's).
    Wrapped observations (``env_wrapper``, ``vec_env_wrapper``, ``frame_stack``) are refused.
    """
    args_path, cfg_path = model.params / ZOO_ARGS, model.params / ZOO_CONFIG
    args = read_zoo_yaml(args_path)
    if not cfg_path.is_file():
        raise ModelFileError(f"{cfg_path}: missing (rl_zoo3.train writes it beside {ZOO_ARGS})")
    cfg = read_zoo_yaml(cfg_path)
    algo = args.get("algo")
    _require(algo in ZOO_ALGOS, args_path, f"algo {algo!r} is not one of {', '.join(ZOO_ALGOS)}")
    env_id = args.get("env")
    _require(
        isinstance(env_id, str) and bool(env_id),
        args_path,
        f"'env' (the gym id the run trained on) is missing or not a string: {env_id!r}",
    )
    _require(
        _env_name(env_id) == model.env_name,
        args_path,
        f"env {env_id!r} is not the env of the run's folder {model.params.name!r}",
    )
    for key in ZOO_WRAPPER_KEYS:
        _require(
            cfg.get(key) is None,
            cfg_path,
            f"{key}={cfg.get(key)!r}: the policy saw wrapped observations, which the benchmark's "
            f"evaluation does not reproduce",
        )
    env_kwargs = cfg["env_kwargs"] if "env_kwargs" in cfg else args.get("env_kwargs")
    env_kwargs = {} if env_kwargs is None else env_kwargs
    where = cfg_path if "env_kwargs" in cfg else args_path
    ok = isinstance(env_kwargs, dict) and all(isinstance(k, str) for k in env_kwargs)
    _require(ok, where, f"env_kwargs {env_kwargs!r} is not a mapping of names to values")
    normalize = cfg.get("normalize", False)
    _require(
        isinstance(normalize, bool | str | dict),
        cfg_path,
        f"normalize {normalize!r} is not true/false, a string or a mapping",
    )
    return ZooConfig(str(algo), env_id, dict(env_kwargs), normalize is not False)


def zoo_run_config(model: ZooModel, config: ZooConfig) -> dict[str, Any]:
    """The ``config.json`` of ``model``'s safe form: what :func:`baselines.policies.load_sb3`
    reads (``env_id``, ``env_kwargs``, ``normalize``), its label and where it came from."""
    return {
        "env_id": config.env_id,
        "env_kwargs": dict(config.env_kwargs),
        "normalize": config.normalize,
        "name": model.label,
        "rl_zoo3": {
            "algo": config.algo,
            "model": model.zip_path.name,
            "params": model.env_name,
        },
    }


RUN_ALGOS: Final = {"ppo": "PPO", "a2c": "A2C", "sac": "SAC", "td3": "TD3"}
"""A run's ``config.json`` ``algo`` (``train.<algo>``) -> the SB3 algorithm."""


def sb3_algorithm_class(algorithm: str) -> Any:
    """SB3's class of ``algorithm`` (one of :data:`ALGORITHMS`)."""
    import stable_baselines3 as sb3

    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm={algorithm!r} is not one of {', '.join(ALGORITHMS)}")
    return getattr(sb3, algorithm)


def run_algorithm(cfg: Mapping[str, Any], cfg_path: Path) -> str:
    """The SB3 algorithm of a run from its ``config.json``'s ``algo`` (PPO when absent, as
    in runs from before off-policy training); ModelFileError for any other value."""
    algo = cfg.get("algo", "ppo")
    _require(
        isinstance(algo, str) and algo in RUN_ALGOS,
        cfg_path,
        f"algo {algo!r} is not one of {', '.join(RUN_ALGOS)}",
    )
    return RUN_ALGOS[algo]


def load_trusted_sb3(
    zip_path: Path, vn_path: Path | None, algorithm: str = "PPO"
) -> tuple[Any, Any | None]:
    """SB3's ``algorithm`` ``model.zip`` and, if ``vn_path``, its pickled VecNormalize.
    UNPICKLES both: only for files the caller trusts (``--trust-pickle``)."""
    from stable_baselines3.common.vec_env import VecNormalize

    # Schedules are not needed to act, and may not unpickle across versions.
    custom = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
    try:
        model = sb3_algorithm_class(algorithm).load(zip_path, device="cpu", custom_objects=custom)
    except Exception as err:
        raise ModelFileError(
            f"{zip_path}: cannot load the SB3 {algorithm} model ({type(err).__name__}: {err})"
        ) from err
    if vn_path is None:
        return model, None
    try:
        with vn_path.open("rb") as fh:
            vec_normalize = pickle.load(fh)  # trusted by the caller (--trust-pickle)
    except Exception as err:
        raise ModelFileError(
            f"{vn_path}: cannot load the VecNormalize statistics ({type(err).__name__}: {err})"
        ) from err
    if not isinstance(vec_normalize, VecNormalize):
        raise ModelFileError(
            f"{vn_path}: holds a {type(vec_normalize).__name__}, not a VecNormalize"
        )
    return model, vec_normalize


def convert_zoo_model(model: ZooModel, config: ZooConfig) -> list[Path]:
    """Write the safe form of one rl-zoo3 model (``config.json`` first, ``policy.json``
    last) into ``model.safe_folder``. UNPICKLES the zip and ``vecnormalize.pkl``."""
    if config.normalize and not model.vecnormalize.is_file():
        raise ModelFileError(
            f"{model.vecnormalize}: missing (normalize in {model.params / ZOO_CONFIG})"
        )
    sb3_model, vec_normalize = load_trusted_sb3(
        model.zip_path, model.vecnormalize if config.normalize else None
    )
    try:
        text = json.dumps(zoo_run_config(model, config), indent=2, allow_nan=False) + "\n"
    except (TypeError, ValueError) as err:
        raise ModelFileError(
            f"{model.params / ZOO_CONFIG}: env_kwargs not expressible as JSON ({err})"
        ) from None
    written = [atomic_write_text(model.safe_folder / "config.json", text)]
    env_id = config.env_id
    return written + export_policy(sb3_model, model.safe_folder, vec_normalize, env_id=env_id)


# --------------------------------------------------------------------------- convert


def convert_folder(folder: str | Path) -> list[Path]:
    """Export the safe files of the SB3 model in ``folder`` (``model.zip``, and
    ``vecnormalize.pkl`` if present), of the algorithm its ``config.json`` names (``algo``:
    ppo, sac, td3; PPO without one). UNPICKLES both: only for a folder you trust."""
    folder = Path(folder)
    zip_path = folder / SB3_MODEL
    if not zip_path.is_file():
        raise ModelFileError(f"{zip_path}: model file not found")
    env_id, algorithm = None, "PPO"
    cfg_path = folder / "config.json"
    if cfg_path.is_file():
        try:
            cfg = json.loads(cfg_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            raise ModelFileError(f"{cfg_path}: unreadable run config: {err}") from err
        env_id = cfg.get("env_id") if isinstance(cfg, dict) else None
        if isinstance(cfg, dict):
            algorithm = run_algorithm(cfg, cfg_path)
        if isinstance(cfg, dict) and cfg.get("normalize") is True:
            if not (folder / SB3_VECNORMALIZE).is_file():
                raise ModelFileError(
                    f"{folder / SB3_VECNORMALIZE}: missing (normalize=true in {cfg_path})"
                )
    vn_path = folder / SB3_VECNORMALIZE
    model, vec_normalize = load_trusted_sb3(
        zip_path, vn_path if vn_path.is_file() else None, algorithm
    )
    return export_policy(
        model, folder, vec_normalize, env_id=env_id if isinstance(env_id, str) else None
    )


def model_folders(run_dir: Path) -> list[Path]:
    """``run_dir`` and its direct subfolders (``best/``) that hold an SB3 ``model.zip``."""
    candidates = [run_dir, *sorted(p for p in run_dir.iterdir() if p.is_dir())]
    return [p for p in candidates if (p / SB3_MODEL).is_file()]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m baselines.model_io",
        description="Convert trusted SB3 run folders to the safe form (policy.json, policy.pt, "
        "vecnormalize.npz), written beside SB3's files.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    conv = sub.add_parser("convert", help="write the safe files of a trusted run folder")
    conv.add_argument(
        "run_dir",
        type=Path,
        help="run folder of train.ppo, train.sac or train.td3 (its best/ checkpoint too) or "
        "of rl_zoo3.train "
        "(logs/ppo/<env>_<n>: its final, best_model and checkpoint models)",
    )
    conv.add_argument(
        "--trust-pickle",
        action="store_true",
        help="required: converting unpickles model.zip and vecnormalize.pkl, which runs any "
        "code they hold; pass it only for a folder you trust",
    )
    return parser


def _convert_zoo_run(run_dir: Path, parser: argparse.ArgumentParser) -> None:
    """Convert every model of an rl-zoo3 run (ModelFileError on the first that fails)."""
    models = zoo_models(run_dir)
    if not models:
        parser.error(f"run_dir={str(run_dir)!r}: an rl-zoo3 run without a saved model (.zip)")
    config = read_zoo_config(models[0])
    for model in models:
        written = convert_zoo_model(model, config)
        print(f"{model.zip_path}: wrote {', '.join(str(p) for p in written)}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    run_dir: Path = args.run_dir
    if not args.trust_pickle:
        parser.error(
            f"convert {str(run_dir)!r}: unpickles its model.zip and vecnormalize.pkl, which runs "
            f"any code they hold; pass --trust-pickle if you trust where the folder came from"
        )
    if not run_dir.is_dir():
        parser.error(f"run_dir={str(run_dir)!r} is not a directory")
    try:
        zoo = zoo_params_folder(run_dir)
        if zoo is not None:
            _convert_zoo_run(run_dir, parser)
            return 0
    except ModelFileError as err:
        parser.error(str(err))
    folders = model_folders(run_dir)
    if not folders:
        parser.error(f"run_dir={str(run_dir)!r}: no {SB3_MODEL} in it or its subfolders")
    for folder in folders:
        try:
            written = convert_folder(folder)
        except ModelFileError as err:
            parser.error(str(err))
        print(f"{folder}: wrote {', '.join(p.name for p in written)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
