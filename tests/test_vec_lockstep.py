"""train.vec_lockstep: env processes whose envs step in lockstep, bit for bit DummyVecEnv."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv

from baselines.suites import get_suite
from train.envs import SuiteMixture, make_env
from train.vec_lockstep import LockstepSubprocVecEnv, per_process

ENV_ID = "frog_env/FrogCrossFoothold-v0"


def _thunks(n: int) -> list[Any]:
    suites = [get_suite("impassable"), get_suite("payload"), get_suite("slippery")]
    return [make_env(ENV_ID, {}, suites, "train", "random", rank) for rank in range(n)]


def _same(a: Any, b: Any) -> bool:
    """Equal values, types and bits; the Monitor's wall-clock ``episode["t"]`` aside."""
    if isinstance(a, dict):
        keys = a.keys() - ({"t"} if {"r", "l", "t"} <= a.keys() else set())
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in keys)
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.tobytes() == b.tobytes()
    return type(a) is type(b) and (a == b or (a != a and b != b))


def test_lockstep_processes_return_what_dummy_vec_env_returns() -> None:
    """Five mixtures (three suites, perturbations and a stop) in two processes of up to three
    envs: reset with seeds, 25 steps of seeded actions through episode ends: obs, rewards,
    dones, infos (terminal observations, the Monitor's episode records) and reset infos
    equal DummyVecEnv's."""
    n = 5
    lock = LockstepSubprocVecEnv(_thunks(n), per_process=3)
    dummy = DummyVecEnv(_thunks(n))
    try:
        assert lock.num_envs == n and len(lock.processes) == 2
        for venv in (lock, dummy):
            venv.seed(7)
        assert np.array_equal(lock.reset(), dummy.reset())
        assert _same(lock.reset_infos, dummy.reset_infos)
        rng = np.random.default_rng(0)
        dones = 0
        for _ in range(25):
            actions = rng.uniform(-1, 1, (n, 4)).astype(np.float32)
            got, want = lock.step(actions), dummy.step(actions)
            assert got[0].tobytes() == want[0].tobytes() and np.array_equal(got[2], want[2])
            # SubprocVecEnv's rewards are float64 (the envs' floats), DummyVecEnv's float32
            assert got[1].dtype == np.float64
            assert got[1].astype(np.float32).tobytes() == want[1].tobytes()
            assert all(_same(g, w) for g, w in zip(got[3], want[3], strict=True))
            assert _same(lock.reset_infos, dummy.reset_infos)
            dones += int(got[2].sum())
        assert dones > 0  # episodes ended and reset inside steps
        assert lock.get_attr("episode") == dummy.get_attr("episode")
        assert lock.get_attr("mode", [1, 4]) == ["random", "random"]
        assert lock.env_is_wrapped(SuiteMixture) == [False] * n
        lock.set_attr("tag", 3, indices=[0, 3])
        assert lock.get_attr("tag", [0, 3]) == [3, 3]
    finally:
        lock.close()
        dummy.close()


def test_lockstep_vec_env_checks_its_arguments() -> None:
    with pytest.raises(ValueError, match="per_process=0 must be an int >= 1"):
        LockstepSubprocVecEnv(_thunks(1), per_process=0)
    with pytest.raises(ValueError, match="env_fns is empty"):
        LockstepSubprocVecEnv([], per_process=2)


def test_lockstep_zero_puts_one_process_on_each_core() -> None:
    assert per_process(2, 0, cpus=2) == 1  # the default run: SubprocVecEnv's grouping
    assert per_process(8, 0, cpus=2) == 4
    assert per_process(9, 0, cpus=2) == 5  # ceil: never more processes than cores
    assert per_process(3, 0, cpus=8) == 1
    assert per_process(8, 3, cpus=2) == 3  # a number given is kept
    assert per_process(8, 0) >= 1
