"""Native Gymnasium vector envs of the frog_env ids: N robots behind one ``VectorEnv``.

``gym.make_vec("frog_env/FrogCrossFoothold-v0", num_envs=N,
vectorization_mode="vector_entry_point", **env_kwargs)`` (and the same for
``FrogCross-v0`` and ``FrogCrossAmplitude-v0``) returns a :class:`FrogVectorEnv`. Its
robots are N single envs behind the :class:`RobotBatch` calls: for the two controller ids
they step in lockstep with their CPG and joint-target work batched
(:class:`LockstepEnvs`, :mod:`frog_env.lockstep`), for ``FrogCross-v0`` one after another
(:class:`SingleEnvLoop`); each robot is its single env bit for bit (``docs/design.md``,
sections 6 and 7).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar, Protocol

import gymnasium as gym
import numpy as np
from gymnasium import error, spaces
from gymnasium.envs.registration import load_env_creator
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from frog_env.lockstep import run_together
from frog_env.terrain import Layout, load_layout

__all__ = [
    "FrogCrossAmplitudeVectorEnv",
    "FrogCrossFootholdVectorEnv",
    "FrogCrossVectorEnv",
    "FrogVectorEnv",
    "LockstepEnvs",
    "RobotBatch",
    "SingleEnvLoop",
]

_FROM_REGISTRY: Any = object()
"""Default of ``max_episode_steps``: the id's registered TimeLimit."""
_VECTOR_OPTIONS = ("layout", "reset_mask")
"""Reset options the vector env reads itself (any other goes to every robot as is)."""

Info = dict[str, Any]
StepBatch = tuple[
    NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], list[Info]
]
"""obs, rewards, terminated, truncated and the infos of the robots a batch call stepped."""
VectorStep = tuple[
    NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], Info
]


class RobotBatch(Protocol):
    """What :class:`FrogVectorEnv` asks of its robots: the seam where the batched pipeline goes.

    ``index`` is an increasing int array of robot numbers; results come back in its order.
    """

    single_observation_space: spaces.Box
    single_action_space: spaces.Box
    metadata: dict[str, Any]
    render_mode: str | None

    def reset(
        self, index: NDArray[np.intp], seeds: Sequence[int | None], options: Sequence[Info | None]
    ) -> tuple[NDArray[np.float32], list[Info]]: ...

    def step(self, index: NDArray[np.intp], actions: NDArray[Any]) -> StepBatch: ...

    def robot(self, i: int) -> gym.Env:  # for call/get_attr/set_attr
        ...

    def render(self) -> tuple[Any, ...]: ...

    def close(self) -> None: ...


class SingleEnvLoop:
    """N single envs of one id (unwrapped: no TimeLimit, the vector env counts steps), stepped
    in one Python loop; each robot is bit for bit the env ``gym.make`` builds."""

    def __init__(self, factory: Callable[[], gym.Env], num_envs: int):
        self.envs: list[gym.Env] = [factory() for _ in range(num_envs)]
        first = self.envs[0]
        for i, env in enumerate(self.envs[1:], 1):
            if env.observation_space != first.observation_space:
                raise RuntimeError(f"robot {i} has another observation space than robot 0")
            if env.action_space != first.action_space:
                raise RuntimeError(f"robot {i} has another action space than robot 0")
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.metadata = dict(first.metadata)
        self.render_mode = first.render_mode

    def reset(
        self, index: NDArray[np.intp], seeds: Sequence[int | None], options: Sequence[Info | None]
    ) -> tuple[NDArray[np.float32], list[Info]]:
        obs = np.empty((len(index), *self.single_observation_space.shape), np.float32)
        infos: list[Info] = []
        for k, i in enumerate(index.tolist()):
            obs[k], info = self.envs[i].reset(seed=seeds[k], options=options[k])
            infos.append(info)
        return obs, infos

    def step(self, index: NDArray[np.intp], actions: NDArray[Any]) -> StepBatch:
        obs = np.empty((len(index), *self.single_observation_space.shape), np.float32)
        rewards = np.zeros(len(index), np.float64)
        terminated = np.zeros(len(index), np.bool_)
        truncated = np.zeros(len(index), np.bool_)
        infos: list[Info] = []
        for k, result in enumerate(self._step_robots(index, actions)):
            obs[k], rewards[k], terminated[k], truncated[k], info = result
            infos.append(info)
        return obs, rewards, terminated, truncated, infos

    def _step_robots(self, index: NDArray[np.intp], actions: NDArray[Any]) -> list[Any]:
        """Each robot of ``index``'s ``env.step`` result, one after the other."""
        return [self.envs[i].step(actions[k]) for k, i in enumerate(index.tolist())]

    def robot(self, i: int) -> gym.Env:
        return self.envs[i]

    def render(self) -> tuple[Any, ...]:
        return tuple(env.render() for env in self.envs)

    def close(self) -> None:
        for env in self.envs:
            env.close()


class LockstepEnvs(SingleEnvLoop):
    """N single envs of a controller id stepped in lockstep: each robot runs its own env
    step (:meth:`step_requests`), and the CPG and joint-target work of all robots' control
    steps is served in one batched call per kind and round
    (:func:`frog_env.lockstep.run_together`). Each robot is still bit for bit the env
    ``gym.make`` builds; resets run robot by robot."""

    def _step_robots(self, index: NDArray[np.intp], actions: NDArray[Any]) -> list[Any]:
        """Each robot of ``index``'s step result, the robots stepped together."""
        robots = [self.envs[i] for i in index.tolist()]
        return run_together(
            [env.step_requests(actions[k]) for k, env in enumerate(robots)]  # type: ignore[attr-defined]
        )


def _robot_batch(creator: Callable[..., gym.Env], kwargs: Info, num_envs: int) -> RobotBatch:
    """:class:`LockstepEnvs` for env classes that can step in lockstep (``step_requests``:
    the controller ids), else :class:`SingleEnvLoop`."""
    batch = LockstepEnvs if callable(getattr(creator, "step_requests", None)) else SingleEnvLoop
    return batch(lambda: creator(**kwargs), num_envs)


def _count(name: str, value: Any, allow_none: bool = False) -> int | None:
    """``value`` as an int >= 1 (or None if ``allow_none``); one-line ValueError otherwise."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        extra = " or None" if allow_none else ""
        raise ValueError(f"{name}={value!r} must be an integer >= 1{extra}")
    return int(value)


def _seed(name: str, value: Any) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise ValueError(f"{name}={value!r} must be None or an integer >= 0")
    return int(value)


def _autoreset_mode(value: Any) -> AutoresetMode:
    if isinstance(value, AutoresetMode):
        return value
    names = [m.value for m in AutoresetMode]
    if isinstance(value, str) and value in names:
        return AutoresetMode(value)
    raise ValueError(f"autoreset_mode={value!r} must be an AutoresetMode or one of {names}")


def _layout(name: str, value: Any) -> Layout | None:
    """A reset layout (path, dict or Layout) loaded, or None (generated from the seed)."""
    if value is None:
        return None
    if isinstance(value, str | os.PathLike | Layout | Mapping):
        try:
            return load_layout(value)
        except ValueError as err:
            raise ValueError(f"{name}: {err}") from None
    raise ValueError(f"{name} must be a path, a dict, a Layout or None, got {value!r}")


class FrogVectorEnv(VectorEnv[NDArray[np.float32], NDArray[np.float32], NDArray[Any]]):
    r"""N robots of one frog_env id as a Gymnasium ``VectorEnv`` (subclasses fix the id).

    Built by ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point",
    **env_kwargs)`` or directly as ``FrogCrossFootholdVectorEnv(N, **env_kwargs)``. All robots
    share one set of env kwargs (Gymnasium's convention; a batched pipeline shares one
    model and one config), so suites whose kwargs differ (perception, perturbation) need one
    vector env each; layouts and seeds are per robot.

    Arguments besides the id's env kwargs (``make_vec`` passes them through as kwargs; it
    refuses ``vector_kwargs`` for a vector entry point):

    - ``num_envs``: robots, an integer >= 1;
    - ``max_episode_steps``: the TimeLimit applied to each robot, ``elapsed >= limit`` giving
      ``truncated`` exactly as the single id's TimeLimit wrapper does; default the id's
      registered limit (``make_vec`` passes it too), None for none;
    - ``autoreset_mode``: ``AutoresetMode.NEXT_STEP`` (default, as ``SyncVectorEnv``),
      ``SAME_STEP`` (what SB3 expects: :mod:`train.vec_sb3`) or ``DISABLED``; declared in
      ``metadata["autoreset_mode"]``.

    Semantics, the same as ``SyncVectorEnv`` over ``gym.make(id)`` robots:

    - ``reset(seed=s)`` seeds robot i with ``s + i``; a list of N seeds (ints >= 0 or None)
      seeds each robot; None leaves the robots' generators unseeded.
    - ``reset(options={"layout": L})``: one layout (path, dict or Layout) for every robot;
      ``{"layout": [L_0, ..., L_{N-1}]}`` (list or tuple, entries may be None: generated from
      the robot's generator): one per robot. Other option keys go to every robot as is.
    - ``reset(options={"reset_mask": mask})`` (bool array of shape (N,), at least one True)
      resets only those robots (their seeds and layouts taken from the lists); the others
      keep their episodes. Info then holds the reset robots only.
    - NEXT_STEP: a robot whose step ended is reset, with no seed and no options (a layout
      generated from its terrain config and its own generator), by the next ``step``, which
      ignores its action and returns its reset obs and info, reward 0, both flags False.
      SAME_STEP: it is reset inside the step that ended it; the step returns the reset obs,
      ``info["final_obs"]`` (object array, the ended robots' last obs) and
      ``info["final_info"]`` (their step infos, packed), with masks ``_final_obs`` and
      ``_final_info``, and the reset info under the usual keys. DISABLED: stepping a robot
      whose episode ended raises ``gymnasium.error.ResetNeeded``; reset it with a mask.
    - ``info`` is Gymnasium's vector info: for each key of the robots' infos an array over
      the robots (numbers as numeric arrays, arrays stacked, anything else an object array,
      nested dicts as nested vector infos) and a bool mask ``_key`` of the robots that have
      it, packed with ``VectorEnv._add_info`` robot by robot. One exception to that helper:
      a None where earlier robots gave an array is kept as None (the helper writes NaN).
    - ``step(actions)``: an array of shape (N, *single action shape) of real numbers, all
      finite (rows of robots about to be autoreset too); else a one-line ``ValueError``
      before any robot moves. Finite values outside the action box are clipped per robot, as
      the single env does (``info["action_clipped"]``).
    - ``render()`` returns a tuple of the robots' frames (``render_mode`` an env kwarg);
      ``call``, ``get_attr`` and ``set_attr`` reach each robot's unwrapped env, as
      ``SyncVectorEnv``'s do. Observations and rewards are fresh arrays at every call.
    """

    env_id: ClassVar[str] = ""

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = _FROM_REGISTRY,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **env_kwargs: Any,
    ):
        if not self.env_id:
            raise TypeError("FrogVectorEnv is abstract: use a subclass that names the env id")
        n = _count("num_envs", num_envs)
        assert n is not None
        spec = gym.spec(self.env_id)
        if max_episode_steps is _FROM_REGISTRY:
            max_episode_steps = spec.max_episode_steps
        self.max_episode_steps = _count("max_episode_steps", max_episode_steps, allow_none=True)
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        creator = load_env_creator(spec.entry_point)  # type: ignore[arg-type]
        kwargs = {**spec.kwargs, **env_kwargs}
        self.robots: RobotBatch = _robot_batch(creator, kwargs, n)
        self.num_envs = n
        self.metadata = {**self.robots.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = self.robots.render_mode
        self.single_observation_space = self.robots.single_observation_space
        self.single_action_space = self.robots.single_action_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._all = np.arange(n, dtype=np.intp)
        self._obs = np.zeros((n, *self.single_observation_space.shape), np.float32)
        self._elapsed = np.zeros(n, np.int64)
        self._ended = np.zeros(n, np.bool_)
        """Robots whose last step ended their episode (autoreset pending)."""
        self._started = np.zeros(n, np.bool_)
        """Robots reset at least once."""

    # ---- reset ------------------------------------------------------------------------------
    def _seeds(self, seed: Any) -> list[int | None]:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            first = _seed("seed", seed)
            assert first is not None
            return [first + i for i in range(n)]
        if isinstance(seed, list | tuple):
            if len(seed) != n:
                raise ValueError(f"seed has {len(seed)} entries, num_envs={n} needs {n}")
            return [_seed(f"seed[{i}]", s) for i, s in enumerate(seed)]
        raise ValueError(f"seed={seed!r} must be None, an integer >= 0 or a list of {n} seeds")

    def _reset_mask(self, options: Mapping[str, Any]) -> NDArray[np.bool_]:
        if "reset_mask" not in options:
            return np.ones(self.num_envs, np.bool_)
        mask = options["reset_mask"]
        if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
            raise TypeError(f"options['reset_mask'] must be a numpy bool array, got {mask!r}")
        if mask.shape != (self.num_envs,):
            raise ValueError(
                f"options['reset_mask'] must have shape ({self.num_envs},), got {mask.shape}"
            )
        if not mask.any():
            raise ValueError(f"options['reset_mask']={mask.tolist()} resets no robot")
        return mask

    def _robot_options(self, options: Mapping[str, Any]) -> list[Info | None]:
        """Each robot's reset options: ``layout`` split per robot, the other keys shared."""
        n = self.num_envs
        shared = {k: v for k, v in options.items() if k not in _VECTOR_OPTIONS}
        if "layout" not in options:
            return [dict(shared) if shared else None for _ in range(n)]
        src = options["layout"]
        if isinstance(src, list | tuple):
            if len(src) != n:
                raise ValueError(
                    f"options['layout'] has {len(src)} layouts, num_envs={n} needs {n} (or one)"
                )
            layouts = [_layout(f"options['layout'][{i}]", s) for i, s in enumerate(src)]
        else:
            layouts = [_layout("options['layout']", src)] * n
        return [{**shared, "layout": lay} for lay in layouts]

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], Info]:
        """Reset the robots (all, or ``options["reset_mask"]``'s); see the class docstring."""
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"reset options must be a dict, got {options!r}")
        options = dict(options or {})
        seeds = self._seeds(seed)
        mask = self._reset_mask(options)
        robot_options = self._robot_options(options)
        index = self._all[mask]
        picked = index.tolist()
        obs, robot_infos = self.robots.reset(
            index, [seeds[i] for i in picked], [robot_options[i] for i in picked]
        )
        self._obs[index] = obs
        self._elapsed[index] = 0
        self._ended[index] = False
        self._started[index] = True
        infos: Info = {}
        for i, info in zip(picked, robot_infos, strict=True):
            infos = self._add_info(infos, info, i)
        return self._obs.copy(), infos

    # ---- step -------------------------------------------------------------------------------
    def _check_actions(self, actions: Any) -> NDArray[np.floating[Any]]:
        shape = self.action_space.shape
        arr = actions if isinstance(actions, np.ndarray) else None
        if arr is None:
            try:
                arr = np.asarray(actions)
            except (TypeError, ValueError) as err:
                raise ValueError(f"actions must be an array of shape {shape}: {err}") from None
        if arr.dtype.kind in "iu":
            arr = arr.astype(np.float64)
        elif arr.dtype.kind != "f":
            raise ValueError(f"actions must be real numbers of shape {shape}, got {arr.dtype}")
        if arr.shape != shape:
            raise ValueError(f"actions must have shape {shape}, got {arr.shape}")
        if not math.isfinite(float(arr.sum(dtype=np.float64))):
            bad = ~np.isfinite(arr).all(axis=tuple(range(1, arr.ndim)))
            if bad.any():
                raise ValueError(
                    f"actions of robots {np.nonzero(bad)[0].tolist()} have non-finite entries"
                )
        return arr

    def step(
        self, actions: NDArray[Any]
    ) -> tuple[
        NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], Info
    ]:
        """Step every robot (autoresetting per ``autoreset_mode``); see the class docstring."""
        if not self._started.all():
            idle = np.nonzero(~self._started)[0].tolist()
            raise error.ResetNeeded(f"robots {idle} were never reset: call reset() before step()")
        arr = self._check_actions(actions)
        mode = self.autoreset_mode
        ended = self._ended.copy()
        if mode is AutoresetMode.DISABLED and ended.any():
            raise error.ResetNeeded(
                f"robots {np.nonzero(ended)[0].tolist()} ended their episodes: reset them with "
                "options={'reset_mask': ...} (autoreset_mode DISABLED)"
            )
        n = self.num_envs
        stepping = ~ended if mode is AutoresetMode.NEXT_STEP else np.ones(n, np.bool_)
        index = self._all[stepping]
        rewards = np.zeros(n, np.float64)
        terminated = np.zeros(n, np.bool_)
        truncated = np.zeros(n, np.bool_)
        step_infos: dict[int, Info] = {}
        if len(index):
            obs, rew, term, trunc, infos = self.robots.step(index, arr[index])
            self._obs[index] = obs
            rewards[index], terminated[index] = rew, term
            self._elapsed[index] += 1
            limit = self.max_episode_steps
            over = self._elapsed[index] >= limit if limit is not None else False
            truncated[index] = trunc | over
            step_infos = dict(zip(index.tolist(), infos, strict=True))
        done = terminated | truncated
        reset_infos: dict[int, Info] = {}
        final_obs: dict[int, NDArray[np.float32]] = {}
        resetting = ended if mode is AutoresetMode.NEXT_STEP else np.zeros(n, np.bool_)
        if mode is AutoresetMode.SAME_STEP:
            resetting = done
            final_obs = {i: self._obs[i].copy() for i in np.nonzero(done)[0].tolist()}
        if resetting.any():
            reset_index = self._all[resetting]
            k = len(reset_index)
            obs, infos = self.robots.reset(reset_index, [None] * k, [None] * k)
            self._obs[reset_index] = obs
            self._elapsed[reset_index] = 0
            reset_infos = dict(zip(reset_index.tolist(), infos, strict=True))
        out: Info = {}
        for i in range(n):
            if i in final_obs:
                out = self._add_info(
                    out, {"final_obs": final_obs[i], "final_info": step_infos[i]}, i
                )
            out = self._add_info(out, reset_infos[i] if i in reset_infos else step_infos[i], i)
        self._ended = done
        return self._obs.copy(), rewards, terminated, truncated, out

    def _add_info(self, vector_infos: Info, env_info: Info, env_num: int) -> Info:
        """Gymnasium's packing, except that a None after numeric rows stays None: the key's
        array becomes an object array of the rows (the helper would write NaN into it)."""
        for key, value in env_info.items():
            have = vector_infos.get(key)
            if value is None and isinstance(have, np.ndarray) and have.dtype != object:
                rows = np.empty(self.num_envs, dtype=object)
                for j in range(self.num_envs):
                    rows[j] = have[j]
                vector_infos[key] = rows
        return super()._add_info(vector_infos, env_info, env_num)

    # ---- robots -----------------------------------------------------------------------------
    def robot(self, i: int) -> gym.Env:
        """Robot ``i``'s unwrapped env (its attributes; stepping it by hand desynchronises the
        vector env's step counts)."""
        if isinstance(i, bool) or not isinstance(i, int | np.integer) or not 0 <= i < self.num_envs:
            raise ValueError(f"robot index {i!r} must be an integer in [0, {self.num_envs - 1}]")
        return self.robots.robot(int(i))

    @property
    def np_random_seed(self) -> tuple[int | None, ...]:  # type: ignore[override]
        """Each robot's seed (as ``SyncVectorEnv``)."""
        return self.get_attr("np_random_seed")

    @property
    def np_random(self) -> tuple[np.random.Generator, ...]:  # type: ignore[override]
        """Each robot's generator (as ``SyncVectorEnv``)."""
        return self.get_attr("np_random")

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` of every robot (or read it if not callable)."""
        out = []
        for i in range(self.num_envs):
            attr = getattr(self.robots.robot(i), name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(out)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name`` of every robot."""
        return tuple(getattr(self.robots.robot(i), name) for i in range(self.num_envs))

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of every robot: a list or tuple of N values, or one for all."""
        if not isinstance(values, list | tuple):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"set_attr({name!r}): {len(values)} values for {self.num_envs} robots")
        for i, value in enumerate(values):
            setattr(self.robots.robot(i), name, value)

    def render(self) -> tuple[Any, ...]:
        """Each robot's frame, in robot order."""
        return self.robots.render()

    def close_extras(self, **kwargs: Any) -> None:
        self.robots.close()


class FrogCrossVectorEnv(FrogVectorEnv):
    """``frog_env/FrogCross-v0`` robots (see :class:`FrogVectorEnv`)."""

    env_id = "frog_env/FrogCross-v0"


class FrogCrossFootholdVectorEnv(FrogVectorEnv):
    """``frog_env/FrogCrossFoothold-v0`` robots (see :class:`FrogVectorEnv`)."""

    env_id = "frog_env/FrogCrossFoothold-v0"


class FrogCrossAmplitudeVectorEnv(FrogVectorEnv):
    """``frog_env/FrogCrossAmplitude-v0`` robots (see :class:`FrogVectorEnv`)."""

    env_id = "frog_env/FrogCrossAmplitude-v0"
