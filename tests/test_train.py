"""Tests of train/: a smoke run end to end (subprocess), loading, refusals, layouts, the
arguments and the finished marker of a run folder.

The smoke run trains a few hundred gait periods on 1.5 m corridors (about 20 s); the rest
reuses its run folder.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from baselines.evaluate import evaluate  # noqa: E402
from baselines.evaluate import main as evaluate_main  # noqa: E402
from baselines.policies import (  # noqa: E402
    CROSS_ID,
    FOOTHOLD_ID,
    PolicyLoadError,
    SB3Policy,
    load_policy,
)
from baselines.suites import Suite  # noqa: E402
from frog_env.terrain import Layout  # noqa: E402
from train import callbacks, config, envs, run_folder  # noqa: E402

SMOKE_ARGS = [
    "--env", FOOTHOLD_ID, "--timesteps", "128", "--seed", "3", "--n-envs", "1",
    "--n-steps", "64", "--batch-size", "32", "--n-epochs", "2", "--eval-freq", "64",
    "--eval-episodes", "1", "--goal-x", "1.5", "--suites", "flat", "sparse",
    "--eval-suites", "flat", "--no-progress",
]  # fmt: skip
CONFIG_KEYS = {
    "args", "env_id", "env_kwargs", "normalize", "versions", "command", "machine",
    "source_digest", "best_checkpoint", "timesteps_done", "finished", "wall_time_s",
}  # fmt: skip


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("train") / "smoke"
    proc = subprocess.run(
        [sys.executable, "-m", "train.ppo", *SMOKE_ARGS, "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "validation return" in proc.stdout and f"run saved to {out}" in proc.stdout
    return out


@pytest.fixture
def tiny_suite(tmp_path: Path) -> Suite:
    path = tmp_path / "tiny.json"
    Layout(goal_x=1.0, mode="mark").to_json(path)
    return Suite("tiny", 99, "files", files=(str(path),), max_time=3.0)


def _copy_run(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst / "model.zip"


def test_smoke_run_folder(run_dir: Path) -> None:
    names = {p.name for p in run_dir.iterdir()}
    assert {"config.json", "model.zip", "vecnormalize.pkl", "progress.csv"} <= names
    assert {"learning_curve.csv", "learning_curve.png"} <= names
    assert any(n.startswith("events.out.tfevents") for n in names)
    cfg = json.loads((run_dir / "config.json").read_text())
    assert CONFIG_KEYS <= set(cfg)
    assert cfg["env_id"] == FOOTHOLD_ID and cfg["normalize"] is True
    assert cfg["args"]["seed"] == 3 and cfg["args"]["timesteps"] == 128
    assert cfg["command"].startswith("python -m train.ppo --env")
    assert {"stable_baselines3", "torch", "mujoco", "gymnasium"} <= set(cfg["versions"])
    assert cfg["timesteps_done"] >= 128 and cfg["wall_time_s"] > 0
    assert set(cfg["train_suites"]) == {"flat", "sparse"}
    assert cfg["train_suites"]["sparse"]["terrain"]["goal_x"] == 1.5
    lines = (run_dir / "learning_curve.csv").read_text().splitlines()
    assert lines[0] == "timesteps,mean_return,std_return,success_rate,mean_ep_length"
    steps = [int(line.split(",")[0]) for line in lines[1:]]
    assert steps[0] == 0 and steps[-1] == 128 and steps == sorted(steps)  # start, ..., end
    progress = (run_dir / "progress.csv").read_text().splitlines()[0].split(",")
    assert "eval/mean_reward" in progress and "train/value_loss" in progress


def test_best_checkpoint_is_the_first_best_evaluation_and_loads(run_dir: Path) -> None:
    cfg = json.loads((run_dir / "config.json").read_text())
    best = cfg["best_checkpoint"]
    rows = [line.split(",") for line in (run_dir / "learning_curve.csv").read_text().split()[1:]]
    scores = [(float(r[3]), float(r[1])) for r in rows]  # (success_rate, mean_return)
    first_best = scores.index(max(scores))
    assert best["timesteps"] == int(rows[first_best][0])
    assert (best["success_rate"], best["mean_return"]) == pytest.approx(scores[first_best])
    folder = run_dir / run_folder.BEST_DIR
    assert json.loads((folder / "config.json").read_text())["checkpoint"] == best
    policy = load_policy(str(folder / "model.zip"))
    assert isinstance(policy, SB3Policy) and policy.vecnorm is not None


def test_load_and_evaluate_trained_model(run_dir: Path, tiny_suite: Suite) -> None:
    policy = load_policy(str(run_dir / "model.zip"))
    assert isinstance(policy, SB3Policy) and policy.vecnorm is not None
    assert policy.env_id == FOOTHOLD_ID and policy.vecnorm.training is False
    results = evaluate(policy, [tiny_suite], episodes=1, progress=False)
    (episode,) = results["episodes"]
    assert episode["steps"] >= 1 and episode["outcome"] in ("goal", "timeout", "fell")
    assert results["policy"]["spec"] == str(run_dir / "model.zip")


def test_space_mismatch_refused(run_dir: Path, tmp_path: Path, capsys) -> None:
    """A run folder whose config names another env is refused, in one line naming it."""
    model = _copy_run(run_dir, tmp_path / "edited")
    cfg_path = model.parent / "config.json"
    cfg = json.loads(cfg_path.read_text())
    cfg["env_id"] = CROSS_ID
    cfg_path.write_text(json.dumps(cfg))
    with pytest.raises(PolicyLoadError, match=rf"{model.parent}.*{CROSS_ID}") as err:
        load_policy(str(model))
    assert "\n" not in str(err.value)
    assert evaluate_main(["--policy", str(model), "--suite", "flat", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert str(model.parent) in err and CROSS_ID in err


def test_training_writes_the_safe_form_and_loading_needs_it(run_dir: Path, tmp_path: Path) -> None:
    """Beside SB3's pickles the run folder and its best/ hold the form that loads without
    unpickling (baselines.model_io); a corrupt or incomplete one is refused, naming the file."""
    from baselines import model_io

    safe = {model_io.POLICY_JSON, model_io.POLICY_WEIGHTS, model_io.VECNORMALIZE_NPZ}
    for folder in (run_dir, run_dir / run_folder.BEST_DIR):
        assert safe <= {p.name for p in folder.iterdir()}, folder
        doc = json.loads((folder / model_io.POLICY_JSON).read_text())
        assert doc["env_id"] == FOOTHOLD_ID
    model = _copy_run(run_dir, tmp_path / "corrupt")
    data = model.read_bytes()
    model.write_bytes(data[: len(data) // 2])  # a truncated zip
    with pytest.raises(PolicyLoadError, match=rf"{model}: cannot load"):
        load_policy(str(model))
    model.write_bytes(b"not a zip at all")
    with pytest.raises(PolicyLoadError, match=rf"{model}: cannot load"):
        load_policy(str(model))
    model = _copy_run(run_dir, tmp_path / "nostats")
    (model.parent / model_io.VECNORMALIZE_NPZ).unlink()
    with pytest.raises(PolicyLoadError, match=r"\(no \S*vecnormalize\.npz\)"):
        load_policy(str(model))
    model = _copy_run(run_dir, tmp_path / "badstats")
    (model.parent / model_io.VECNORMALIZE_NPZ).write_bytes(b"garbage")
    with pytest.raises(PolicyLoadError, match=r"vecnormalize\.npz"):
        load_policy(str(model))


def test_args_defaults_per_env_and_errors(capsys) -> None:
    for env_id, table in config.ENV_DEFAULTS.items():
        args = config.parse_args(["--env", env_id])
        assert all(getattr(args, k) == v for k, v in table.items())
        assert args.normalize is True and args.n_envs == 2 and args.lockstep == 0
    args = config.parse_args(["--timesteps", "77", "--no-normalize", "--net-arch", "32"])
    assert args.timesteps == 77 and args.normalize is False and args.net_arch == (32,)
    for bad in (
        ["--timesteps", "0"],
        ["--suites", "nope"],
        ["--env-kwargs", "[1]"],
        ["--env", "frog_env/Nope-v0"],
        ["--learning-rate", "0"],
        ["--target-kl", "-0.1"],
        ["--gamma", "nan"],
        ["--clip-range", "inf"],
        ["--net-arch", "64", "0"],
        ["--seed", "-1"],
        ["--normalize", "--no-normalize"],
        ["--n-envs", "2.5"],
        ["--lockstep", "-1"],
    ):
        with pytest.raises(SystemExit):
            config.parse_args(bad)
    err = capsys.readouterr().err
    assert "unknown suite 'nope'" in err
    assert "--learning-rate must be > 0, got 0.0" in err
    assert "--target-kl must be >= 0 (0: no limit), got -0.1" in err
    assert (
        "--gamma must be in (0, 1], got nan" in err and "--clip-range must be > 0, got inf" in err
    )
    assert "--net-arch must be sizes >= 1, got (64, 0)" in err and "--seed must be >= 0" in err
    assert "not allowed with argument --normalize" in err and "invalid int value: '2.5'" in err
    assert "--lockstep must be >= 1, or 0 (one process per core), got -1" in err


def test_suite_mixture_splits_and_seeding() -> None:
    suites = envs.load_suites(("flat", "sparse"), goal_x=1.5)
    env = envs.SuiteMixture(FOOTHOLD_ID, suites, "validation", mode="cycle")
    seen = []
    for k in range(4):
        env.reset(seed=0 if k == 0 else None)
        seen.append(env.episode)
    assert seen == [("flat", 0), ("sparse", 0), ("flat", 1), ("sparse", 1)]
    env.reset(seed=0)
    assert env.episode == ("flat", 0)  # every evaluation replays the same episodes
    lay = env.unwrapped_env.layout
    assert lay == suites[0].layout(0, "validation") and lay.goal_x == 1.5
    done, info = False, {}
    while not done:
        _, _, term, trunc, info = env.step(np.zeros(4, np.float32))
        done = term or trunc
    assert info["outcome"] == "goal" and info["is_success"] is True
    env.close()

    def draws(seed: int, rank: int) -> list[tuple[str, int] | None]:
        mix = envs.SuiteMixture(FOOTHOLD_ID, suites, "train", rank=rank)
        out = []
        for k in range(3):
            mix.reset(seed=seed + rank if k == 0 else None)  # SB3 seeds worker r with seed + r
            out.append(mix.episode)
        mix.close()
        return out

    assert draws(0, 0) == draws(0, 0)
    assert draws(0, 1) != draws(1, 0)  # training seeds do not share a worker's stream


def test_rl_zoo_yaml_matches_train_defaults() -> None:
    yaml = pytest.importorskip("yaml")
    conf = yaml.safe_load((ROOT / "train" / "ppo_foothold.yml").read_text())
    hp = conf[FOOTHOLD_ID]
    args = config.parse_args(["--env", FOOTHOLD_ID])
    assert int(hp["n_timesteps"]) == args.timesteps and hp["n_envs"] == args.n_envs
    keys = ("n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range", "target_kl")
    for key in keys:
        assert hp[key] == getattr(args, key), key
    assert float(hp["learning_rate"]) == args.learning_rate and hp["normalize"] is True
    assert hp["env_kwargs"]["terminate_on_violation"] is False
    assert {k: v for k, v in hp["env_kwargs"].items() if k != "terminate_on_violation"} == (
        args.extra_env_kwargs
    )


def test_in_final_rollout_skips_only_the_last_rollout() -> None:
    # old foothold default: 12 000 steps in rollouts of 256 end at 12 032 (47 rollouts)
    final = callbacks.in_final_rollout
    assert not final(11_776, 12_000, 256)  # end of rollout 46
    assert final(11_778, 12_000, 256)  # first step of rollout 47
    assert final(12_000, 12_000, 256)  # the validation that came 32 steps early
    assert not final(4_096, 8_192, 256) and final(8_192, 8_192, 256)
    assert not final(0, 128, 64) and not final(64, 128, 64)
    with pytest.raises(ValueError, match="got 0"):
        final(10, 100, 0)


def test_a_finished_run_says_so_and_an_unfinished_one_is_recognised(run_dir: Path) -> None:
    cfg = json.loads((run_dir / "config.json").read_text())
    assert isinstance(cfg["finished"], str) and cfg["finished"] >= cfg["created"]
    assert run_folder.finished_reason(cfg) is None
    started = {k: v for k, v in cfg.items() if k not in ("finished", "timesteps_done")}
    assert "did not finish" in str(run_folder.finished_reason(started))
    short = {**cfg, "timesteps_done": cfg["args"]["timesteps"] - 1}
    assert "stopped at 127 of 128 steps" in str(run_folder.finished_reason(short))
    assert "timesteps_done=True" in str(run_folder.finished_reason({**cfg, "timesteps_done": True}))


def test_help_states_every_default_once() -> None:
    from dataclasses import fields

    text = " ".join(config.build_parser().format_help().split())
    assert text.count("(default:") == len(fields(config.Args))
    assert "(default: None)" not in text and "(default: )" not in text
    assert "--timesteps TIMESTEPS total env steps (default: per env id, see below)" in text


def test_training_merges_env_kwargs_as_evaluation_does() -> None:
    from baselines.policies import ScriptedPolicy
    from baselines.rollout import env_kwargs_for
    from baselines.suites import get_suite

    policy = ScriptedPolicy()
    policy.env_kwargs = {"fall_penalty": 300.0, "terminate_on_violation": True, "terrain": None}
    for name in ("flat", "noisy", "impassable"):
        suite = get_suite(name)
        merged = envs.suite_env_kwargs(suite, policy.env_kwargs)
        assert merged == env_kwargs_for(policy, suite)
        assert merged["terminate_on_violation"] == suite.env_kwargs["terminate_on_violation"]


def test_a_zero_initialised_actor_outputs_the_baseline_exactly() -> None:
    """``--zero-init-actor`` (the default): the untrained policy's deterministic action is
    exactly 0 on any observation, so the t = 0 checkpoint of a residual run is the paper's
    controller bit for bit."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    from train import ppo

    env = gym.make(FOOTHOLD_ID)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, seed=0, device="cpu")
    obs = np.random.default_rng(0).normal(0.0, 50.0, size=(16, *env.observation_space.shape))
    assert np.any(model.predict(obs.astype(np.float32), deterministic=True)[0] != 0.0)
    ppo.zero_mean_action(model.policy)
    actions, _ = model.predict(obs.astype(np.float32), deterministic=True)
    assert np.array_equal(actions, np.zeros_like(actions))
    assert config.Args().zero_init_actor  # the default
    env.close()


def test_critic_warmup_holds_the_actor_and_trains_the_critic() -> None:
    """``--critic-warmup N``: the first N updates move only the value function; the actor
    (here zero-initialised: the paper's controller) is released after them."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    from train import ppo
    from train.callbacks import CriticWarmup, actor_parameters

    def snapshot(params: list[torch.Tensor]) -> list[torch.Tensor]:
        return [p.detach().clone() for p in params]

    def same(a: list[torch.Tensor], b: list[torch.Tensor]) -> bool:
        return all(torch.equal(x, y) for x, y in zip(a, b, strict=True))

    env = gym.make(FOOTHOLD_ID)
    model = PPO("MlpPolicy", env, n_steps=8, batch_size=8, n_epochs=2, seed=0, device="cpu")
    ppo.zero_mean_action(model.policy)
    actor0 = snapshot(actor_parameters(model.policy))
    critic0 = snapshot(list(model.policy.value_net.parameters()))
    warmup = CriticWarmup(1)
    model.learn(total_timesteps=8, callback=warmup)
    assert same(actor0, snapshot(actor_parameters(model.policy)))
    assert not same(critic0, snapshot(list(model.policy.value_net.parameters())))
    model.learn(total_timesteps=8, callback=warmup, reset_num_timesteps=False)
    assert not warmup.frozen
    assert not same(actor0, snapshot(actor_parameters(model.policy)))
    with pytest.raises(ValueError, match=r"updates=-1 must be an integer >= 0"):
        CriticWarmup(-1)
    env.close()
