"""Tests of the evaluation machinery in baselines/: suites, metrics, evaluate, policies, plots.

Fast: physics runs only on a 1 m corridor with a few simulated seconds per episode.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import frog_env  # noqa: F401
from frog_env.controller import FootholdLog, PeriodLog
from frog_env.terrain import Layout, generate_feasible_layout, is_feasible

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from baselines import metrics, stats  # noqa: E402
from baselines.evaluate import evaluate, main  # noqa: E402
from baselines.policies import (  # noqa: E402
    FOOTHOLD_ID,
    PolicyLoadError,
    RandomResidualPolicy,
    ScriptedPolicy,
    load_policy,
)
from baselines.provenance import code_source  # noqa: E402
from baselines.results_io import jsonable, load_results, write_results  # noqa: E402
from baselines.suites import SUITES, Suite, get_suite, layout_files_suite  # noqa: E402

FEASIBLE_SUITES = ("sparse", "dense", "ditch", "noisy")
EPISODE_KEYS = {
    "layout",
    "outcome",
    "success",
    "violations",
    "fell",
    "distance",
    "duration",
    "speed",
    "foothold_error_mean",
    "foothold_error_p95",
    "trot_fraction",
    "cost_of_transport",
    "max_abs_yaw_deg",
    "lateral_drift",
    "track_drift",
    "gaits",
}


@pytest.fixture(scope="module")
def tiny_layout(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("layouts") / "tiny.json"
    Layout(goal_x=1.0, mode="mark").to_json(path)
    return path


@pytest.fixture(scope="module")
def tiny_suite(tiny_layout: Path) -> Suite:
    """A 1 m flat corridor, episodes cut at 3 s simulated."""
    return Suite("tiny", 99, "files", files=(str(tiny_layout),), max_time=3.0)


# --------------------------------------------------------------------------- suites


def test_suites_named_and_unique() -> None:
    names = [s.name for s in SUITES]
    nominal = ["flat", "sparse", "dense", "ditch", "noisy", "impassable", "fig6"]
    robust = ["payload", "slippery", "weak", "pushed", "miscalibrated", "robust"]
    assert names == nominal + robust
    assert len({s.number for s in SUITES}) == len(SUITES)
    assert all(s.env_kwargs["terminate_on_violation"] is False for s in SUITES)
    assert get_suite("noisy").perception.model == "camera"
    assert get_suite("noisy").perception.boundary_noise == pytest.approx(0.03)
    with pytest.raises(ValueError, match="unknown suite 'nope'"):
        get_suite("nope")


@pytest.mark.parametrize("name", [s.name for s in SUITES])
def test_layouts_deterministic(name: str) -> None:
    suite = get_suite(name)
    for index in (0, 7):
        assert suite.layout(index) == suite.layout(index)
        assert suite.episode_seed(index) == suite.episode_seed(index)


@pytest.mark.parametrize("name", ["sparse", "dense", "ditch", "noisy", "impassable"])
def test_test_and_validation_disjoint(name: str) -> None:
    suite = get_suite(name)

    def layouts(split: str) -> set[str]:
        # A Poisson draw of no obstacle (about 5 % on sparse) is the same empty corridor in
        # every split: compare the others.
        lays = [suite.layout(i, split) for i in range(15)]  # type: ignore[arg-type]
        return {json.dumps(lay.to_dict()) for lay in lays if lay.obstacles}

    test, val, train = layouts("test"), layouts("validation"), layouts("train")
    assert min(len(test), len(val), len(train)) >= 12
    assert not test & val and not test & train and not val & train
    seeds_t = {suite.episode_seed(i, "test") for i in range(15)}
    seeds_v = {suite.episode_seed(i, "validation") for i in range(15)}
    assert not seeds_t & seeds_v
    with pytest.raises(ValueError, match="split='dev'"):
        suite.layout(0, "dev")  # type: ignore[arg-type]


def test_plain_int_seeds_do_not_reproduce_suite_layouts() -> None:
    suite = get_suite("sparse")
    assert suite.terrain is not None
    held_out = {json.dumps(suite.layout(i).to_dict()) for i in range(20)}
    lays = [generate_feasible_layout(suite.terrain, s) for s in range(200)]
    trained = {json.dumps(lay.to_dict()) for lay in lays if lay.obstacles}  # empty: see above
    assert not held_out & trained


@pytest.mark.parametrize("name", FEASIBLE_SUITES)
def test_feasible_suites_are_feasible(name: str) -> None:
    suite = get_suite(name)
    layouts = [suite.layout(i, split) for i in range(15) for split in ("test", "validation")]
    assert all(is_feasible(lay, suite.max_step, suite.margin) for lay in layouts)
    assert sum(len(lay.obstacles) for lay in layouts) > 0


def test_impassable_infeasible_and_fig6_feasible() -> None:
    imp = get_suite("impassable")
    assert imp.success_outcome == "stopped"
    assert not any(is_feasible(imp.layout(i)) for i in range(15))
    fig6 = get_suite("fig6").layout(0)
    assert is_feasible(fig6) and len(fig6.obstacles) >= 2
    assert get_suite("fig6").layout_name(3) == "fig6"
    assert get_suite("flat").layout(0).obstacles == ()


def test_suite_round_trip_and_layout_files(tiny_layout: Path, tmp_path: Path) -> None:
    for suite in SUITES:
        assert Suite.from_dict(json.loads(json.dumps(suite.to_dict()))) == suite
    files = layout_files_suite([str(tiny_layout)])
    assert files.layout(0).goal_x == 1.0 and files.layout_name(0) == "tiny"
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 1}')
    with pytest.raises(ValueError, match=r"bad\.json"):
        layout_files_suite([str(bad)])


# --------------------------------------------------------------------------- metrics


def _info(**kw: Any) -> dict[str, Any]:
    base = {
        "x_position": 0.0,
        "y_position": 0.0,
        "yaw": 0.0,
        "time": 0.0,
        "energy": 0.0,
        "touchdowns": (),
        "fell": False,
        "goal_reached": False,
        "physics_diverged": False,
        "stopped": False,
    }
    return {**base, **kw}


def _td(in_zone: bool) -> dict[str, Any]:
    return {"leg": "LF", "x": 1.0, "y": 0.3, "t": 1.0, "in_zone": in_zone}


@pytest.mark.parametrize(
    ("flags", "expected"),
    [
        ({"diverged": True, "fell": True, "violations": 2, "goal": True}, "diverged"),
        ({"fell": True, "violations": 2, "goal": True}, "fell"),
        ({"violations": 1, "goal": True, "stopped": True}, "violation"),
        ({"goal": True, "stopped": True}, "goal"),
        ({"stopped": True}, "stopped"),
        ({}, "timeout"),
    ],
)
def test_outcome_precedence(flags: dict[str, Any], expected: str) -> None:
    args = {"diverged": False, "fell": False, "violations": 0, "goal": False, "stopped": False}
    assert metrics.outcome(**{**args, **flags}) == expected


def test_episode_metrics_stream() -> None:
    infos = [
        _info(
            x_position=1.0,
            y_position=0.02,
            yaw=0.05,
            time=2.0,
            energy=100.0,
            touchdowns=(_td(False), _td(True)),
        ),
        _info(
            x_position=2.0,
            y_position=-0.04,
            yaw=-0.1,
            time=4.0,
            energy=50.0,
            touchdowns=(_td(True),),
        ),
        _info(x_position=8.1, y_position=0.01, yaw=0.0, time=32.0, energy=800.0, goal_reached=True),
    ]
    periods = [
        PeriodLog(0.0, g, np.zeros(4), np.zeros(4), 0.2, g)
        for g in ("trot", "walk", "trot", "trot")
    ]
    footholds = [FootholdLog(0, 1.0, 0.5, 0.51), FootholdLog(1, 1.0, 0.7, 0.67)]
    m = metrics.episode_metrics(infos, periods=periods, footholds=footholds, layout="x")
    assert m["outcome"] == "violation" and not m["success"] and m["violations"] == 2
    assert m["distance"] == pytest.approx(8.1) and m["duration"] == pytest.approx(32.0)
    assert m["speed"] == pytest.approx(8.1 / 32.0)
    assert m["cost_of_transport"] == pytest.approx(950.0 / (55.0 * 9.81 * 8.1))
    assert m["foothold_error_mean"] == pytest.approx(0.02)
    assert m["trot_fraction"] == pytest.approx(0.75)
    assert m["gaits"] == ["trot", "walk", "trot", "trot"]
    assert m["max_abs_yaw_deg"] == pytest.approx(math.degrees(0.1))
    assert m["lateral_drift"] == pytest.approx(0.04)
    assert math.isnan(m["track_drift"])  # no ground_y in these infos
    swaying = [dict(i, ground_y=g) for i, g in zip(infos, (0.01, -0.03, 0.02), strict=True)]
    assert metrics.episode_metrics(swaying)["track_drift"] == pytest.approx(0.03)
    clean = [dict(i, touchdowns=()) for i in infos]
    assert metrics.episode_metrics(clean)["outcome"] == "goal"
    assert metrics.episode_metrics(clean)["success"]


def test_impassable_success_and_nan_figures() -> None:
    infos = [_info(x_position=0.02, time=1.0), _info(x_position=0.03, time=5.0, stopped=True)]
    m = metrics.episode_metrics(infos, success_outcome="stopped")
    assert m["outcome"] == "stopped" and m["success"]
    assert math.isnan(m["cost_of_transport"])  # distance <= 0.05 m
    assert math.isnan(m["foothold_error_mean"]) and math.isnan(m["trot_fraction"])
    assert not metrics.episode_metrics(infos)["success"]  # a normal suite wants the goal
    fell = [*infos, _info(x_position=0.03, time=6.0, fell=True, stopped=True)]
    assert not metrics.episode_metrics(fell, success_outcome="stopped")["success"]
    assert math.isnan(metrics.cost_of_transport(100.0, 0.0))


def test_energy_fallback_from_reward_term() -> None:
    info = {"reward_energy": -0.2, "x_position": 1.0, "time": 1.0}
    assert metrics.step_energy(info, 0.002) == pytest.approx(100.0)
    assert math.isnan(metrics.step_energy(info, None))


def test_confidence_intervals() -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(0.3, 0.1, size=40)
    mean, lo, hi, n = metrics.bootstrap_ci(x)
    assert n == 40 and lo <= mean <= hi and mean == pytest.approx(x.mean())
    assert metrics.bootstrap_ci(x) == (mean, lo, hi, n)  # fixed seed
    assert metrics.bootstrap_ci([0.5]) == (0.5, 0.5, 0.5, 1)
    assert metrics.bootstrap_ci([math.nan, 1.0, 3.0])[3] == 2
    assert all(math.isnan(v) for v in metrics.bootstrap_ci([math.nan])[:3])


def test_summarize_rates_carry_the_exact_interval() -> None:
    """Rates get the Clopper-Pearson interval of baselines.stats (Wilson under-covers at n = 20)."""
    eps = [
        {"success": i < 19, "fell": False, "violations": 0, "outcome": "goal"} for i in range(20)
    ]
    rate = metrics.summarize(eps)["success_rate"]
    assert rate["count"] == 19 and rate["mean"] == pytest.approx(0.95)
    assert tuple(rate["ci95"]) == pytest.approx(stats.success_interval(19, 20)[1:])
    assert rate["ci95"][0] == pytest.approx(0.7513, abs=1e-4)  # binomtest's exact bound


def test_summarize_keys() -> None:
    eps = [
        metrics.episode_metrics([_info(x_position=8.0, time=30.0, goal_reached=True)]),
        metrics.episode_metrics([_info(x_position=1.0, time=5.0, fell=True)]),
    ]
    s = metrics.summarize(eps)
    assert s["episodes"] == 2 and s["success_rate"]["mean"] == 0.5
    assert s["outcomes"]["goal"] == 1 and s["outcomes"]["fell"] == 1
    for fig in metrics.NUMERIC_FIGURES:
        assert set(s[fig]) == {"mean", "ci95", "n"}
    lo, hi = s["distance"]["ci95"]
    assert lo <= s["distance"]["mean"] <= hi


# --------------------------------------------------------------------------- evaluate


def test_evaluate_end_to_end(tiny_suite: Suite, tmp_path: Path) -> None:
    res = evaluate("scripted", [tiny_suite], episodes=1, seed=0, progress=False)
    assert set(res) == {"policy", "config", "episodes", "summary"}
    assert res["policy"]["name"] == "scripted" and res["policy"]["env_id"] == FOOTHOLD_ID
    (ep,) = res["episodes"]
    assert EPISODE_KEYS <= set(ep)
    assert ep["layout"] == "tiny" and ep["outcome"] in metrics.OUTCOMES
    assert ep["duration"] > 0.0 and ep["steps"] >= 1
    assert ep["gaits"] and ep["gaits"][0] == "trot"
    assert set(res["summary"]) == {"tiny"}
    assert set(res["config"]["source"]) == {"commit", "modified"}
    path = write_results(res, tmp_path / "r.json")
    loaded = load_results(path)  # strict JSON: NaN became null
    assert loaded["episodes"][0]["outcome"] == ep["outcome"]
    again = evaluate(ScriptedPolicy(), [tiny_suite], 1, 0, progress=False)
    strip = ("wall_time",)
    assert {k: v for k, v in again["episodes"][0].items() if k not in strip} == {
        k: v for k, v in ep.items() if k not in strip
    }


def test_code_source_names_the_commit_and_local_changes(tmp_path: Path) -> None:
    import shutil
    import subprocess

    assert code_source(tmp_path) == {"commit": None, "modified": None}  # not a checkout
    if shutil.which("git") is None:
        pytest.skip("git is not installed")

    def git(*args: str) -> str:
        cmd = ["git", "-c", "user.name=t", "-c", "user.email=t@t", *args]
        return subprocess.run(cmd, cwd=tmp_path, check=True, capture_output=True, text=True).stdout

    git("init", "-q")
    (tmp_path / "a.py").write_text("x = 1\n")
    git("add", "a.py")
    git("commit", "-q", "-m", "a")
    head = git("rev-parse", "HEAD").strip()
    (tmp_path / "results.json").write_text("{}")  # untracked output: not a change
    assert code_source(tmp_path) == {"commit": head, "modified": False}
    (tmp_path / "a.py").write_text("x = 2\n")
    assert code_source(tmp_path) == {"commit": head, "modified": True}


def test_workers_give_the_same_episodes(tiny_suite: Suite) -> None:
    fast = replace(tiny_suite, max_time=1.0)
    one = evaluate("random", [fast], 2, 0, progress=False)
    two = evaluate("random", [fast], 2, 0, progress=False, workers=2)

    def strip(r: dict[str, Any]) -> list[dict[str, Any]]:
        return [jsonable({k: v for k, v in e.items() if k != "wall_time"}) for e in r["episodes"]]

    assert strip(one) == strip(two)


@pytest.mark.slow
def test_ray_backend_gives_the_same_episodes(tiny_suite: Suite) -> None:
    pytest.importorskip("baselines.backends", reason="the worker pool of baselines.backends")
    ray = pytest.importorskip("ray", reason="the cluster extra")
    fast = replace(tiny_suite, max_time=1.0)
    local = evaluate("random", [fast], 2, 0, progress=False)
    try:
        on_ray = evaluate("random", [fast], 2, 0, progress=False, workers=2, backend="ray")
    finally:
        ray.shutdown()
    assert on_ray["config"]["backend"] == "ray"

    def strip(r: dict[str, Any]) -> list[dict[str, Any]]:
        return [jsonable({k: v for k, v in e.items() if k != "wall_time"}) for e in r["episodes"]]

    assert strip(on_ray) == strip(local)


def test_cli_layout_files(tiny_layout: Path, tmp_path: Path, capsys: Any) -> None:
    out = tmp_path / "cli.json"
    argv = ["--policy", "random", "--layout", str(tiny_layout), "--out", str(out)]
    assert main([*argv, "--max-time", "1.5", "--no-progress", "--name", "rnd"]) == 0
    data = json.loads(out.read_text())
    assert data["policy"]["name"] == "rnd" and set(data["summary"]) == {"layouts"}
    assert data["config"]["indices"] == {"layouts": [0]}
    assert "layouts" in capsys.readouterr().out
    assert main(["--policy", "nonsense", "--suite", "flat", "--out", str(out)]) == 2


def test_suite_kwargs_win_over_policy_kwargs(tiny_suite: Suite) -> None:
    from baselines.rollout import env_kwargs_for

    pol = ScriptedPolicy()
    pol.env_kwargs = {"terminate_on_violation": True, "step_residual_scale": 0.05}
    kw = env_kwargs_for(pol, replace(tiny_suite, perception=get_suite("noisy").perception))
    assert kw["terminate_on_violation"] is False and kw["step_residual_scale"] == 0.05
    assert kw["perception"]["model"] == "camera"


# --------------------------------------------------------------------------- policies


def test_builtin_policies() -> None:
    assert load_policy("blind").env_kwargs == {"planner_mode": "blind"}
    assert load_policy("scripted", "base").name == "base"
    rnd = RandomResidualPolicy()
    rnd.reset(3)
    a = rnd.act(np.zeros(3, np.float32))
    rnd.reset(3)
    assert np.array_equal(a, rnd.act(np.zeros(3, np.float32)))
    assert a.shape == (4,) and np.all(np.abs(a) <= 1.0)
    with pytest.raises(PolicyLoadError, match="unknown policy"):
        load_policy("nonsense")


def _write_config(folder: Path, normalize: bool, env_id: str = FOOTHOLD_ID) -> None:
    cfg = {"env_id": env_id, "env_kwargs": {}, "normalize": normalize}
    (folder / "config.json").write_text(json.dumps(cfg))


def test_load_policy_errors_name_the_file(tmp_path: Path) -> None:
    missing = tmp_path / "none" / "model.zip"
    with pytest.raises(PolicyLoadError, match=r"none/model\.zip: model file not found"):
        load_policy(str(missing))
    corrupt = tmp_path / "model.zip"
    corrupt.write_bytes(b"this is not a zip file")
    with pytest.raises(PolicyLoadError, match=r"config\.json"):
        load_policy(str(corrupt))  # no run config yet
    _write_config(tmp_path, normalize=False)
    with pytest.raises(PolicyLoadError, match=rf"{corrupt}: only in SB3's pickle form"):
        load_policy(str(corrupt))  # never unpickled unless trusted
    with pytest.raises(PolicyLoadError, match=rf"{corrupt}: cannot load the SB3 PPO model"):
        load_policy(str(corrupt), trust_pickle=True)
    _write_config(tmp_path, normalize=True)
    with pytest.raises(PolicyLoadError, match=r"vecnormalize\.pkl: missing"):
        load_policy(str(corrupt), trust_pickle=True)


class _TinyEnv(gym.Env):
    observation_space = gym.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)


def test_load_sb3_model_vecnormalize_and_space_mismatch(tmp_path: Path) -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    good = tmp_path / "good"
    good.mkdir()
    venv = VecNormalize(DummyVecEnv([lambda: gym.make(FOOTHOLD_ID)]))
    PPO("MlpPolicy", venv, n_steps=8, batch_size=8, device="cpu").save(good / "model.zip")
    venv.save(str(good / "vecnormalize.pkl"))
    _write_config(good, normalize=True)
    with pytest.raises(PolicyLoadError, match=r"only in SB3's pickle form"):
        load_policy(str(good / "model.zip"), "ppo")  # SB3's pickles: only when trusted
    pol = load_policy(str(good / "model.zip"), "ppo", trust_pickle=True)
    assert pol.name == "ppo" and pol.env_id == FOOTHOLD_ID
    env = gym.make(FOOTHOLD_ID)
    obs, _ = env.reset(seed=0)
    action = pol.act(obs)
    assert action.shape == (4,) and env.action_space.contains(action.astype(np.float32))
    env.close()

    bad = tmp_path / "bad"
    bad.mkdir()
    PPO("MlpPolicy", DummyVecEnv([_TinyEnv]), n_steps=8, batch_size=8, device="cpu").save(
        bad / "model.zip"
    )
    _write_config(bad, normalize=False)
    with pytest.raises(PolicyLoadError, match=r"model\.zip: the model's observation_space"):
        load_policy(str(bad / "model.zip"), trust_pickle=True)
    out = tmp_path / "r.json"
    argv = ["--policy", str(good / "model.zip"), "--suite", "flat", "--max-time", "0.5"]
    argv += ["--episodes", "1", "--workers", "2", "--no-progress", "--out", str(out)]
    assert main(argv) == 2 and not out.exists()  # the CLI refuses it too
    assert main([*argv, "--trust-pickle"]) == 0  # and the workers load it as trusted
    assert load_results(out)["policy"]["spec"] == str(good / "model.zip")


def test_load_policy_class(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "my_policies.py").write_text(
        "import numpy as np\n"
        "class Zero:\n"
        "    env_id = 'frog_env/FrogCrossFoothold-v0'\n"
        "    env_kwargs = {}\n"
        "    def reset(self, seed):\n"
        "        pass\n"
        "    def act(self, obs):\n"
        "        return np.zeros(4, np.float32)\n"
        "class Broken:\n"
        "    pass\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    pol = load_policy("my_policies:Zero", "mine")
    assert pol.name == "mine" and pol.spec == "my_policies:Zero"
    assert load_policy("my_policies:Zero").name == "Zero"
    with pytest.raises(PolicyLoadError, match="lacks env_id, reset, act"):
        load_policy("my_policies:Broken")
    with pytest.raises(PolicyLoadError, match="has no class 'Nope'"):
        load_policy("my_policies:Nope")
    with pytest.raises(PolicyLoadError, match="cannot import module"):
        load_policy("no_such_module_xyz:Zero")


# --------------------------------------------------------------------------- plots


def test_plots_of_a_tiny_crossing(tiny_suite: Suite, tmp_path: Path) -> None:
    from baselines import plot

    crossing = plot.record_crossing(ScriptedPolicy(), tiny_suite, 0)
    assert crossing.q_des is not None and crossing.q_des.shape == (len(crossing.t), 8)
    assert crossing.foot_pos.shape == (len(crossing.t), 4, 3)
    assert crossing.gait is not None and crossing.periods
    paths = plot.plot_crossing(crossing, tmp_path, "tiny")
    assert [p.name for p in paths] == [
        "tiny_fig4_joints.png",
        "tiny_fig5_feet.png",
        "tiny_top_view.png",
        "tiny_gaits.png",
    ]
    assert all(p.stat().st_size > 1000 for p in paths)
    assert plot.run_lengths(["trot", "walk", "walk"]) == "trot x1, walk x2"


def test_plot_results_reruns_the_episode(tiny_suite: Suite, tmp_path: Path) -> None:
    from baselines import plot

    res = write_results(
        evaluate("scripted", [tiny_suite], 1, 0, progress=False), tmp_path / "r.json"
    )
    paths = plot.plot_results(load_results(res), 0, tmp_path / "plots")
    assert len(paths) == 4 and all(p.is_file() for p in paths)


# --------------------------------------------------------------------------- results files


def _three_layouts(folder: Path) -> list[str]:
    """Three 1 m corridors (``--layout a b c``: a three-episode run of a few seconds)."""
    paths = []
    for name in ("a", "b", "c"):
        path = folder / f"{name}.json"
        Layout(goal_x=1.0, mode="mark").to_json(path)
        paths.append(str(path))
    return paths


def _cli(layouts: list[str], out: Path, *extra: str) -> list[str]:
    return ["--layout", *layouts, "--max-time", "1.0", "--no-progress", "--out", str(out), *extra]


def _episodes(data: dict[str, Any]) -> list[dict[str, Any]]:
    return [jsonable({k: v for k, v in e.items() if k != "wall_time"}) for e in data["episodes"]]


TIMING_KEYS = ("wall_time", "created", "command")


def test_ctrl_c_writes_a_partial_file_and_resume_completes_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any
) -> None:
    import baselines.evaluate as ev

    layouts = _three_layouts(tmp_path)
    whole = tmp_path / "whole.json"
    assert main(_cli(layouts, whole)) == 0
    real_run = ev._worker_run
    calls: list[int] = []

    def interrupted_run(task: Any) -> dict[str, Any]:
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real_run(task)

    monkeypatch.setattr(ev, "_worker_run", interrupted_run)
    part = tmp_path / "part.json"
    capsys.readouterr()
    assert main(_cli(layouts, part, "--robots", "1")) == ev.EXIT_INTERRUPTED
    assert f"--resume {part}" in capsys.readouterr().err
    partial = load_results(part)
    assert partial["config"]["partial"] is True
    assert partial["config"]["missing"] == {"layouts": [1, 2]}
    assert [e["index"] for e in partial["episodes"]] == [0]
    monkeypatch.setattr(ev, "_worker_run", real_run)

    done = tmp_path / "done.json"
    assert main(_cli(layouts, done, "--resume", str(part))) == 0
    assert load_results(part) == partial  # --out elsewhere: the partial file is kept
    resumed, uninterrupted = load_results(done), load_results(whole)
    assert _episodes(resumed) == _episodes(uninterrupted)
    assert resumed["summary"] == uninterrupted["summary"]
    assert resumed["config"]["partial"] is False and resumed["config"]["missing"] == {}

    def config(d: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in d["config"].items() if k not in TIMING_KEYS}

    assert config(resumed) == config(uninterrupted) and resumed["policy"] == partial["policy"]
    assert main(_cli(layouts, part, "--resume", str(part))) == 0  # in place, by default
    assert _episodes(load_results(part)) == _episodes(uninterrupted)
    assert main(_cli(layouts, part, "--resume", str(part))) == 2  # complete now
    assert "not a partial results file" in capsys.readouterr().err


def test_a_failing_episode_keeps_the_finished_ones(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any
) -> None:
    import baselines.evaluate as ev

    layouts = _three_layouts(tmp_path)
    real_run = ev._worker_run
    calls: list[int] = []

    def failing_run(task: Any) -> dict[str, Any]:
        calls.append(1)
        if len(calls) == 2:
            raise RuntimeError("the policy broke")
        return real_run(task)

    monkeypatch.setattr(ev, "_worker_run", failing_run)
    out = tmp_path / "r.json"
    capsys.readouterr()
    assert main(_cli(layouts, out, "--robots", "1")) == ev.EXIT_NOT_WRITTEN
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: RuntimeError: the policy broke; wrote")
    data = load_results(out)
    assert data["config"]["partial"] and data["config"]["missing"] == {"layouts": [1, 2]}
    calls.clear()
    calls.append(1)  # the first episode fails now: nothing new, the file stays as it was
    before = out.read_bytes()
    assert main(_cli(layouts, out, "--robots", "1")) == ev.EXIT_NOT_WRITTEN
    assert "no episode finished" in capsys.readouterr().err and out.read_bytes() == before


def test_ctrl_c_before_the_run_is_no_traceback(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any
) -> None:
    import baselines.evaluate as ev

    def slow_load(*args: Any, **kwargs: Any) -> Any:
        raise KeyboardInterrupt  # Ctrl-C while a big model loads

    monkeypatch.setattr(ev, "load_policy", slow_load)
    out = tmp_path / "r.json"
    assert main(_cli(_three_layouts(tmp_path), out)) == ev.EXIT_INTERRUPTED
    assert capsys.readouterr().err == "interrupted\n" and not out.exists()


def test_resume_refuses_a_partial_file_of_other_flags(tmp_path: Path, capsys: Any) -> None:
    layouts = _three_layouts(tmp_path)
    part = tmp_path / "part.json"
    assert main(_cli(layouts, part)) == 0
    data = json.loads(part.read_text())
    data["config"].update(partial=True, missing={"layouts": [2]})
    data["episodes"] = data["episodes"][:2]
    part.write_text(json.dumps(data))
    argv = _cli(layouts, tmp_path / "x.json", "--resume", str(part))
    assert main([*argv, "--split", "validation"]) == 2
    err = capsys.readouterr().err
    assert "recorded with other flags: split is 'test' in the file, 'validation' here" in err
    assert main([*argv, "--max-time", "2.0"]) == 2  # the suites' time limit differs
    assert "suites.layouts.max_time is 1.0 in the file, 2.0 here" in capsys.readouterr().err
    assert main(_cli(layouts[:2], tmp_path / "x.json", "--resume", str(part))) == 2
    assert main(argv) == 0 and (tmp_path / "x.json").is_file()


def test_a_second_writer_of_out_is_never_overwritten(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any
) -> None:
    """Another run writes --out while this one works: its file stays, ours goes beside."""
    import baselines.evaluate as ev

    layouts = _three_layouts(tmp_path)[:1]
    out = tmp_path / "r.json"
    real = ev.run_plan

    def run_and_meanwhile_another_writer(*args: Any, **kwargs: Any) -> dict[str, Any]:
        res = real(*args, **kwargs)
        other = {**res, "policy": {**res["policy"], "name": "other"}}
        write_results(other, out)  # the other run finished first
        return res

    monkeypatch.setattr(ev, "run_plan", run_and_meanwhile_another_writer)
    capsys.readouterr()
    assert main(_cli(layouts, out)) == ev.EXIT_NOT_WRITTEN
    err = [line for line in capsys.readouterr().err.splitlines() if line]
    assert len(err) == 1 and "written by another run" in err[0]
    assert load_results(out)["policy"]["name"] == "other"
    (beside,) = tmp_path.glob("r.conflict-*.json")
    assert str(beside) in err[0] and load_results(beside)["policy"]["name"] == "scripted"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_two_processes_writing_one_out(tmp_path: Path) -> None:
    """Run A has its results, run B then writes --out, then A writes: B's file stays whole,
    A says so in one line and writes beside it (exit 1). A waits on a marker file, so the
    order is certain and no timing is measured."""
    import subprocess
    import time

    layout = _three_layouts(tmp_path)[:1]
    out, ready, go = tmp_path / "r.json", tmp_path / "a_ready", tmp_path / "go"
    code = (
        "import sys, time\n"
        "from pathlib import Path\n"
        "import baselines.evaluate as ev\n"
        "real = ev.run_plan\n"
        "def gated(*args, **kwargs):\n"
        "    res = real(*args, **kwargs)\n"
        f"    Path({str(ready)!r}).touch()\n"
        f"    while not Path({str(go)!r}).exists():\n"
        "        time.sleep(0.05)\n"
        "    return res\n"
        "ev.run_plan = gated\n"
        f"sys.exit(ev.main({[*_cli(layout, out), '--name', 'a']!r}))\n"
    )
    run_a = subprocess.Popen(
        [sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        for _ in range(3000):
            if ready.exists() or run_a.poll() is not None:
                break
            time.sleep(0.05)
        assert ready.exists(), "run A did not get its results"
        cmd = [sys.executable, "-m", "baselines.evaluate", *_cli(layout, out), "--name", "b"]
        run_b = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert run_b.returncode == 0 and f"wrote {out}" in run_b.stdout
    finally:
        go.touch()
        _, err_a = run_a.communicate(timeout=300)
    err = err_a.decode()
    assert run_a.returncode == 1 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and "written by another run" in err
    assert load_results(out)["policy"]["name"] == "b"
    (beside,) = tmp_path.glob("r.conflict-*.json")
    assert load_results(beside)["policy"]["name"] == "a"


def test_a_failed_write_keeps_the_previous_file(tmp_path: Path) -> None:
    """``ulimit -f``: the new results cannot be written; the old file survives intact."""
    import resource
    import subprocess

    layouts = _three_layouts(tmp_path)[:1]
    out = tmp_path / "r.json"
    old = b'{"previous": "results"}\n'
    out.write_bytes(old)

    def small_files() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048))

    cmd = [sys.executable, "-B", "-m", "baselines.evaluate", *_cli(layouts, out)]
    proc = subprocess.run(
        cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, preexec_fn=small_files
    )
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert f"cannot write {out}" in proc.stderr and "File too large" in proc.stderr
    assert out.read_bytes() == old
    assert [p.name for p in tmp_path.iterdir() if p.suffix == ".tmp"] == []


def test_without_tqdm_and_rich_the_scripted_baseline_runs(tmp_path: Path) -> None:
    """The minimal install (no extras): no tqdm, no rich; a plain table, same episodes."""
    import subprocess

    layouts = _three_layouts(tmp_path)[:1]
    out = tmp_path / "r.json"
    argv = [a for a in _cli(layouts, out) if a != "--no-progress"]  # progress on: no tqdm
    code = (
        "import sys\n"
        "import importlib.abc\n"
        "class NotInstalled(importlib.abc.MetaPathFinder):\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('tqdm', 'rich', 'matplotlib', 'stable_baselines3',"
        " 'torch'):\n"
        "            raise ImportError(f'No module named {name!r}')\n"
        "sys.meta_path.insert(0, NotInstalled())  # as if those packages were not installed\n"
        "from baselines.evaluate import main\n"
        f"sys.exit(main({argv!r}))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "scripted (test split)" and lines[1].split()[:3] == ["suite", "n", "success"]
    assert lines[2].startswith("layouts ") and "CoT: cost of transport" in " ".join(
        proc.stdout.split()
    )
    assert load_results(out)["episodes"][0]["layout"] == "a"


def test_plain_progress_counter_without_tqdm(monkeypatch: pytest.MonkeyPatch) -> None:
    import io

    import baselines.evaluate as ev

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    err = Terminal()
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setattr(sys, "stderr", err)
    bar = ev._Progress(2, "scripted", enabled=True)
    bar.update()
    bar.update()
    bar.close()
    assert err.getvalue() == "\rscripted: 1/2 ep\rscripted: 2/2 ep\n"
    quiet = Terminal()
    monkeypatch.setattr(sys, "stderr", quiet)
    ev._Progress(2, "scripted", enabled=False).update()
    assert quiet.getvalue() == ""


def test_the_table_caption_explains_every_column(tiny_suite: Suite) -> None:
    import io

    from baselines.evaluate import print_table, table_caption, table_rows

    res = evaluate("random", [replace(tiny_suite, max_time=0.5)], 1, 0, progress=False)
    header, _ = table_rows(res["summary"])
    caption = table_caption()
    for column in header[1:]:
        assert f"{column}: " in caption, column
    for letter, outcome in (("g", "goal"), ("v", "violation"), ("d", "diverged")):
        assert f"{letter} {outcome}" in caption
    buf = io.StringIO()
    print_table(res, buf)
    assert "tiny" in buf.getvalue() and "fh cm" in buf.getvalue()


def _group_alive(pgid: int) -> list[str]:
    """Live (not zombie) processes of a process group."""
    import subprocess

    ps = subprocess.run(["ps", "-eo", "pgid=,stat=,pid=,args="], capture_output=True, text=True)
    rows = [line.split(None, 3) for line in ps.stdout.splitlines()]
    return [r[3] for r in rows if len(r) == 4 and r[0] == str(pgid) and not r[1].startswith("Z")]


def _group_gone(pgid: int, seconds: float = 5.0) -> list[str]:
    """:func:`_group_alive` once the group is empty, or after ``seconds`` (a worker that
    is still exiting, shown as ``[python]``, gets that long to finish)."""
    import time

    deadline = time.monotonic() + seconds
    while (alive := _group_alive(pgid)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return alive


def _ignores_sigint(pid: int) -> bool:
    """Whether process ``pid`` ignores SIGINT (a pool worker past its set-up does)."""
    import signal

    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    mask = next(int(line.split()[1], 16) for line in status.splitlines() if "SigIgn" in line)
    return bool(mask >> (signal.SIGINT - 1) & 1)


def _start_two_workers(
    out: Path, episodes: int, max_time: float, settle: float, robots: int = 1
) -> Any:
    """``evaluate --workers 2 --robots robots`` in a session of its own, ``settle`` s after
    both workers are set up (their SIGINT ignored: the parent handles Ctrl-C)."""
    import subprocess
    import time

    pytest.importorskip("baselines.backends", reason="the worker pool of baselines.backends")

    argv = ["--suite", "flat", "--episodes", str(episodes), "--max-time", str(max_time)]
    argv += ["--workers", "2", "--robots", str(robots)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "baselines.evaluate", *argv, "--no-progress", "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    ps = ["ps", "-o", "pid=,args=", "--ppid", str(proc.pid)]
    for _ in range(1200):  # until the pool's set-up is done (Ctrl-C before it: backends')
        rows = subprocess.run(ps, capture_output=True, text=True).stdout.splitlines()
        workers = [int(r.split()[0]) for r in rows if "multiprocessing.spawn" in r]
        if len(workers) >= 2 and all(_ignores_sigint(w) for w in workers):
            break
        if proc.poll() is not None:
            break
        time.sleep(0.1)
    time.sleep(settle)
    return proc


@pytest.mark.slow
@pytest.mark.parametrize("robots, episodes", [(1, 400), (8, 2000)])
def test_ctrl_c_with_two_workers_stops_them_and_writes_what_finished(
    tmp_path: Path, robots: int, episodes: int
) -> None:
    """One episode per worker at a time, and eight in lockstep; more episodes than either
    finishes before the Ctrl-C."""
    import os
    import signal

    out = tmp_path / "r.json"
    proc = _start_two_workers(out, episodes, max_time=4.0, settle=6.0, robots=robots)
    os.killpg(proc.pid, signal.SIGINT)  # what the terminal's Ctrl-C does
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert _group_gone(proc.pid) == []
    if "no episode finished" in err:  # a very slow machine: nothing to keep, nothing written
        assert not out.exists()
        return
    assert f"--resume {out}" in err
    data = load_results(out)
    assert data["config"]["partial"] is True
    done = [e["index"] for e in data["episodes"]]
    assert sorted(done + data["config"]["missing"]["flat"]) == list(range(episodes))


@pytest.mark.slow
def test_workers_die_with_a_killed_parent(tmp_path: Path) -> None:
    import os
    import signal
    import time

    proc = _start_two_workers(tmp_path / "r.json", episodes=3, max_time=60.0, settle=1.0)
    assert _group_alive(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    for _ in range(300):  # a bounded wait, not a timing claim
        if not _group_alive(proc.pid):
            break
        time.sleep(0.1)
    assert _group_alive(proc.pid) == []


@pytest.mark.parametrize("workers", [1, 2])
def test_robots_in_lockstep_give_every_episode_the_figures_of_a_run_one_at_a_time(
    tmp_path: Path, workers: int
) -> None:
    """--robots 2 over three episodes (two at once, the third taking the first free slot),
    inline and in two workers: episode for episode the one-at-a-time run (wall time apart)."""
    layouts = _three_layouts(tmp_path)
    one, two = tmp_path / "one.json", tmp_path / "two.json"
    assert main(_cli(layouts, one, "--robots", "1")) == 0
    assert main(_cli(layouts, two, "--robots", "2", "--workers", str(workers))) == 0
    a, b = load_results(one), load_results(two)
    assert _episodes(a) == _episodes(b) and a["summary"] == b["summary"]
    assert (a["config"]["robots"], b["config"]["robots"]) == (1, 2)


def test_ctrl_c_in_lockstep_keeps_the_episodes_that_finished(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Inline, two robots, three episodes: Ctrl-C as the third starts (in a slot freed by
    an episode that ended): the episodes that had ended are kept, the third is missing."""
    import baselines.evaluate as ev
    import baselines.rollout as rollout

    real = rollout.episode_steps

    def steps(env: Any, policy: Any, suite: Any, index: int, split: str = "test") -> Any:
        if index == 2:
            raise KeyboardInterrupt
        return real(env, policy, suite, index, split)

    monkeypatch.setattr(rollout, "episode_steps", steps)
    part = tmp_path / "part.json"
    assert main(_cli(_three_layouts(tmp_path), part, "--robots", "2")) == ev.EXIT_INTERRUPTED
    partial = load_results(part)
    kept = [e["index"] for e in partial["episodes"]]
    assert kept and set(kept) <= {0, 1}  # the three corridors are alike: 0 and 1 end together
    assert partial["config"]["missing"] == {"layouts": sorted({0, 1, 2} - set(kept))}


def test_a_failing_episode_in_lockstep_keeps_the_finished_ones(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any
) -> None:
    """The default path (robots in lockstep, inline): an episode that raises is named in one
    line, the episodes that had ended are written, the failed one is missing."""
    import baselines.evaluate as ev
    import baselines.rollout as rollout

    real = rollout.episode_steps

    def steps(env: Any, policy: Any, suite: Any, index: int, split: str = "test") -> Any:
        if index == 2:
            raise RuntimeError("the policy broke")
        return real(env, policy, suite, index, split)

    monkeypatch.setattr(rollout, "episode_steps", steps)
    out = tmp_path / "r.json"
    capsys.readouterr()
    assert main(_cli(_three_layouts(tmp_path), out, "--robots", "2")) == ev.EXIT_NOT_WRITTEN
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "RuntimeError: the policy broke" in err[0]
    data = load_results(out)
    kept = [e["index"] for e in data["episodes"]]
    assert kept and 2 not in kept
    assert data["config"]["missing"] == {"layouts": sorted({0, 1, 2} - set(kept))}
