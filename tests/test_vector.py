"""The native vector env (``frog_env.vector``): API, semantics and bit-for-bit equivalence.

Each robot of a ``gym.make_vec(..., vectorization_mode="vector_entry_point")`` env must
reproduce the single ``gym.make`` env (TimeLimit included) for the same seed, layout and
actions, through autoresets; and ``reset(seed=s)`` must match ``SyncVectorEnv``. Episodes
are cut short by small ``max_episode_steps`` and goal lines so that every test takes seconds.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv

import frog_env  # noqa: F401
from baselines.suites import get_suite
from frog_env import vector

IDS = ("frog_env/FrogCross-v0", "frog_env/FrogCrossFoothold-v0", "frog_env/FrogCrossAmplitude-v0")
SUITES = ("flat", "sparse", "dense", "ditch", "noisy", "impassable", "fig6")
"""Seven suites, one test layout each. Their env kwargs differ (noisy's camera), and one
vector env shares one kwargs set, so every robot runs dense's kwargs with a short terrain
(for the layouts generated at autoreset): the layouts, seeds and actions differ per robot."""
SHORT_TERRAIN = {"goal_x": 0.8, "density": 0.0, "start_clear": 0.65}
KWARGS = {**get_suite("dense").env_kwargs, "terrain": SHORT_TERRAIN}
SHORT_GOALS = {0: 0.7, 3: 0.7}
"""Robots whose layout gets a near goal line (flat and ditch): they terminate early."""
PLAN = {
    # id: (max_episode_steps, vector steps)
    "frog_env/FrogCross-v0": (6, 14),
    "frog_env/FrogCrossFoothold-v0": (5, 8),
    "frog_env/FrogCrossAmplitude-v0": (6, 14),
}


def _make_vec(env_id: str, n: int, **kwargs: Any) -> VectorEnv:
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


def _suite_layouts() -> tuple[list[Any], list[int]]:
    layouts, seeds = [], []
    for i, name in enumerate(SUITES):
        suite = get_suite(name)
        layout = suite.layout(0, "test")
        if i in SHORT_GOALS:
            layout = replace(layout, goal_x=SHORT_GOALS[i])
        layouts.append(layout)
        seeds.append(suite.episode_seed(0, "test"))
    return layouts, seeds


def _actions(env_id: str, shape: tuple[int, ...], steps: int) -> np.ndarray:
    """Seeded actions: random in [-1.2, 1.2] (some clipped) for FrogCross-v0, small
    residuals for the residual ids (zero for the short-goal robots of a seven-robot run)."""
    rng = np.random.default_rng(7)
    scale = 1.2 if env_id == "frog_env/FrogCross-v0" else 0.3
    out = rng.uniform(-scale, scale, size=(steps, *shape)).astype(np.float32)
    if env_id != "frog_env/FrogCross-v0" and shape[0] == len(SUITES):
        out[:, list(SHORT_GOALS)] = 0.0  # the scripted baseline reaches its near goal
    return out


def _same(a: Any, b: Any) -> bool:
    """Bit-for-bit equality of an info value and its packed entry."""
    if isinstance(b, dict):
        return isinstance(a, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in b)
    if isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    if isinstance(b, bool | int | float):
        return bool(a == b) and np.asarray(a).dtype == np.asarray(b).dtype
    return a is b or a == b


def _check_row(vinfo: dict[str, Any], i: int, expected: dict[str, Any], where: str) -> None:
    """Robot ``i``'s entries of the vector info are exactly ``expected`` (recursively)."""
    for key, value in expected.items():
        assert vinfo[f"_{key}"][i], f"{where}: info[{key!r}] missing for robot {i}"
        if isinstance(value, dict):
            _check_row(vinfo[key], i, value, f"{where}/{key}")
        else:
            assert _same(vinfo[key][i], value), f"{where}: info[{key!r}] of robot {i} differs"
    for key in vinfo:
        if not key.startswith("_") and key not in expected:
            assert not vinfo[f"_{key}"][i], f"{where}: robot {i} has an extra info[{key!r}]"


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_builds_the_native_vector_env(env_id: str) -> None:
    venv = _make_vec(env_id, 2, terrain=SHORT_TERRAIN)
    try:
        single = gym.make(env_id, terrain=SHORT_TERRAIN)
        assert isinstance(venv, vector.FrogVectorEnv) and venv.env_id == env_id
        assert venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
        assert venv.spec is not None and venv.spec.id == env_id
        assert venv.max_episode_steps == gym.spec(env_id).max_episode_steps
        assert venv.single_observation_space == single.observation_space
        assert venv.single_action_space == single.action_space
        assert venv.observation_space.shape == (2, *single.observation_space.shape)
        assert venv.action_space.shape == (2, *single.action_space.shape)
        single.close()
    finally:
        venv.close()
    assert venv.closed


@pytest.mark.parametrize("env_id", IDS)
def test_seven_suites_match_seven_single_envs_through_autoresets(env_id: str) -> None:
    limit, steps = PLAN[env_id]
    layouts, seeds = _suite_layouts()
    n = len(layouts)
    venv = _make_vec(env_id, n, max_episode_steps=limit, **KWARGS)
    singles = [gym.make(env_id, max_episode_steps=limit, **KWARGS) for _ in range(n)]
    actions = _actions(env_id, venv.action_space.shape, steps)
    try:
        obs, info = venv.reset(seed=seeds, options={"layout": layouts})
        ended = [False] * n
        for i, env in enumerate(singles):
            o, inf = env.reset(seed=seeds[i], options={"layout": layouts[i]})
            assert np.array_equal(obs[i], o), f"reset obs of robot {i}"
            _check_row(info, i, inf, "reset")
        resets = terminations = 0
        for t in range(steps):
            obs, rew, term, trunc, info = venv.step(actions[t])
            for i, env in enumerate(singles):
                if ended[i]:  # NEXT_STEP: this step resets the robot, its action unused
                    o, inf = env.reset()
                    r, te, tr = 0.0, False, False
                    resets += 1
                else:
                    o, r, te, tr, inf = env.step(actions[t][i])
                where = f"step {t}"
                assert np.array_equal(obs[i], o), f"{where}: obs of robot {i}"
                assert rew[i] == r and term[i] == te and trunc[i] == tr, f"{where}: robot {i}"
                _check_row(info, i, inf, where)
                ended[i] = bool(te or tr)
                terminations += bool(te)
        assert resets >= 2, "the run must pass through autoresets"
        if env_id == "frog_env/FrogCrossFoothold-v0":
            assert terminations >= 1, "a short-goal robot must terminate"
    finally:
        venv.close()
        for env in singles:
            env.close()


def _sync(env_id: str, n: int, limit: int, mode: AutoresetMode) -> SyncVectorEnv:
    def thunk() -> gym.Env:
        return gym.make(env_id, max_episode_steps=limit, terrain=SHORT_TERRAIN)

    return SyncVectorEnv([thunk for _ in range(n)], autoreset_mode=mode)


@pytest.mark.parametrize(
    ("env_id", "mode", "limit", "steps"),
    [
        ("frog_env/FrogCross-v0", AutoresetMode.NEXT_STEP, 4, 10),
        ("frog_env/FrogCross-v0", AutoresetMode.SAME_STEP, 4, 10),
        ("frog_env/FrogCrossFoothold-v0", AutoresetMode.SAME_STEP, 3, 5),
        ("frog_env/FrogCrossAmplitude-v0", AutoresetMode.NEXT_STEP, 4, 7),
    ],
)
def test_seeded_reset_matches_sync_vector_env(
    env_id: str, mode: AutoresetMode, limit: int, steps: int
) -> None:
    n = 3
    venv = _make_vec(env_id, n, max_episode_steps=limit, autoreset_mode=mode, terrain=SHORT_TERRAIN)
    sync = _sync(env_id, n, limit, mode)
    actions = _actions(env_id, venv.action_space.shape, steps)
    try:
        a, b = venv.reset(seed=11), sync.reset(seed=11)
        assert data_equivalence(a, b, exact=True)
        finals = 0
        for t in range(steps):
            a, b = venv.step(actions[t]), sync.step(actions[t])
            assert data_equivalence(a, b, exact=True), f"step {t} differs from SyncVectorEnv"
            finals += "final_obs" in a[4]
        assert mode is AutoresetMode.NEXT_STEP or finals >= 1
    finally:
        venv.close()
        sync.close()


def test_same_step_packs_final_obs_and_final_info() -> None:
    venv = _make_vec(
        "frog_env/FrogCross-v0",
        2,
        max_episode_steps=2,
        autoreset_mode=AutoresetMode.SAME_STEP,
        terrain=SHORT_TERRAIN,
    )
    try:
        venv.reset(seed=[3, 4])
        zero = np.zeros(venv.action_space.shape, np.float32)
        _, _, _, trunc, info = venv.step(zero)
        assert not trunc.any() and "final_obs" not in info
        obs, _, _, trunc, info = venv.step(zero)
        assert trunc.all() and info["_final_obs"].all() and info["_final_info"].all()
        assert info["final_obs"].dtype == object and info["final_obs"][1].shape == (91,)
        assert np.array_equal(info["final_info"]["time"], [0.04, 0.04])
        assert np.array_equal(info["time"], [0.0, 0.0])  # the reset info
        assert not np.array_equal(obs[0], info["final_obs"][0])
    finally:
        venv.close()


def test_one_layout_for_all_and_reset_mask() -> None:
    layout = get_suite("dense").layout(0, "test")
    venv = _make_vec("frog_env/FrogCross-v0", 3, terrain=SHORT_TERRAIN)
    try:
        obs, _ = venv.reset(seed=5, options={"layout": layout})
        assert all(lay == layout for lay in venv.get_attr("layout"))
        zero = np.zeros(venv.action_space.shape, np.float32)
        obs, *_ = venv.step(zero)
        mask = np.array([False, True, False])
        other = get_suite("fig6").layout(0, "test")
        new, info = venv.reset(seed=[None, 9, None], options={"layout": [None, other, None]})
        # without a mask every robot restarts: robots 0 and 2 on generated layouts
        assert venv.get_attr("layout")[1] == other
        obs, *_ = venv.step(zero)
        kept = obs.copy()
        options = {"layout": [None, other, None], "reset_mask": mask}
        new, info = venv.reset(seed=[None, 9, None], options=options)
        assert np.array_equal(new[[0, 2]], kept[[0, 2]])
        assert info["_time"].tolist() == [False, True, False] and info["time"][1] == 0.0
        single = gym.make("frog_env/FrogCross-v0", terrain=SHORT_TERRAIN)
        o, _ = single.reset(seed=9, options={"layout": other})
        assert np.array_equal(new[1], o)
        single.close()
    finally:
        venv.close()


def test_disabled_mode_needs_a_masked_reset() -> None:
    venv = _make_vec(
        "frog_env/FrogCross-v0",
        2,
        max_episode_steps=1,
        autoreset_mode="Disabled",
        terrain=SHORT_TERRAIN,
    )
    try:
        venv.reset(seed=0)
        zero = np.zeros(venv.action_space.shape, np.float32)
        _, _, _, trunc, _ = venv.step(zero)
        assert trunc.all()
        with pytest.raises(ResetNeeded, match=r"robots \[0, 1\] ended"):
            venv.step(zero)
        venv.reset(options={"reset_mask": np.array([True, True])})
        venv.step(zero)
    finally:
        venv.close()


def test_none_after_arrays_stays_none_in_the_info() -> None:
    venv = _make_vec("frog_env/FrogCross-v0", 3, terrain=SHORT_TERRAIN)
    try:
        info: dict[str, Any] = {}
        info = venv._add_info(info, {"steps": np.array([0.2, 0.3])}, 0)
        info = venv._add_info(info, {"steps": None}, 1)
        info = venv._add_info(info, {"steps": np.array([0.1, 0.1])}, 2)
        assert info["steps"].dtype == object and info["steps"][1] is None
        assert np.array_equal(info["steps"][0], [0.2, 0.3])
        assert np.array_equal(info["steps"][2], [0.1, 0.1])
        assert info["_steps"].all()
    finally:
        venv.close()


def _one_line(excinfo: pytest.ExceptionInfo[BaseException]) -> str:
    text = str(excinfo.value)
    assert "\n" not in text
    return text


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"num_envs": 0}, "num_envs=0"),
        ({"num_envs": True}, "num_envs=True"),
        ({"num_envs": 2.0}, "num_envs=2.0"),
        ({"num_envs": 1, "max_episode_steps": False}, "max_episode_steps=False"),
        ({"num_envs": 1, "max_episode_steps": 0}, "max_episode_steps=0"),
        ({"num_envs": 1, "autoreset_mode": "next"}, "autoreset_mode='next'"),
        ({"num_envs": 1, "map_samples": 0}, "map_samples=0"),
    ],
)
def test_bad_construction_is_one_line(kwargs: dict[str, Any], needle: str) -> None:
    with pytest.raises(ValueError) as excinfo:
        vector.FrogCrossVectorEnv(**kwargs)
    assert needle in _one_line(excinfo)


def test_abstract_base_is_refused() -> None:
    with pytest.raises(TypeError, match="abstract"):
        vector.FrogVectorEnv(1)


def test_bad_step_and_reset_input_is_one_line() -> None:
    venv = _make_vec("frog_env/FrogCross-v0", 2, terrain=SHORT_TERRAIN)
    try:
        zero = np.zeros((2, 8), np.float32)
        with pytest.raises(ResetNeeded, match="never reset"):
            venv.step(zero)
        obs, _ = venv.reset(seed=1)
        bad_actions = [
            (np.zeros(8), "shape (2, 8), got (8,)"),
            (np.zeros((3, 8)), "got (3, 8)"),
            (np.ones((2, 8), bool), "real numbers"),
            (np.array([[0.0] * 8, [0.0] * 7 + [np.nan]]), "robots [1]"),
            (np.array([[np.inf] * 8, [0.0] * 8]), "robots [0]"),
            ("go", "real numbers"),
        ]
        for actions, needle in bad_actions:
            with pytest.raises(ValueError) as excinfo:
                venv.step(actions)
            assert needle in _one_line(excinfo)
        # a refused batch moved no robot
        assert np.array_equal(venv.step(zero)[0], _make_after_one_step(obs))
        bad_resets = [
            ({"seed": True}, "seed=True"),
            ({"seed": -1}, "seed=-1"),
            ({"seed": [1]}, "seed has 1 entries"),
            ({"seed": [1, 2.5]}, "seed[1]=2.5"),
            ({"options": {"layout": [None]}}, "options['layout'] has 1 layouts"),
            ({"options": {"layout": [None, 3]}}, "options['layout'][1]"),
            ({"options": {"reset_mask": np.array([False, False])}}, "resets no robot"),
            ({"options": {"reset_mask": np.array([True])}}, "shape (2,)"),
            ({"options": {"colour": 1}}, "unknown reset option"),
            ({"options": "dense"}, "reset options must be a dict"),
        ]
        for kwargs, needle in bad_resets:
            with pytest.raises(ValueError) as excinfo:
                venv.reset(**kwargs)
            assert needle in _one_line(excinfo)
        with pytest.raises(TypeError) as excinfo:
            venv.reset(options={"reset_mask": [True, False]})
        assert "numpy bool array" in _one_line(excinfo)
        for index in (2, -1, True):
            with pytest.raises(ValueError) as excinfo:
                venv.robot(index)
            assert f"robot index {index!r}" in _one_line(excinfo)
    finally:
        venv.close()


def _make_after_one_step(obs: np.ndarray) -> np.ndarray:
    """Obs after one zero step of two FrogCross-v0 singles reset with seeds 1 and 2."""
    rows = []
    for i in range(2):
        env = gym.make("frog_env/FrogCross-v0", terrain=SHORT_TERRAIN)
        o, _ = env.reset(seed=1 + i)
        assert np.array_equal(o, obs[i])
        rows.append(env.step(np.zeros(8, np.float32))[0])
        env.close()
    return np.stack(rows)


def test_gymnasium_vector_wrappers_run_over_it() -> None:
    venv = gym.wrappers.vector.RecordEpisodeStatistics(
        _make_vec("frog_env/FrogCross-v0", 2, max_episode_steps=2, terrain=SHORT_TERRAIN)
    )
    try:
        venv.reset(seed=0)
        zero = np.zeros((2, 8), np.float32)
        venv.step(zero)
        _, _, _, trunc, info = venv.step(zero)
        assert trunc.all() and info["_episode"].all()
        assert np.array_equal(info["episode"]["l"], [2, 2])
    finally:
        venv.close()


def test_vector_rate_script_writes_both_ways_per_n(tmp_path, capsys) -> None:
    import json

    from benchmarks import vector_rate

    out = tmp_path / "rate.json"
    argv = ["--n", "1", "2", "--periods", "1", "--rounds", "1", "--json", str(out)]
    assert vector_rate.main(argv) == 0
    res = json.loads(out.read_text())
    assert sorted(res["per_n"]) == ["1", "2"]
    for r in res["per_n"].values():
        assert r["vector"]["simulated_robot_s"] == r["loop"]["simulated_robot_s"] > 0
        assert r["vector_over_loop"] > 0
    assert "vector/loop" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        vector_rate.main(["--n", "0"])


def test_render_gives_each_robots_frame() -> None:
    from test_render import _gl_problem

    problem = _gl_problem()
    if problem:
        pytest.skip(problem)
    size = {"width": 64, "height": 48}
    venv = _make_vec("frog_env/FrogCross-v0", 2, render_mode="rgb_array", **size)
    single = gym.make("frog_env/FrogCross-v0", render_mode="rgb_array", **size)
    try:
        assert venv.render_mode == "rgb_array"
        venv.reset(seed=4)
        frames = venv.render()
        assert len(frames) == 2 and frames[0].shape == (48, 64, 3)
        single.reset(seed=5)
        assert np.array_equal(frames[1], single.render())
    finally:
        venv.close()
        single.close()
