"""The SB3 adapter over the native vector env (``train.vec_sb3``): DummyVecEnv's results bit
for bit, SB3's conventions, and a short PPO run."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import frog_env  # noqa: F401
from baselines.suites import get_suite
from train.vec_sb3 import FrogSb3VecEnv, make_sb3_vec_env, unpack_info

SHORT_TERRAIN = {"goal_x": 0.8, "density": 0.0, "start_clear": 0.65}


def _dummy(env_id: str, n: int, limit: int, **kwargs: Any) -> DummyVecEnv:
    def thunk() -> gym.Env:
        return gym.make(env_id, max_episode_steps=limit, **kwargs)

    return DummyVecEnv([thunk for _ in range(n)])


@pytest.mark.parametrize(
    ("env_id", "limit", "steps"),
    [("frog_env/FrogCross-v0", 4, 10), ("frog_env/FrogCrossFoothold-v0", 3, 5)],
)
def test_matches_dummy_vec_env_through_resets(env_id: str, limit: int, steps: int) -> None:
    n = 3
    kwargs = {**get_suite("dense").env_kwargs, "terrain": SHORT_TERRAIN}
    ours = make_sb3_vec_env(env_id, n, max_episode_steps=limit, **kwargs)
    theirs = _dummy(env_id, n, limit, **kwargs)
    layouts = [get_suite(s).layout(0, "test") for s in ("flat", "ditch", "fig6")]
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1.1, 1.1, size=(steps, n, *ours.action_space.shape)).astype(np.float32)
    try:
        for venv in (ours, theirs):
            venv.seed(21)
            venv.set_options([{"layout": lay} for lay in layouts])
        assert np.array_equal(ours.reset(), theirs.reset())
        assert data_equivalence(ours.reset_infos, theirs.reset_infos, exact=True)
        dones = terminals = 0
        for t in range(steps):
            a, b = ours.step(actions[t]), theirs.step(actions[t])
            for k, name in enumerate(("obs", "rewards", "dones")):
                assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), f"{name}, {t}"
            assert data_equivalence(a[3], b[3], exact=True), f"infos of step {t}"
            assert data_equivalence(ours.reset_infos, theirs.reset_infos, exact=True)
            dones += int(a[2].sum())
            terminals += sum("terminal_observation" in i for i in a[3])
        assert dones >= n, "the run must pass through resets"
        assert terminals == dones
    finally:
        ours.close()
        theirs.close()


def test_truncation_is_flagged_as_sb3_does() -> None:
    venv = make_sb3_vec_env("frog_env/FrogCross-v0", 2, max_episode_steps=2, terrain=SHORT_TERRAIN)
    try:
        venv.seed(0)
        venv.reset()
        zero = np.zeros((2, 8), np.float32)
        _, _, dones, infos = venv.step(zero)
        assert not dones.any() and not any(i["TimeLimit.truncated"] for i in infos)
        _, _, dones, infos = venv.step(zero)
        assert dones.all() and all(i["TimeLimit.truncated"] for i in infos)
        assert all(i["terminal_observation"].shape == (91,) for i in infos)
        assert all(r["time"] == 0.0 for r in venv.reset_infos)
        assert venv.get_attr("dt") == [0.02, 0.02]
        assert venv.env_is_wrapped(gym.Wrapper) == [False, False]
        assert venv.env_method("forbidden_map", indices=[1])[0] is not None
    finally:
        venv.close()


def test_refuses_a_next_step_vector_env_and_mixed_options() -> None:
    plain = gym.make_vec(
        "frog_env/FrogCross-v0", num_envs=2, vectorization_mode="vector_entry_point"
    )
    with pytest.raises(ValueError, match="autoreset_mode='NextStep'"):
        FrogSb3VecEnv(plain)  # type: ignore[arg-type]
    plain.close()
    with pytest.raises(TypeError, match="FrogVectorEnv"):
        FrogSb3VecEnv(DummyVecEnv([lambda: gym.make("frog_env/FrogCross-v0")]))  # type: ignore[arg-type]
    venv = make_sb3_vec_env("frog_env/FrogCross-v0", 2, terrain=SHORT_TERRAIN)
    venv.set_options([{"mood": 1}, {"mood": 2}])
    with pytest.raises(ValueError, match="'mood' differs"):
        venv.reset()
    venv.close()


def test_unpack_info_reads_masks_and_nested_dicts() -> None:
    info = {
        "a": np.array([1.0, 2.0]),
        "_a": np.array([True, False]),
        "p": {"m": np.array([3, 4]), "_m": np.array([True, True])},
        "_p": np.array([True, True]),
    }
    assert unpack_info(info, 0) == {"a": 1.0, "p": {"m": 3}}
    assert unpack_info(info, 1) == {"p": {"m": 4}}
    assert type(unpack_info(info, 0)["a"]) is float


def test_ppo_learns_a_few_steps_on_it() -> None:
    venv = VecNormalize(
        make_sb3_vec_env("frog_env/FrogCross-v0", 2, max_episode_steps=20, terrain=SHORT_TERRAIN)
    )
    try:
        model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, device="cpu", seed=0)
        model.learn(64)
        assert model.num_timesteps == 64
    finally:
        venv.close()
