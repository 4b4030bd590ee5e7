"""An SB3 ``VecEnv`` over the native vector env (:class:`frog_env.vector.FrogVectorEnv`).

SB3 resets an ended env inside the step that ended it: the adapter runs the vector env in
``AutoresetMode.SAME_STEP`` and unpacks its info arrays into SB3's list of dicts, with
``terminal_observation`` and ``TimeLimit.truncated`` as ``DummyVecEnv`` sets them, so that
it returns what ``DummyVecEnv`` over the same single envs returns (``tests/test_vec_sb3.py``).
Lives in ``train`` because ``frog_env`` must not import SB3.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from frog_env.vector import FrogVectorEnv

__all__ = ["FrogSb3VecEnv", "make_sb3_vec_env", "unpack_info"]

_FINAL_KEYS = ("final_obs", "final_info")


def _item(value: Any) -> Any:
    """One robot's entry of a packed info array as the single env gave it: numpy scalars of
    numeric arrays back to Python numbers, array rows copied, objects as they are."""
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, np.generic):
        return value.item()
    return value


def unpack_info(info: dict[str, Any], i: int, skip: Sequence[str] = ()) -> dict[str, Any]:
    """Robot ``i``'s info out of a Gymnasium vector info (the keys whose ``_key`` mask is set
    for it; nested vector infos unpacked too), leaving out the keys in ``skip``."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        mask = info.get(f"_{key}")
        if mask is None or key in skip or not mask[i]:
            continue
        out[key] = unpack_info(value, i) if isinstance(value, dict) else _item(value[i])
    return out


class FrogSb3VecEnv(VecEnv):
    """SB3's ``VecEnv`` API over a :class:`FrogVectorEnv` built with ``SAME_STEP`` autoreset.

    Seeds (``seed(s)``: robot i gets ``s + i``, as ``DummyVecEnv``) and options
    (``set_options``) apply at the next ``reset()`` only, as in SB3. Per-robot options may
    differ in ``layout`` only (the vector env shares every other reset option). Info values
    come back as the single env's: Python numbers, arrays, objects (a numpy scalar that a
    single env put in its info comes back as a Python number). ``env_is_wrapped`` is False
    for every wrapper: the robots are unwrapped envs (their TimeLimit is the vector env's).
    """

    def __init__(self, venv: FrogVectorEnv):
        if not isinstance(venv, FrogVectorEnv):
            raise TypeError(f"venv must be a FrogVectorEnv, got {type(venv).__name__}")
        if venv.autoreset_mode is not AutoresetMode.SAME_STEP:
            raise ValueError(
                f"venv autoreset_mode={venv.autoreset_mode.value!r}: SB3 needs "
                f"{AutoresetMode.SAME_STEP.value!r} (build it with make_sb3_vec_env)"
            )
        self.venv = venv
        self._actions: NDArray[Any] | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    # ---- SB3 API ------------------------------------------------------------------------------
    def _vector_options(self) -> dict[str, Any] | None:
        opts = self._options
        keys = sorted({k for o in opts for k in o})
        if not keys:
            return None
        out: dict[str, Any] = {}
        for key in keys:
            values = [o.get(key) for o in opts]
            if key == "layout":
                out[key] = values
            elif any(v is not values[0] and v != values[0] for v in values):
                raise ValueError(f"reset option {key!r} differs between robots: {values!r}")
            else:
                out[key] = values[0]
        return out

    def reset(self) -> VecEnvObs:
        obs, info = self.venv.reset(seed=list(self._seeds), options=self._vector_options())
        self.reset_infos = [unpack_info(info, i) for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async(actions)")
        actions, self._actions = self._actions, None
        obs, rewards, terminated, truncated, info = self.venv.step(actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = []
        for i in range(self.num_envs):
            if dones[i]:
                step_info = unpack_info(info["final_info"], i)
                step_info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                step_info["terminal_observation"] = info["final_obs"][i]
                self.reset_infos[i] = unpack_info(info, i, skip=_FINAL_KEYS)
            else:
                step_info = unpack_info(info, i)
                step_info["TimeLimit.truncated"] = False
            infos.append(step_info)
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return list(self.venv.render())

    def _robots(self, indices: VecEnvIndices) -> list[gym.Env]:
        picked: Iterable[int] = self._get_indices(indices)
        return [self.venv.robot(i) for i in picked]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(env, attr_name) for env in self._robots(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for env in self._robots(indices):
            setattr(env, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        return [
            getattr(env, method_name)(*method_args, **method_kwargs)
            for env in self._robots(indices)
        ]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [False for _ in self._robots(indices)]


def make_sb3_vec_env(env_id: str, n_envs: int, **env_kwargs: Any) -> FrogSb3VecEnv:
    """``n_envs`` robots of ``env_id`` (one kwargs set for all) as an SB3 ``VecEnv``."""
    venv = gym.make_vec(
        env_id,
        num_envs=n_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
        **env_kwargs,
    )
    if not isinstance(venv, FrogVectorEnv):
        raise ValueError(f"env_id={env_id!r} has no frog_env vector env")
    return FrogSb3VecEnv(venv)
