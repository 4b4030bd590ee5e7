"""Tests of the off-policy learners (``train.sac``, ``train.td3``; issue 25): a tiny run of
each end to end, the zero action at t = 0, the safe export and load of their actors (same
actions as SB3's own model), ``convert --trust-pickle``, refused flags and refused
tampering of ``policy.json``.

The runs train 96 steps on 1.5 m corridors, with one-episode validations (a few seconds
each); the other tests reuse their run folders or build untrained models.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from baselines import model_io  # noqa: E402
from baselines.evaluate import main as evaluate_main  # noqa: E402
from baselines.policies import (  # noqa: E402
    FOOTHOLD_ID,
    PolicyLoadError,
    SB3Policy,
    load_policy,
)
from frog_env.terrain import Layout  # noqa: E402
from train import offpolicy, offpolicy_config, run_folder  # noqa: E402
from train.vec_lockstep import per_process  # noqa: E402

TINY_ARGS = [
    "--env", FOOTHOLD_ID, "--timesteps", "96", "--seed", "3", "--eval-freq", "48",
    "--eval-episodes", "1", "--goal-x", "1.5", "--suites", "flat", "sparse",
    "--eval-suites", "flat", "--learning-starts", "32", "--batch-size", "16",
    "--buffer-size", "256", "--net-arch", "32", "32", "--no-progress",
]  # fmt: skip
SAFE_FILES = {model_io.POLICY_JSON, model_io.POLICY_WEIGHTS, model_io.VECNORMALIZE_NPZ}
ALGORITHMS = {"sac": "SAC", "td3": "TD3"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A tiny run folder of each learner: SAC through its command line (two envs in
    subprocesses), TD3 in this process (one env)."""
    base = tmp_path_factory.mktemp("offpolicy")
    sac = base / "sac"
    proc = subprocess.run(
        [sys.executable, "-m", "train.sac", *TINY_ARGS, "--n-envs", "2", "--out", str(sac)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"run saved to {sac}" in proc.stdout
    # the default --lockstep 0 was resolved before the run and recorded as it ran
    args = json.loads((sac / "config.json").read_text())["args"]
    assert args["lockstep"] == per_process(2, 0) >= 1
    td3 = offpolicy.main("td3", [*TINY_ARGS, "--n-envs", "1", "--out", str(base / "td3")])
    return {"sac": sac, "td3": td3}


def _foothold_vec_env() -> Any:
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: gym.make(FOOTHOLD_ID)])


def _observations(n: int = 32, scale: float = 50.0) -> np.ndarray:
    shape = gym.make(FOOTHOLD_ID).observation_space.shape
    return np.random.default_rng(0).normal(0.0, scale, size=(n, *shape)).astype(np.float32)


def _model(algo: str, *extra: str) -> Any:
    """An untrained model as ``train.<algo>`` builds it (defaults of the foothold id)."""
    args = offpolicy_config.parse_args(algo, ["--buffer-size", "64", *extra])
    return offpolicy.BUILDERS[algo](args, _foothold_vec_env())


def _randomise_actor(model: Any) -> None:
    """Random weights in the actor, so that exported actions are far from zero."""
    import torch

    gen = torch.Generator().manual_seed(0)
    with torch.no_grad():
        for p in model.actor.parameters():
            p.copy_(torch.randn(p.shape, generator=gen) * 0.3)


def _sb3_actions(run: Path, algo: str, obs: np.ndarray) -> np.ndarray:
    """SB3's own deterministic actions (``SAC.load``/``TD3.load``, ``VecNormalize.load``),
    row by row as an evaluation acts."""
    from stable_baselines3 import SAC, TD3
    from stable_baselines3.common.vec_env import VecNormalize

    model = {"sac": SAC, "td3": TD3}[algo].load(run / "model.zip", device="cpu")
    venv = VecNormalize.load(str(run / "vecnormalize.pkl"), _foothold_vec_env())
    venv.training = False
    rows = [model.predict(venv.normalize_obs(o), deterministic=True)[0] for o in obs]
    venv.close()
    return np.stack(rows)


# --------------------------------------------------------------------------- runs


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_a_run_writes_a_complete_run_folder(runs: dict[str, Path], algo: str) -> None:
    run = runs[algo]
    names = {p.name for p in run.iterdir()}
    assert {"config.json", "model.zip", "vecnormalize.pkl", "progress.csv"} | SAFE_FILES <= names
    assert {"learning_curve.csv", "learning_curve.png", "best"} <= names
    assert any(n.startswith("events.out.tfevents") for n in names)
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["algo"] == algo and cfg["env_id"] == FOOTHOLD_ID and cfg["normalize"] is True
    assert cfg["command"].startswith(f"python -m train.{algo} --env")
    assert cfg["args"]["timesteps"] == 96 and cfg["args"]["learning_starts"] == 32
    assert cfg["learner"]["algorithm"] == ALGORITHMS[algo]
    assert run_folder.finished_reason(cfg) is None and cfg["timesteps_done"] == 96
    assert set(cfg["train_suites"]) == {"flat", "sparse"}
    lines = (run / "learning_curve.csv").read_text().splitlines()
    assert lines[0] == run_folder.CURVE_HEADER
    assert [int(line.split(",")[0]) for line in lines[1:]] == [0, 48, 96]
    progress = (run / "progress.csv").read_text().splitlines()[0].split(",")
    assert "eval/mean_reward" in progress and "train/critic_loss" in progress
    best = json.loads((run / "best" / "config.json").read_text())["checkpoint"]
    assert best == cfg["best_checkpoint"]
    doc = json.loads((run / model_io.POLICY_JSON).read_text())
    assert (
        doc["algorithm"] == ALGORITHMS[algo] and doc["policy_class"] == f"{doc['algorithm']}Policy"
    )
    assert doc["policy_kwargs"]["net_arch"] == [32, 32]


def test_sac_holds_its_entropy_target_at_the_initial_noise(runs: dict[str, Path]) -> None:
    """``--target-entropy initial`` (the foothold default): 4 Gaussians of std e^-3."""
    learner = json.loads((runs["sac"] / "config.json").read_text())["learner"]
    assert learner["target_entropy"] == pytest.approx(4 * (0.5 * np.log(2 * np.pi * np.e) - 3))


def test_both_start_from_the_baseline(runs: dict[str, Path]) -> None:
    """The t = 0 validation of both runs is the same episode with action 0: the scripted
    controller's, to the last bit."""
    first = [(runs[a] / "learning_curve.csv").read_text().splitlines()[1] for a in ("sac", "td3")]
    assert first[0] == first[1] and first[0].startswith("0,")


# --------------------------------------------------------------------------- zero action


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_the_untrained_deterministic_action_is_exactly_zero(algo: str) -> None:
    obs = _observations()
    model = _model(algo)
    actions, _ = model.predict(obs, deterministic=True)
    assert np.array_equal(actions, np.zeros_like(actions))
    if algo == "td3":  # the target actor, which the critic's targets use, too
        import torch

        target = model.policy.actor_target(torch.as_tensor(obs)).detach().numpy()
        assert np.array_equal(target, np.zeros_like(target))
    raw = _model(algo, "--no-zero-init-actor")
    assert np.any(raw.predict(obs, deterministic=True)[0] != 0.0)


def test_sac_noise_starts_at_log_std_init_in_every_state() -> None:
    import torch

    model = _model("sac", "--log-std-init", "-2.5")
    _, log_std, _ = model.actor.get_action_dist_params(torch.as_tensor(_observations()))
    assert torch.equal(log_std, torch.full_like(log_std, -2.5))


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_warm_up_explores_around_the_baseline(algo: str) -> None:
    """During ``learning_starts`` the actions are the policy's plus its noise (std 0.05: 5
    mm of step length), not SB3's uniform draws over [-1, 1] (0.10 m)."""
    model = _model(algo, "--learning-starts", "1000")
    model._setup_learn(1000)  # as learn() does before collecting
    model._last_obs = _observations(1)  # what collect_rollouts acts on
    actions = np.stack(
        [model._sample_action(model.learning_starts, model.action_noise, 1)[0] for _ in range(200)]
    )
    assert model.num_timesteps < model.learning_starts
    assert 0.02 < actions.std() < 0.08 and np.abs(actions).max() < 0.3


# --------------------------------------------------------------------------- safe form


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_safe_round_trip_acts_as_the_in_memory_model(algo: str, tmp_path: Path) -> None:
    """An actor with random weights, exported and loaded without unpickling: the same
    deterministic actions as the SB3 model in memory, batched and row by row."""
    model = _model(algo)
    _randomise_actor(model)
    cfg = {"env_id": FOOTHOLD_ID, "env_kwargs": {}, "normalize": False, "algo": algo}
    (tmp_path / "config.json").write_text(json.dumps(cfg))
    model_io.export_policy(model, tmp_path, None, env_id=FOOTHOLD_ID)
    policy = load_policy(str(tmp_path))
    assert isinstance(policy, SB3Policy) and policy.vecnorm is None
    assert type(policy.model).__module__ == f"stable_baselines3.{algo}.policies"
    obs = _observations(scale=3.0)
    expected, _ = model.predict(obs, deterministic=True)
    assert np.abs(expected).max() > 0.1
    assert np.array_equal(policy.model.predict(obs, deterministic=True)[0], expected)
    rows = np.stack([model.predict(o, deterministic=True)[0] for o in obs])
    assert np.array_equal(np.stack([policy.act(o) for o in obs]), rows)
    state = model_io.load_weights(tmp_path / model_io.POLICY_WEIGHTS)
    assert state.keys() == model.actor.state_dict().keys()  # the actor only: no critic


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_a_trained_run_loads_safely_and_acts_as_sb3(runs: dict[str, Path], algo: str) -> None:
    obs = _observations(16, scale=3.0)
    for folder in (runs[algo], runs[algo] / "best"):
        policy = load_policy(str(folder))
        assert isinstance(policy.vecnorm, model_io.NormStats)
        ours = np.stack([policy.act(o) for o in obs])
        assert np.array_equal(ours, _sb3_actions(folder, algo, obs))


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_evaluate_cli_runs_a_run_folder(runs: dict[str, Path], algo: str, tmp_path: Path) -> None:
    layout = tmp_path / "tiny.json"
    Layout(goal_x=1.0, mode="mark").to_json(layout)
    out = tmp_path / "results.json"
    argv = ["--policy", str(runs[algo]), "--layout", str(layout), "--no-progress"]
    assert evaluate_main([*argv, "--out", str(out)]) == 0
    (episode,) = json.loads(out.read_text())["episodes"]
    assert episode["outcome"] in ("goal", "timeout", "fell", "violation")


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_convert_rewrites_the_safe_form_of_a_trusted_run(
    runs: dict[str, Path], algo: str, tmp_path: Path
) -> None:
    run = tmp_path / "run"
    shutil.copytree(runs[algo], run)
    obs = _observations(8, scale=3.0)
    before = np.stack([load_policy(str(run / "best")).act(o) for o in obs])
    for folder in (run, run / "best"):
        for name in SAFE_FILES:
            (folder / name).unlink()
    with pytest.raises(PolicyLoadError, match="only in SB3's pickle form"):
        load_policy(str(run))
    trusted = load_policy(str(run / "best"), trust_pickle=True)  # SAC.load / TD3.load
    assert np.array_equal(np.stack([trusted.act(o) for o in obs]), before)
    assert model_io.main(["convert", str(run), "--trust-pickle"]) == 0
    after = np.stack([load_policy(str(run / "best")).act(o) for o in obs])
    assert np.array_equal(before, after)
    cfg = json.loads((run / "config.json").read_text())
    (run / "config.json").write_text(json.dumps({**cfg, "algo": "dqn"}))
    with pytest.raises(model_io.ModelFileError, match=r"config\.json: algo 'dqn' is not one of"):
        model_io.convert_folder(run)


# --------------------------------------------------------------------------- refusals


TAMPERING = [
    (lambda d, a: d.update(algorithm="TD3" if a == "SAC" else "SAC"), "policy_class"),
    (lambda d, a: d.update(policy_class="ActorCriticPolicy"), "policy_class"),
    (lambda d, a: d.update(algorithm="DQN"), "algorithm 'DQN' is not one of"),
    (lambda d, a: d.update(algorithm="PPO", policy_class="ActorCriticPolicy"), "exactly the keys"),
    (lambda d, a: d["policy_kwargs"].update(log_std_init=-3.0), "exactly the keys"),
    (lambda d, a: d["policy_kwargs"].update(activation_fn="os.system"), "activation_fn"),
    (lambda d, a: d["policy_kwargs"].update(net_arch=[32]), "is not in policy.json's net"),
    (lambda d, a: d["policy_kwargs"].update(net_arch={"pi": [32]}), "net_arch"),
    (lambda d, a: d["action_space"].update(low=["-inf"] * 4), "must be finite"),
]


@pytest.mark.parametrize("algo", ["sac", "td3"])
@pytest.mark.parametrize(("edit", "match"), TAMPERING)
def test_tampered_policy_json_refused_in_one_line(
    runs: dict[str, Path], algo: str, tmp_path: Path, edit: Any, match: str
) -> None:
    run = tmp_path / "run"
    shutil.copytree(runs[algo], run, ignore=shutil.ignore_patterns("best", "events.*"))
    doc = json.loads((run / model_io.POLICY_JSON).read_text())
    edit(doc, ALGORITHMS[algo])
    (run / model_io.POLICY_JSON).write_text(json.dumps(doc))
    with pytest.raises(PolicyLoadError, match=match) as err:
        load_policy(str(run))
    assert str(err.value).startswith(str(run)) and "\n" not in str(err.value)


def test_critic_weights_or_another_actor_refused(runs: dict[str, Path], tmp_path: Path) -> None:
    """``policy.pt`` holds the actor only, and must be the actor of ``model.zip``."""
    import torch

    run = tmp_path / "run"
    shutil.copytree(runs["sac"], run, ignore=shutil.ignore_patterns("best", "events.*"))
    weights = run / model_io.POLICY_WEIGHTS
    state = model_io.load_weights(weights)
    torch.save({k: v + 1.0 for k, v in state.items()}, weights)
    with pytest.raises(PolicyLoadError, match=r"model\.zip: its policy weights differ from"):
        load_policy(str(run))
    (run / "model.zip").unlink()  # the safe form alone
    torch.save({**state, "qf0.0.weight": torch.zeros(2, 2)}, weights)
    with pytest.raises(PolicyLoadError, match=r"policy\.pt: tensor 'qf0\.0\.weight' is not in"):
        load_policy(str(run))


BAD_FLAGS = [
    ("sac", ["--buffer-size", "0"], "--buffer-size must be >= 1, got 0"),
    ("sac", ["--learning-starts", "-1"], "--learning-starts must be >= 0, got -1"),
    ("sac", ["--train-freq", "0"], "--train-freq must be >= 1, got 0"),
    ("td3", ["--gradient-steps", "0"], "--gradient-steps must be >= 1, or -1"),
    ("td3", ["--gradient-steps", "-2"], "got -2"),
    ("sac", ["--tau", "0"], "--tau must be in (0, 1], got 0.0"),
    ("td3", ["--tau", "nan"], "--tau must be in (0, 1], got nan"),
    ("sac", ["--batch-size", "0"], "--batch-size must be >= 1, got 0"),
    ("sac", ["--learning-rate", "inf"], "--learning-rate must be > 0, got inf"),
    ("sac", ["--gamma", "1.5"], "--gamma must be in (0, 1], got 1.5"),
    ("sac", ["--ent-coef", "auto_0"], "--ent-coef must be 'auto', 'auto_X' with X > 0"),
    ("sac", ["--ent-coef", "-1"], "got -1"),
    ("sac", ["--ent-coef", "lots"], "got lots"),
    ("sac", ["--target-entropy", "nan"], "--target-entropy must be 'auto', 'initial' or a"),
    ("sac", ["--log-std-init", "3"], "--log-std-init must be in [-20, 2], got 3.0"),
    ("td3", ["--action-noise-std", "-0.1"], "--action-noise-std must be >= 0, got -0.1"),
    ("td3", ["--target-policy-noise", "inf"], "--target-policy-noise must be >= 0, got inf"),
    ("td3", ["--target-noise-clip", "nan"], "--target-noise-clip must be >= 0, got nan"),
    ("td3", ["--policy-delay", "0"], "--policy-delay must be >= 1, got 0"),
    ("td3", ["--ent-coef", "auto"], "unrecognized arguments: --ent-coef"),
    ("sac", ["--action-noise-std", "0.1"], "unrecognized arguments: --action-noise-std"),
    ("td3", ["--suites", "nope"], "unknown suite 'nope'"),
    ("sac", ["--n-envs", "0"], "--n-envs must be >= 1, got 0"),
]


@pytest.mark.parametrize(("algo", "argv", "message"), BAD_FLAGS)
def test_bad_flags_refused_in_one_line(
    algo: str, argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_:
        offpolicy_config.parse_args(algo, argv)
    assert exit_.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith(f"python -m train.{algo}: error: ") and message in last


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_defaults_per_env_and_help(algo: str) -> None:
    from dataclasses import fields

    cls, _ = offpolicy_config.ARGS[algo]
    for env_id, table in cls.ENV_DEFAULTS.items():
        args = offpolicy_config.parse_args(algo, ["--env", env_id])
        assert all(getattr(args, k) == v for k, v in table.items()), env_id
        assert args.zero_init_actor and args.normalize and args.n_envs == 2
    assert offpolicy_config.parse_args(algo, ["--ent-coef", "0.2"] if algo == "sac" else [])
    text = " ".join(offpolicy_config.build_parser(algo).format_help().split())
    assert text.count("(default:") == len(fields(cls))
    assert "(default: None)" not in text and "(default: )" not in text
