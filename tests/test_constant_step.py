"""The constant step probe: baselines.handwritten.ConstantStep and benchmarks.constant_step."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.handwritten import ConstantStep
from baselines.policies import FOOTHOLD_ID
from benchmarks import constant_step
from frog_env.envs.residual_v0 import STEP_RESIDUAL_SCALE


def test_constant_step_acts_the_same_on_every_leg_whatever_it_sees() -> None:
    pol = ConstantStep(0.015)
    assert pol.env_id == FOOTHOLD_ID and pol.name == "constant_step_+1.5cm"
    for obs in (np.zeros(10, np.float32), np.full(30, 7.0, np.float32)):
        act = pol.act(obs)
        assert (
            act.dtype == np.float32
            and act.tolist() == [np.float32(0.015 / STEP_RESIDUAL_SCALE)] * 4
        )
    act[:] = 9.0  # the caller's copy
    assert pol.act(np.zeros(3, np.float32))[0] == np.float32(0.15)
    assert not ConstantStep().act(np.zeros(3, np.float32)).any()  # 0: the paper's controller


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), True, "0.01", None, 0.2, -0.11])
def test_constant_step_refuses_what_is_not_a_step_within_one_action_unit(bad) -> None:
    with pytest.raises(ValueError, match="step"):
        ConstantStep(bad)


def test_constant_step_cli_names_a_bad_step(capsys) -> None:
    with pytest.raises(SystemExit):
        constant_step.main(["--suite", "dense", "--steps", "0.5"])
    assert "step must be within" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        constant_step.main(["--suite", "nosuch", "--steps", "0.01"])
    assert "nosuch" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        constant_step.main(["--suite", "dense", "--steps", "0.01", "--episodes", "0"])
    assert "--episodes" in capsys.readouterr().err


def test_constant_step_table_pairs_each_constant_with_the_baseline() -> None:
    def res(successes: list[bool]) -> dict:
        eps = [
            {
                "suite": "s",
                "split": "train",
                "index": k,
                "success": ok,
                "outcome": "goal" if ok else "fell",
            }
            for k, ok in enumerate(successes)
        ]
        return {"episodes": eps}

    base = res([False] * 10 + [True] * 10)
    text = constant_step.table(base, {0.015: res([True] * 20), -0.03: res([False] * 20)})
    lines = text.splitlines()
    assert lines[0].split() == ["step", "(cm)", "s", "total"]
    assert lines[1].split()[:2] == ["+1.5", "+50"] and lines[2].split()[:2] == ["-3.0", "-50"]


def test_a_constant_step_runs_the_same_in_evaluation_workers_as_inline() -> None:
    # A spec rebuilds a policy with no arguments: a ConstantStep(0.03) sent to workers by its
    # spec ran the paper's controller there (step 0), so `--workers 2` probed nothing.
    from baselines.evaluate import evaluate

    pol = ConstantStep(0.03)
    assert pol.spec is None and ConstantStep().spec == "baselines.handwritten:ConstantStep"
    run = {"episodes": 2, "seed": 0, "split": "train", "progress": False, "max_time": 3.0}
    inline = evaluate(pol, ["flat"], workers=1, **run)
    pooled = evaluate(pol, ["flat"], workers=2, **run)
    base = evaluate("scripted", ["flat"], workers=1, **run)
    dist = [[e["distance"] for e in r["episodes"]] for r in (inline, pooled, base)]
    assert dist[0] == dist[1] != dist[2]
