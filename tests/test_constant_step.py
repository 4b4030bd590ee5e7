"""The constant probes: baselines.handwritten.ConstantStep and ConstantAmplitude, and
benchmarks.constant_step and constant_amplitude."""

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


def test_constant_amplitude_signs_follow_its_shape_and_size() -> None:
    from baselines.handwritten import AMPLITUDE_SHAPES, ConstantAmplitude
    from baselines.policies import AMPLITUDE_ID
    from frog_env.envs.residual_v0 import AMPLITUDE_RESIDUAL_SCALE

    assert not ConstantAmplitude().act(np.zeros(3, np.float32)).any()  # the paper's controller
    assert ConstantAmplitude().spec == "baselines.handwritten:ConstantAmplitude"
    unit = np.float32(0.02 / AMPLITUDE_RESIDUAL_SCALE)
    for shape in AMPLITUDE_SHAPES:
        pol = ConstantAmplitude(shape, 0.02)
        act = pol.act(np.zeros(5, np.float32)).reshape(4, 2)  # (theta+, theta-) per leg
        assert pol.env_id == AMPLITUDE_ID and pol.spec is None and act.dtype == np.float32
        assert set(np.abs(act).ravel()) <= {0.0, unit}
    spread = ConstantAmplitude("spread", 0.02).act(np.zeros(1, np.float32)).reshape(4, 2)
    assert spread[:2].tolist() == [[unit, -unit]] * 2  # front feet land further forward
    assert spread[2:].tolist() == [[-unit, unit]] * 2  # hind feet push off further back
    longer = ConstantAmplitude("longer", -0.02).act(np.zeros(1, np.float32))
    assert longer.tolist() == [-unit] * 8


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [({"shape": "wide"}, "shape"), ({"size": 0.06}, "size"), ({"size": float("nan")}, "size")],
)
def test_constant_amplitude_refuses_an_unknown_shape_or_a_size_beyond_one_unit(
    kwargs, word
) -> None:
    from baselines.handwritten import ConstantAmplitude

    with pytest.raises(ValueError, match=word):
        ConstantAmplitude(**kwargs)


def test_constant_amplitude_cli_names_a_bad_shape(capsys) -> None:
    from benchmarks import constant_amplitude

    with pytest.raises(SystemExit):
        constant_amplitude.main(["--suite", "weak", "--shapes", "wide", "--size", "0.02"])
    assert "shape='wide'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        constant_amplitude.main(["--suite", "weak", "--shapes", "spread", "--size", "1"])
    assert "size must be within" in capsys.readouterr().err


def test_tempo_scales_both_gait_periods_and_keeps_the_paper_at_one() -> None:
    from baselines.handwritten import Tempo
    from frog_env.controller import ControllerConfig

    paper = ControllerConfig()
    assert Tempo().env_kwargs["controller"] == paper  # scale 1: the same config
    assert Tempo().spec == "baselines.handwritten:Tempo" and Tempo(1.25).spec is None
    cfg = Tempo(1.25).env_kwargs["controller"]
    for slow, base in ((cfg.trot, paper.trot), (cfg.walk, paper.walk)):
        assert slow.period == pytest.approx(1.25 * base.period)
        assert slow.duty_factor == pytest.approx(base.duty_factor)
    assert not Tempo(0.8).act(np.zeros(3, np.float32)).any()  # the zero residual


@pytest.mark.parametrize("bad", [0.4, 2.5, float("nan"), True, "1"])
def test_tempo_refuses_a_scale_outside_its_range(bad) -> None:
    from baselines.handwritten import Tempo

    with pytest.raises(ValueError, match="scale"):
        Tempo(bad)


def test_tempo_cli_names_a_bad_scale(capsys) -> None:
    from benchmarks import tempo

    with pytest.raises(SystemExit):
        tempo.main(["--suite", "weak", "--scales", "3"])
    assert "scale must be in [0.5, 2.0], got 3.0" in capsys.readouterr().err
