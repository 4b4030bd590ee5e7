"""An SB3 ``VecEnv`` of several env processes, each stepping its envs in lockstep.

``SubprocVecEnv`` runs one env per process. :class:`LockstepSubprocVecEnv` runs
``per_process`` envs in each process and steps them together
(:func:`frog_env.lockstep.run_together`): an env whose wrapper chain holds a
``step_requests`` generator (:class:`train.envs.SuiteMixture` over a controller id, in
SB3's Monitor) hands its CPG and joint-target work to one batched call per control step
for all the envs of its process (:func:`frog_env.lockstep.wrapped_step_requests`: the
wrappers above still run their own step); any other env is stepped with ``env.step``.
Everything else is ``SubprocVecEnv``'s protocol: the env reset inside the step that ended
it, ``terminal_observation``, ``TimeLimit.truncated``, ``reset_infos``, seeds and options
applied at the next ``reset()``. Each env returns what it returns in ``DummyVecEnv``
(``tests/test_vec_lockstep.py``).
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import (
    CloudpickleWrapper,
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from frog_env.lockstep import run_together, wrapped_step_requests

__all__ = ["LockstepSubprocVecEnv", "per_process"]


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def per_process(n_envs: int, lockstep: int, cpus: int | None = None) -> int:
    """Envs per process of ``n_envs`` for the ``--lockstep`` flag: ``lockstep`` itself, or
    for 0 the fewest per process that need no more processes than ``cpus`` (default: the
    usable CPUs), so each core steps one process's envs in lockstep. The grouping never
    changes what the envs return, only how fast."""
    if lockstep:
        return lockstep
    return max(1, math.ceil(n_envs / (cpus or usable_cpus())))


def _sb3_step(env: gym.Env, result: tuple[Any, ...]) -> tuple[Any, ...]:
    """SB3's conversion of one env step: done, ``TimeLimit.truncated``, and the reset of
    an ended env with its ``terminal_observation``."""
    obs, reward, terminated, truncated, info = result
    done = terminated or truncated
    info["TimeLimit.truncated"] = truncated and not terminated
    reset_info: dict[str, Any] = {}
    if done:
        info["terminal_observation"] = obs
        obs, reset_info = env.reset()
    return obs, reward, done, info, reset_info


def _worker(remote: Connection, parent: Connection, fns: CloudpickleWrapper) -> None:
    """One process: its envs, and the commands of :class:`LockstepSubprocVecEnv`."""
    from stable_baselines3.common.env_util import is_wrapped

    parent.close()
    envs: list[gym.Env] = [fn() for fn in fns.var]
    try:
        while True:
            try:
                cmd, data = remote.recv()
            except (EOFError, KeyboardInterrupt):
                break
            if cmd == "step":
                steps = [wrapped_step_requests(e, a) for e, a in zip(envs, data, strict=True)]
                results = run_together(steps)
                remote.send([_sb3_step(e, r) for e, r in zip(envs, results, strict=True)])
            elif cmd == "reset":
                out = []
                for env, (seed, options) in zip(envs, data, strict=True):
                    out.append(env.reset(seed=seed, **({"options": options} if options else {})))
                remote.send(out)
            elif cmd == "get_spaces":
                remote.send((envs[0].observation_space, envs[0].action_space))
            elif cmd == "env_method":
                index, name, args, kwargs = data
                remote.send([envs[i].get_wrapper_attr(name)(*args, **kwargs) for i in index])
            elif cmd == "get_attr":
                index, name = data
                remote.send([envs[i].get_wrapper_attr(name) for i in index])
            elif cmd == "set_attr":
                index, name, value = data
                for i in index:
                    setattr(envs[i], name, value)
                remote.send(None)
            elif cmd == "is_wrapped":
                index, cls = data
                remote.send([is_wrapped(envs[i], cls) for i in index])
            elif cmd == "render":
                remote.send([env.render() for env in envs])
            elif cmd == "close":
                break
            else:
                raise NotImplementedError(f"{cmd!r} is not a LockstepSubprocVecEnv command")
    finally:
        for env in envs:
            env.close()
        remote.close()


class LockstepSubprocVecEnv(VecEnv):
    """``len(env_fns)`` envs in ``ceil(len / per_process)`` processes, env ``i`` in process
    ``i // per_process``; the envs of a process step in lockstep (see the module doc)."""

    def __init__(
        self,
        env_fns: Sequence[Callable[[], gym.Env]],
        per_process: int,
        start_method: str | None = None,
    ) -> None:
        if isinstance(per_process, bool) or not isinstance(per_process, int) or per_process < 1:
            raise ValueError(f"per_process={per_process!r} must be an int >= 1")
        if not env_fns:
            raise ValueError("env_fns is empty: at least one env")
        n = len(env_fns)
        groups = [list(range(a, min(a + per_process, n))) for a in range(0, n, per_process)]
        self._where = [(g, k) for g, group in enumerate(groups) for k in range(len(group))]
        self._groups = groups
        if start_method is None:
            methods = mp.get_all_start_methods()
            start_method = "forkserver" if "forkserver" in methods else "spawn"
        ctx = mp.get_context(start_method)
        self.remotes: list[Connection] = []
        self.processes: list[Any] = []
        for group in groups:
            remote, work = ctx.Pipe()
            fns = CloudpickleWrapper([env_fns[i] for i in group])
            proc = ctx.Process(target=_worker, args=(work, remote, fns), daemon=True)  # type: ignore[attr-defined]
            proc.start()
            work.close()
            self.remotes.append(remote)
            self.processes.append(proc)
        self.waiting = False
        self.closed = False
        self.remotes[0].send(("get_spaces", None))
        observation_space, action_space = self.remotes[0].recv()
        super().__init__(n, observation_space, action_space)

    # ---- SB3 API ------------------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        for remote, group in zip(self.remotes, self._groups, strict=True):
            remote.send(("reset", [(self._seeds[i], self._options[i]) for i in group]))
        flat = [item for remote in self.remotes for item in remote.recv()]
        obs, self.reset_infos = zip(*flat, strict=True)  # type: ignore[assignment]
        self.reset_infos = list(self.reset_infos)
        self._reset_seeds()
        self._reset_options()
        return np.stack(obs)

    def step_async(self, actions: np.ndarray) -> None:
        for remote, group in zip(self.remotes, self._groups, strict=True):
            remote.send(("step", [actions[i] for i in group]))
        self.waiting = True

    def step_wait(self) -> VecEnvStepReturn:
        flat = [item for remote in self.remotes for item in remote.recv()]
        self.waiting = False
        obs, rewards, dones, infos, reset_infos = zip(*flat, strict=True)
        for i, (done, reset_info) in enumerate(zip(dones, reset_infos, strict=True)):
            if done:
                self.reset_infos[i] = reset_info
        return np.stack(obs), np.stack(rewards), np.stack(dones), list(infos)

    def close(self) -> None:
        if self.closed:
            return
        if self.waiting:
            for remote in self.remotes:
                remote.recv()
        for remote in self.remotes:
            remote.send(("close", None))
        for proc in self.processes:
            proc.join()
        self.closed = True

    def get_images(self) -> Sequence[np.ndarray | None]:
        for remote in self.remotes:
            remote.send(("render", None))
        return [img for remote in self.remotes for img in remote.recv()]

    def _ask(self, cmd: str, indices: VecEnvIndices, *data: Any) -> list[Any]:
        """``cmd`` on the envs of ``indices``, their answers in the order of ``indices``."""
        picked = list(self._get_indices(indices))
        per_group: dict[int, list[int]] = {}
        for i in picked:
            g, k = self._where[i]
            per_group.setdefault(g, []).append(k)
        for g, local in per_group.items():
            self.remotes[g].send((cmd, (local, *data)))
        answers = {g: self.remotes[g].recv() for g in per_group}
        if cmd == "set_attr":
            return []
        pos = {g: 0 for g in per_group}
        out = []
        for i in picked:
            g = self._where[i][0]
            out.append(answers[g][pos[g]])
            pos[g] += 1
        return out

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._ask("get_attr", indices, attr_name)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._ask("set_attr", indices, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        return self._ask("env_method", indices, method_name, method_args, method_kwargs)

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return self._ask("is_wrapped", indices, wrapper_class)
