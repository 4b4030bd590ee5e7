"""``benchmarks/throughput.py``'s plumbing on a tiny budget (no timing is asserted)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("stable_baselines3")  # the PPO figure needs the train extra

from benchmarks import throughput


def test_main_writes_every_figure_and_says_how_n_robots_are_run(tmp_path, capsys) -> None:
    out = tmp_path / "sub" / "throughput.json"
    argv = ["--seconds", "0.01", "--rounds", "1", "--episodes", "1", "--robots", "2"]
    assert throughput.main([*argv, "--ppo-steps", "4", "--json", str(out)]) == 0
    res = json.loads(out.read_text(encoding="utf-8"))
    batch, one = res["scripted"]["batch"], res["scripted"]["n1"]
    assert batch["robots"] == 2 and batch["mode"] == "lockstep" and "batched" in batch["note"]
    for fig in (one, batch):
        assert fig["robot_sim_s_per_cpu_s"] > 0 and fig["env_steps"] >= fig["robots"]
        assert fig["resets"] >= fig["robots"] and fig["reset_cpu_s"] >= 0
    rate = batch["robot_sim_s_per_cpu_s"]
    assert res["batch_speedup"] == pytest.approx(rate / one["robot_sim_s_per_cpu_s"])
    assert res["scripted_rtf_over_ant"] == pytest.approx(rate / res["ant"]["sim_s_per_cpu_s"])
    ppo = res["ppo"]
    assert ppo["samples_per_cpu_s"] > 0 and ppo["sim_s_per_cpu_s"] > 0
    assert ppo["rounds"]["samples"] == [4.0] and len(ppo["rounds"]["sim_s"]) == 1
    vec = res["ppo_vector"]
    assert vec["samples_per_cpu_s"] > 0 and vec["sim_s_per_cpu_s"] > 0 and vec["n_envs"] == 8
    assert vec["rounds"]["samples"] == [8.0]  # one rollout of 8 robots: at least 4 samples
    physics = res["physics"]
    assert physics["same_trajectory"] and physics["control_steps"] > 0
    ant = res["ant"]["sim_s_per_cpu_s"]
    assert res["physics_over_ant"] == pytest.approx(physics["sim_s_per_cpu_s"] / ant)
    assert {"machine", "versions", "source"} <= set(res)
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--seconds", "0"], "--seconds"),
        (["--seconds", "nan"], "--seconds"),
        (["--episodes", "true"], "--episodes"),
        (["--rounds", "2.5"], "--rounds"),
        (["--robots", "0"], "--robots"),
        (["--json", "."], "--json"),
    ],
)
def test_bad_flags_are_one_line_errors_before_any_work(argv, flag, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        throughput.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "error:" in err and flag in err
