"""The sensitivity benchmark's pieces (the benchmark itself is a script, not a test)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.handwritten import ConstantStep
from benchmarks.sensitivity import compare


def test_compare_counts_changed_outcomes_per_suite() -> None:
    def res(outcomes: list[str]) -> dict:
        eps = [
            {"suite": "s", "layout": f"s-{k}", "outcome": o, "success": o == "goal"}
            for k, o in enumerate(outcomes)
        ]
        return {"episodes": eps}

    out = compare(
        res(["goal", "goal", "fell", "violation"]), res(["goal", "fell", "fell", "goal"]), ["s"]
    )
    assert out["s"] == {
        "episodes": 4,
        "success_baseline": 0.5,
        "success_residual": 0.5,
        "outcome_changed": 0.5,
        "success_changed": 0.5,
    }


def test_main_reports_both_policies_on_the_same_episodes(monkeypatch, tmp_path, capsys) -> None:
    import json

    from benchmarks import sensitivity

    calls = []

    def fake_evaluate(policy, suites, episodes, **kw):
        calls.append((policy, tuple(suites), episodes, kw))
        ok = isinstance(policy, ConstantStep)
        eps = [{"suite": "flat", "layout": "flat-0", "outcome": "goal" if ok else "fell"}]
        return {"episodes": [{**e, "success": e["outcome"] == "goal"} for e in eps]}

    monkeypatch.setattr(sensitivity, "evaluate", fake_evaluate)
    out = tmp_path / "s.json"
    sensitivity.main(["--suite", "flat", "--episodes", "1", "--json", str(out)])
    assert [c[2] for c in calls] == [1, 1] and calls[0][3] == calls[1][3]
    assert calls[1][0].step == 0.001
    assert json.loads(out.read_text())["suites"]["flat"]["success_changed"] == 1.0
    assert "1 of 1" in capsys.readouterr().out


def test_zone_touch_classes_follow_the_planned_foothold() -> None:
    from benchmarks.zone_touches import classify_touch, touched_zone
    from frog_env.terrain import Layout, Obstacle

    zone = (2.0, 2.3)
    assert classify_touch(1.9, zone) == ("ahead at near edge", pytest.approx(0.1))
    assert classify_touch(2.35, zone) == ("short of far edge", pytest.approx(0.05))
    assert classify_touch(2.26, zone) == ("planned inside", pytest.approx(-0.04))
    layout = Layout(4.0, "mark", (Obstacle(2.0, 2.3, 0.1, 0.5),))
    assert touched_zone(layout, 2.1, 0.3) == layout.obstacles[0]
    assert touched_zone(layout, 2.1, -0.3) is None


def test_a_zone_touch_is_a_landing_only_if_the_foot_came_down_from_a_swing() -> None:
    from benchmarks.zone_touches import SWING_RISE, ZoneTouch

    def touch(rise: float) -> ZoneTouch:
        return ZoneTouch("sparse-0", "violation", "RH", False, "walk", 36.58, 6.25, 6.346,
                         (6.34, 6.6), 0.09, "ahead at near edge", rise, 6.266)  # fmt: skip

    assert touch(SWING_RISE).how == "landed" and touch(0.004).how == "slid"


def test_zone_touches_refuses_other_policies_and_skips_clean_episodes(tmp_path, capsys) -> None:
    import json

    from benchmarks.zone_touches import main

    path = tmp_path / "r.json"
    episode = {"suite": "flat", "split": "test", "index": 0, "violations": 0}
    base = {"episodes": [episode], "summary": {}, "config": {}}
    path.write_text("{}")
    with pytest.raises(SystemExit):
        main([str(path)])
    assert "not a baselines.evaluate results file" in capsys.readouterr().err
    path.write_text(json.dumps({**base, "policy": {"spec": "blind"}}))
    with pytest.raises(SystemExit):
        main([str(path)])
    assert "'blind'" in capsys.readouterr().err
    path.write_text(json.dumps({**base, "policy": {"spec": "scripted"}}))
    out = main([str(path)])
    assert out["touches"] == [] and "0 touches in 0 episodes" in capsys.readouterr().out


def test_scripted_rate_reports_simulated_over_cpu_time(monkeypatch, tmp_path, capsys) -> None:
    import json
    import time

    from benchmarks import scripted_rate

    with pytest.raises(SystemExit):
        scripted_rate.main(["--episodes", "0"])
    assert "--episodes must be >= 1, got 0" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        scripted_rate.main(["--suite", "nowhere"])
    assert "nowhere" in capsys.readouterr().err

    def short_episode(env, policy, suite, index):  # the timing, not the physics, under test
        time.sleep(0.01)
        return {"duration": 2.0}

    monkeypatch.setattr(scripted_rate, "run_episode", short_episode)
    out = tmp_path / "rate.json"
    assert scripted_rate.main(["--suite", "flat", "--episodes", "2", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    flat = res["suites"]["flat"]
    assert flat["episodes"] == 2 and flat["simulated_s"] == 4.0
    assert flat["realtime_factor_wall"] == pytest.approx(4.0 / flat["wall_s"])
    assert flat["wall_s"] >= 0.02 and set(res["source"]) == {"commit", "modified"}
    assert "x" in capsys.readouterr().out


def test_paired_counts_gains_losses_and_outcomes_on_shared_episodes(tmp_path, capsys) -> None:
    import json

    from benchmarks import paired

    def res(outcomes: list[str], first: int = 0) -> dict:
        eps = [
            {
                "suite": "s",
                "split": "test",
                "index": first + k,
                "outcome": o,
                "success": o in ("goal", "stopped"),
            }
            for k, o in enumerate(outcomes)
        ]
        return {"episodes": eps, "summary": {}, "config": {}}

    a = res(["goal", "fell", "violation", "goal", "goal"])
    b = res(["fell", "goal", "stopped", "goal"])  # index 4 missing: not paired
    rows = paired.paired(a, b)
    assert rows["s"] == rows["total"]
    s = rows["s"]
    counts = (s["episodes"], s["success_a"], s["success_b"], s["gained"], s["lost"])
    assert counts == (4, 2, 3, 2, 1)
    assert (s["fell_a"], s["fell_b"], s["violation_a"], s["stopped_b"]) == (1, 1, 1, 1)
    with pytest.raises(ValueError, match="share no episode"):
        paired.paired(a, res(["goal"], first=10))
    pa, pb = tmp_path / "a.json", tmp_path / "b.json"
    pa.write_text(json.dumps(a))
    pb.write_text(json.dumps(b))
    paired.main([str(pa), str(pb)])
    assert "s               4    2>3      2   1" in capsys.readouterr().out
    diff, lo, hi = paired.difference(s)
    assert diff == pytest.approx(25.0) and lo < 0.0 < hi  # 2 gained, 1 lost of 4
    same = dict(s, gained=0, lost=0)
    assert paired.difference(same)[0] == 0.0 and paired.difference(same)[1] < 0.0


def test_paired_over_seeds_gives_each_seed_their_iqm_and_the_boards_pooled_interval(
    tmp_path, capsys
) -> None:
    import json

    from baselines import stats
    from benchmarks import paired

    def res(successes: list[bool], first: int = 0) -> dict:
        eps = [
            {
                "suite": "s",
                "split": "test",
                "index": first + k,
                "outcome": "goal" if ok else "fell",
                "success": ok,
            }
            for k, ok in enumerate(successes)
        ]
        return {"episodes": eps, "summary": {}, "config": {}}

    base = [False] * 10 + [True] * 10
    seeds = [[True] * 4 + base[4:], [True] * 6 + base[6:], [True] * 8 + base[8:] + [True]]
    rows = paired.over_seeds(res(base), [res(x) for x in seeds])
    s = rows["s"]
    assert s["episodes"] == 20  # the third seed's 21st episode is not in the others
    assert s["differences"] == pytest.approx([20.0, 30.0, 40.0])
    assert s["iqm"] == pytest.approx(stats.iqm([20.0, 30.0, 40.0]))
    pairs = [(np.array(x[:20]), np.array(base)) for x in seeds]
    assert s["pooled"] == pytest.approx(tuple(100 * v for v in stats.pooled_paired_interval(pairs)))
    with pytest.raises(ValueError, match="share no episode"):
        paired.over_seeds(res(base), [res(base, first=100)])
    with pytest.raises(ValueError, match="at least one"):
        paired.over_seeds(res(base), [])
    files = []
    for k, x in enumerate([base, *seeds]):
        files.append(tmp_path / f"r{k}.json")
        files[-1].write_text(json.dumps(res(x)))
    paired.main([str(f) for f in files])
    out = capsys.readouterr().out
    assert "== 3 seeds" in out and "+20  +30  +40" in out


def test_action_stats_are_magnitudes_over_steps_and_components() -> None:
    from benchmarks.actions import action_stats

    acts = [np.array([0.0, -0.2], np.float32), np.array([0.05, 0.0], np.float32)]
    out = action_stats(acts, scale=0.10, threshold=0.1)
    assert out["steps"] == 2 and out["max_abs"] == pytest.approx(0.2)
    assert out["mean_abs"] == pytest.approx(0.0625)
    assert out["share_above"] == 0.5  # the first step only
    assert out["max_abs_physical"] == pytest.approx(0.02)
    assert "mean_abs_physical" not in action_stats(acts)
    with pytest.raises(ValueError, match="no actions"):
        action_stats([])


def test_recording_policy_keeps_a_copy_of_each_action() -> None:
    from baselines.policies import RandomResidualPolicy
    from benchmarks.actions import RecordingPolicy

    rec = RecordingPolicy(RandomResidualPolicy())
    rec.reset(3)
    a = rec.act(np.zeros(3, np.float32))
    a[:] = 9.0  # the caller's array, not the record
    assert len(rec.actions) == 1 and np.all(np.abs(rec.actions[0]) <= 1.0)
    assert (rec.name, rec.env_id) == ("random", RandomResidualPolicy.env_id)


def test_actions_main_names_a_bad_policy_or_suite(capsys) -> None:
    from benchmarks.actions import main

    assert main(["nonsense"]) == 2
    assert "'nonsense'" in capsys.readouterr().err
    assert main(["scripted", "--suite", "nope"]) == 2
    assert "'nope'" in capsys.readouterr().err


def test_actions_main_prints_and_writes_every_policy(monkeypatch, tmp_path, capsys) -> None:
    import json

    from benchmarks import actions

    def fake_measure(policy, spec, suites, episodes, seed, split, threshold):
        assert policy.name == spec
        assert (tuple(suites), episodes, seed, split) == (("dense",), 6, 25, "validation")
        stats = actions.action_stats([np.full(4, 0.03, np.float32)], 0.10, threshold)
        return {"spec": spec, "env_id": "x", "unit": "m", "scale": 0.10, "episodes": 6,
                "successes": 4, **stats}  # fmt: skip

    monkeypatch.setattr(actions, "measure", fake_measure)
    out = tmp_path / "a.json"
    assert actions.main(["scripted", "random", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "0.0030 / 0.0030 / 0.0030 m" in text and "4/6" in text
    assert [p["spec"] for p in json.loads(out.read_text())["policies"]] == ["scripted", "random"]


def test_a_failed_benchmark_write_keeps_the_previous_file(monkeypatch, tmp_path) -> None:
    """Benchmarks write through results_io: a write that fails leaves the old file intact."""
    import os

    from baselines import results_io
    from benchmarks import sensitivity

    def fake_evaluate(policy, suites, episodes, **kw):
        ep = {"suite": "flat", "layout": "flat-0", "outcome": "goal", "success": True}
        return {"episodes": [ep]}

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sensitivity, "evaluate", fake_evaluate)
    monkeypatch.setattr(results_io.os, "replace", full_disk)
    out = tmp_path / "s.json"
    out.write_text('{"old": 1}\n')
    with pytest.raises(OSError, match="No space left"):
        sensitivity.main(["--suite", "flat", "--episodes", "1", "--json", str(out)])
    assert out.read_text() == '{"old": 1}\n'
    assert os.listdir(tmp_path) == ["s.json"]  # no temporary file left behind


def test_saturation_reruns_each_episode_and_reports_shares_per_outcome(tmp_path, capsys) -> None:
    import json

    from benchmarks import saturation

    path = tmp_path / "r.json"
    path.write_text("{}")
    with pytest.raises(SystemExit):
        saturation.main([str(path)])
    assert "not a baselines.evaluate results file" in capsys.readouterr().err
    episode = {"suite": "weak", "split": "validation", "index": 0, "seed": 0}
    results = {"episodes": [episode], "summary": {}, "config": {}, "policy": {"spec": "scripted"}}
    path.write_text(json.dumps(results))
    out = tmp_path / "s.json"
    assert saturation.main([str(path), "--tail", "1", "--json", str(out)]) == 0
    (row,) = json.loads(out.read_text())["episodes"]
    assert row["index"] == 0 and row["outcome"] in capsys.readouterr().out
    for key in ("hip", "knee", "hip_tail", "knee_tail"):
        assert 0.0 <= row[key] <= 1.0


def test_side_by_side_names_a_bad_checkout(tmp_path, capsys) -> None:
    from benchmarks import side_by_side

    with pytest.raises(SystemExit):
        side_by_side.main([str(tmp_path), "--pairs", "1"])
    assert f"other={str(tmp_path)!r} is not a frog-env checkout" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        side_by_side.main([str(tmp_path), "--n", "0"])
    assert "--n: '0' must be in [1, 1024]" in capsys.readouterr().err


def test_side_by_side_pairs_two_workers_and_reports_the_median(monkeypatch, tmp_path) -> None:
    """The pairing logic with stand-in workers (the real ones are the benchmark)."""
    import json
    import subprocess
    import sys

    from benchmarks import side_by_side

    rates = iter([(30.0, 1.0), (20.0, 1.0), (25.0, 1.0), (25.0, 1.0)])

    def fake_launch(tree, core, n, steps):
        sim, cpu = next(rates)
        code = f"print({json.dumps(json.dumps({'robot_sim_s': sim, 'cpu_s': cpu}))})"
        return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)

    monkeypatch.setattr(side_by_side, "_launch", fake_launch)
    res = side_by_side.compare(tmp_path, 2, 1, 2)
    assert [r["ratio"] for r in res["pairs"]] == [1.5, 1.0]
    assert [r["core"] for r in res["pairs"]] == [0, 1]
    assert res["median_ratio"] == 1.25


def test_fall_modes_angles_and_push_direction() -> None:
    import math

    from benchmarks.fall_modes import last_push, roll_pitch_yaw

    half = math.radians(30) / 2
    assert roll_pitch_yaw([math.cos(half), math.sin(half), 0, 0])[0] == pytest.approx(
        math.radians(30)
    )
    r, p, y = roll_pitch_yaw([math.cos(half), 0, math.sin(half), 0])
    assert p == pytest.approx(math.radians(30)) and abs(r) < 1e-12 and abs(y) < 1e-12
    pert = {"push_times": [1.0, 2.0, 5.0], "push_forces": [[300, 0], [0, -400], [500, 0]]}
    assert last_push(pert, 0.5, 0.0) is None
    assert last_push(pert, 2.5, 0.0) == (0.5, True)  # the 2 s push, across the heading
    assert last_push(pert, 2.5, math.pi / 2) == (0.5, False)  # along it, once turned 90 deg
    assert last_push(pert, 6.0, 0.0) == (1.0, False)
    assert last_push({}, 6.0, 0.0) is None


def test_fall_modes_reruns_the_fallen_episodes_with_the_files_policy(tmp_path, capsys) -> None:
    import json

    from benchmarks import fall_modes

    path = tmp_path / "r.json"
    fell = {"suite": "pushed", "split": "validation", "index": 9, "seed": 0, "outcome": "fell"}
    goal = {"suite": "pushed", "split": "validation", "index": 1, "seed": 0, "outcome": "goal"}
    results = {"episodes": [fell, goal], "summary": {}, "config": {}}
    for policy in (None, {"spec": None}, "scripted"):  # no policy, one without a spec, junk
        if policy is not None:
            results["policy"] = policy
        path.write_text(json.dumps(results))
        with pytest.raises(SystemExit):
            fall_modes.main([str(path)])
        assert "no spec" in capsys.readouterr().err
    results["policy"] = {}
    results["policy"]["spec"] = "scripted"
    path.write_text(json.dumps(results))
    out = tmp_path / "f.json"
    assert fall_modes.main([str(path), "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["episodes"]
    assert [r["outcome"] for r in rows] == ["fell", "goal"]  # validation 9 falls at 1.8 s
    assert rows[0]["mode"] in ("roll", "pitch") and rows[0]["push_before_s"] is not None
    line = capsys.readouterr().out.splitlines()[2].split()
    assert line[:3] == ["pushed", "2", "1"] and float(line[-1]) == pytest.approx(
        rows[0]["speed_before"], abs=0.006
    )
