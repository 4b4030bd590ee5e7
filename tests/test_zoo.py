"""An rl-zoo3 run is evaluable by ``baselines.evaluate``, safely (issue 25, the rl-zoo3 bullet).

One tiny real run of the README's command (``python -m rl_zoo3.train --algo ppo --env
frog_env/FrogCrossFoothold-v0 --gym-packages frog_env --conf-file ...``) with the README's
hyperparameters shrunk to 16 steps of 5-period episodes, then: its pickles refused without
trust, loaded with it, converted, loaded safely, acting exactly as ``PPO.load`` +
``VecNormalize.load``; payloads in its pickles and python tags in its yml never run.
"""

from __future__ import annotations

import importlib.util
import json
import os
import pickle
import shutil
import subprocess
import sys
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pytest

# Never import rl_zoo3 here: importing it replaces gymnasium's TimeLimit for the whole
# process (rl_zoo3.gym_patches adds "TimeLimit.truncated" to every info), which would change
# what other test modules sharing this pytest worker see. The zoo runs in subprocesses.
if importlib.util.find_spec("rl_zoo3") is None:
    pytest.skip("rl_zoo3 is not installed (the zoo extra)", allow_module_level=True)
yaml = pytest.importorskip("yaml")

import gymnasium as gym  # noqa: E402
from hostile import Payload, inject_zip  # noqa: E402  (tests/hostile.py)

import frog_env  # noqa: E402, F401  (registers the ids)
from baselines import model_io  # noqa: E402
from baselines.policies import FOOTHOLD_ID, PolicyLoadError, SB3Policy, load_policy  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ENV_NAME = "frog_env-FrogCrossFoothold-v0"
FINAL = f"{ENV_NAME}.zip"
SAFE_FILES = ("config.json", *(model_io.POLICY_JSON, model_io.POLICY_WEIGHTS))


def _env() -> dict[str, str]:
    """The subprocesses' environment, read when they start (after conftest's SB3_LOGDIR)."""
    return {**os.environ, "MUJOCO_GL": "egl"}


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``logs/ppo/<env>_1/`` of a real ``rl_zoo3.train`` run with the README's conf file,
    shrunk: 1 env, 16 steps in rollouts of 8, episodes of 5 periods, an evaluation every 8."""
    tmp = tmp_path_factory.mktemp("zoo")
    conf = yaml.safe_load((ROOT / "train" / "ppo_foothold.yml").read_text())
    entry = conf[FOOTHOLD_ID]
    entry.update(n_envs=1, n_timesteps=16, n_steps=8, batch_size=8, n_epochs=1)
    entry["env_kwargs"]["max_episode_steps"] = 5
    (tmp / "tiny.yml").write_text(yaml.safe_dump(conf))
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", FOOTHOLD_ID]
    cmd += ["--gym-packages", "frog_env", "--conf-file", str(tmp / "tiny.yml"), "-n", "16"]
    cmd += ["--eval-freq", "8", "--eval-episodes", "1", "--seed", "0", "--device", "cpu"]
    cmd += ["-f", str(tmp / "logs"), "--log-interval", "-2"]
    proc = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = tmp / "logs" / "ppo" / f"{ENV_NAME}_1"
    for name in (FINAL, model_io.ZOO_BEST, f"{ENV_NAME}/args.yml", f"{ENV_NAME}/config.yml"):
        assert (run / name).is_file(), name
    assert (run / ENV_NAME / "vecnormalize.pkl").is_file()
    return run


@pytest.fixture(scope="module")
def obs() -> np.ndarray:
    return _observations()


@pytest.fixture(scope="module")
def reference(zoo_run: Path, obs: np.ndarray) -> dict[str, np.ndarray]:
    """SB3's own actions on ``obs`` of the final and the best model, by zip name."""
    pkl = zoo_run / ENV_NAME / "vecnormalize.pkl"
    return {n: _sb3_actions(zoo_run / n, pkl, obs) for n in (FINAL, model_io.ZOO_BEST)}


def _copy(run: Path, dst: Path) -> Path:
    return Path(shutil.copytree(run, dst))


def _observations(n: int = 16) -> np.ndarray:
    env = gym.make(FOOTHOLD_ID)
    obs, _ = env.reset(seed=0)
    env.observation_space.seed(1)
    samples = [env.observation_space.sample() for _ in range(n - 1)]
    env.close()
    return np.clip(np.stack([obs, *samples]).astype(np.float32), -20.0, 20.0)


def _sb3_actions(zip_path: Path, pkl_path: Path, obs: np.ndarray) -> np.ndarray:
    """What the zoo's own loading gives: ``PPO.load`` and ``VecNormalize.load``, row by row."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    model = PPO.load(zip_path, device="cpu")
    venv = VecNormalize.load(str(pkl_path), DummyVecEnv([lambda: gym.make(FOOTHOLD_ID)]))
    venv.training = False
    actions = np.stack([model.predict(venv.normalize_obs(o), deterministic=True)[0] for o in obs])
    venv.close()
    return actions


def _acts(policy: SB3Policy, obs: np.ndarray) -> np.ndarray:
    return np.stack([policy.act(o) for o in obs])


def _poison(run: Path, marker: Path) -> None:
    """Payloads in every pickle of the run: both model zips and ``vecnormalize.pkl``."""
    for name in (FINAL, model_io.ZOO_BEST):
        inject_zip(run / name, marker)
    (run / ENV_NAME / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))


def _rewrite_yml(path: Path, edit) -> None:
    """Edit a zoo yml as data and write it back as the zoo does (``yaml.dump`` of an
    OrderedDict of the sorted keys)."""
    doc = model_io.read_zoo_yaml(path)
    edit(doc)
    path.write_text(yaml.dump(OrderedDict(sorted(doc.items()))))


# --------------------------------------------------------------------------- trust


@pytest.mark.parametrize("spec", ["", FINAL, model_io.ZOO_BEST])
def test_zoo_pickles_refused_without_trust(zoo_run: Path, spec: str) -> None:
    with pytest.raises(PolicyLoadError, match=r"\.zip: only in SB3's pickle form") as err:
        load_policy(str(zoo_run / spec))
    msg = str(err.value)
    assert f"`python -m baselines.model_io convert {zoo_run} --trust-pickle`" in msg
    assert "\n" not in msg


def test_trusted_zoo_run_acts_exactly_as_sb3(
    zoo_run: Path, obs: np.ndarray, reference: dict[str, np.ndarray]
) -> None:
    for spec, zip_name, label in [
        (zoo_run, FINAL, zoo_run.name),
        (zoo_run / FINAL, FINAL, zoo_run.name),
        (zoo_run / model_io.ZOO_BEST, model_io.ZOO_BEST, f"{zoo_run.name}/best_model"),
    ]:
        policy = load_policy(str(spec), trust_pickle=True)
        assert isinstance(policy, SB3Policy) and policy.env_id == FOOTHOLD_ID
        assert policy.name == label and policy.spec == str(spec)
        assert policy.env_kwargs == {
            "fall_penalty": 300.0,
            "max_episode_steps": 5,
            "terminate_on_violation": False,
            "violation_penalty": 100.0,
        }
        assert np.array_equal(_acts(policy, obs), reference[zip_name])


def test_convert_then_safe_load_acts_exactly_as_sb3(
    zoo_run: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    obs: np.ndarray,
    reference: dict[str, np.ndarray],
) -> None:
    run = _copy(zoo_run, tmp_path / "run")
    with pytest.raises(SystemExit) as exit_:
        model_io.main(["convert", str(run)])
    assert exit_.value.code == 2 and "--trust-pickle" in capsys.readouterr().err
    assert not (run / model_io.POLICY_JSON).exists()
    assert model_io.main(["convert", str(run), "--trust-pickle"]) == 0
    best = run / "best_model"
    for folder in (run, best):
        assert all((folder / n).is_file() for n in (*SAFE_FILES, model_io.VECNORMALIZE_NPZ))
    cfg = json.loads((best / "config.json").read_text())
    assert cfg["env_id"] == FOOTHOLD_ID and cfg["normalize"] is True
    assert cfg["env_kwargs"]["violation_penalty"] == 100.0
    final, best_actions = reference[FINAL], reference[model_io.ZOO_BEST]
    for spec, expected in [
        (run, final),
        (run / FINAL, final),
        (run / model_io.POLICY_JSON, final),
        (run / ENV_NAME, final),  # the params folder names the run's final model
        (run / model_io.ZOO_BEST, best_actions),
        (best, best_actions),
        (best / model_io.POLICY_JSON, best_actions),
    ]:
        policy = load_policy(str(spec))  # no trust: nothing is unpickled
        assert isinstance(policy.vecnorm, model_io.NormStats), spec
        assert np.array_equal(_acts(policy, obs), expected), spec


def test_converted_zoo_run_never_unpickles(
    zoo_run: Path, tmp_path: Path, obs: np.ndarray, reference: dict[str, np.ndarray]
) -> None:
    run = _copy(zoo_run, tmp_path / "run")
    assert model_io.main(["convert", str(run), "--trust-pickle"]) == 0
    marker = tmp_path / "marker"
    _poison(run, marker)
    for spec, zip_name in [(run, FINAL), (run / model_io.ZOO_BEST, model_io.ZOO_BEST)]:
        policy = load_policy(str(spec))
        assert np.array_equal(_acts(policy, obs), reference[zip_name])
    assert not marker.exists()


# --------------------------------------------------------------------------- payloads


def test_payload_in_zoo_pickles_never_run_without_trust(zoo_run: Path, tmp_path: Path) -> None:
    marker = tmp_path / "marker"
    run = _copy(zoo_run, tmp_path / "run")
    _poison(run, marker)
    for spec in (run, run / FINAL, run / model_io.ZOO_BEST):
        with pytest.raises(PolicyLoadError, match="only in SB3's pickle form"):
            load_policy(str(spec))
    with pytest.raises(SystemExit):  # the converter without trust
        model_io.main(["convert", str(run)])
    assert not marker.exists()
    # The payload is real: trusting the file runs it.
    with pytest.raises(PolicyLoadError):
        load_policy(str(run), trust_pickle=True)
    assert marker.exists()


def test_evaluate_cli_refuses_zoo_pickles_then_runs_the_converted_run(
    zoo_run: Path, tmp_path: Path
) -> None:
    marker = tmp_path / "marker"
    run = _copy(zoo_run, tmp_path / "run")
    _poison(run, marker)
    out = tmp_path / "r.json"
    cmd = [sys.executable, "-m", "baselines.evaluate", "--policy", str(run), "--suite", "flat"]
    cmd += ["--episodes", "1", "--out", str(out)]
    proc = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert "only in SB3's pickle form" in proc.stderr and "Traceback" not in proc.stderr
    assert f"model_io convert {run} --trust-pickle" in proc.stderr
    assert not marker.exists() and not out.exists()
    clean = _copy(zoo_run, tmp_path / "clean")
    assert model_io.main(["convert", str(clean), "--trust-pickle"]) == 0
    cmd[cmd.index(str(run))] = str(clean)
    proc = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    results = json.loads(out.read_text())
    assert results["policy"]["name"] == clean.name and results["policy"]["spec"] == str(clean)
    assert results["policy"]["env_kwargs"]["violation_penalty"] == 100.0
    assert len(results["episodes"]) == 1


# --------------------------------------------------------------------------- bad input


def test_folder_that_is_not_a_run_refused_in_one_line(zoo_run: Path, tmp_path: Path) -> None:
    for folder in (tmp_path, zoo_run.parent):  # empty; the zoo's logs/ppo/ above the runs
        with pytest.raises(PolicyLoadError, match="not a run folder") as err:
            load_policy(str(folder))
        assert str(err.value).startswith(str(folder)) and "\n" not in str(err.value)


@pytest.mark.parametrize("yml", ["args.yml", "config.yml"])
def test_python_tag_in_zoo_yml_refused_and_never_run(
    zoo_run: Path, tmp_path: Path, yml: str
) -> None:
    marker = tmp_path / "marker"
    run = _copy(zoo_run, tmp_path / "run")
    path = run / ENV_NAME / yml
    text = path.read_text()
    key = "  - - gamma\n" if yml == "config.yml" else "  - - device\n"
    assert key in text
    tag = f'!!python/object/apply:os.system ["touch {marker}"]'
    path.write_text(text.replace(key, f"  - - hostile\n    - {tag}\n{key}"))
    for trust in (False, True):
        with pytest.raises(PolicyLoadError, match=r"refused the tag") as err:
            load_policy(str(run), trust_pickle=trust)
        msg = str(err.value)
        assert msg.startswith(str(path)) and "python/object/apply:os.system" in msg
        assert "\n" not in msg
    with pytest.raises(SystemExit):
        model_io.main(["convert", str(run), "--trust-pickle"])
    assert not marker.exists() and not (run / model_io.POLICY_JSON).exists()


@pytest.mark.parametrize(
    ("yml", "edit", "match"),
    [
        ("args.yml", lambda d: d.pop("env"), r"'env' \(the gym id the run trained on\) is miss"),
        ("args.yml", lambda d: d.update(env=3), "'env'.*not a string: 3"),
        ("args.yml", lambda d: d.update(env="frog_env/FrogCross-v0"), "is not the env of"),
        ("args.yml", lambda d: d.update(algo="sac"), "algo 'sac' is not one of ppo"),
        ("config.yml", lambda d: d.update(frame_stack=4), "frame_stack=4: the policy saw"),
        ("config.yml", lambda d: d.update(env_kwargs=[1]), r"env_kwargs \[1\] is not a mapping"),
        ("config.yml", lambda d: d.update(normalize=1), "normalize 1 is not true/false"),
    ],
)
def test_bad_zoo_yml_refused_in_one_line(
    zoo_run: Path, tmp_path: Path, yml: str, edit, match: str
) -> None:
    run = _copy(zoo_run, tmp_path / "run")
    path = run / ENV_NAME / yml
    _rewrite_yml(path, edit)
    with pytest.raises(PolicyLoadError, match=match) as err:
        load_policy(str(run))
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


def test_missing_config_yml_refused(zoo_run: Path, tmp_path: Path) -> None:
    run = _copy(zoo_run, tmp_path / "run")
    (run / ENV_NAME / "config.yml").unlink()
    with pytest.raises(PolicyLoadError, match=r"config\.yml: missing"):
        load_policy(str(run), trust_pickle=True)


def test_env_kwargs_from_args_yml_when_config_has_none(zoo_run: Path, tmp_path: Path) -> None:
    """As rl_zoo3.train: the command line's --env-kwargs (args.yml) when config.yml has none."""
    run = _copy(zoo_run, tmp_path / "run")
    _rewrite_yml(run / ENV_NAME / "config.yml", lambda d: d.pop("env_kwargs"))
    _rewrite_yml(run / ENV_NAME / "args.yml", lambda d: d.update(env_kwargs={"fall_penalty": 7.0}))
    policy = load_policy(str(run), trust_pickle=True)
    assert policy.env_kwargs == {"fall_penalty": 7.0}


# --------------------------------------------------------------------------- the yml reader


def test_zoo_yaml_reader_reads_plain_data_only(tmp_path: Path) -> None:
    path = tmp_path / "a.yml"
    path.write_text(yaml.dump(OrderedDict([("b", (1, 2)), ("a", {"x": None})])))
    assert "python/object/apply:collections.OrderedDict" in path.read_text()
    assert model_io.read_zoo_yaml(path) == {"b": (1, 2), "a": {"x": None}}
    for text, match in [
        ("a: !!python/name:os.system\n", "refused the tag 'tag:yaml.org,2002:python/name:os"),
        ("a: !!python/object/new:os.system [ls]\n", "refused the tag"),
        ("a: !custom 3\n", "refused the tag '!custom' .*at line 1"),
        (
            "!!python/object/apply:collections.OrderedDict\n- [[a, 1], [a, 2]]\n",
            "with a repeated key",
        ),
        ("!!python/object/apply:collections.OrderedDict\n- [1]\n", "list of \\[key, value\\]"),
        ("a: [1\n", "not valid YAML"),
        ("- 1\n", "holds a list, not a mapping"),
    ]:
        path.write_text(text)
        with pytest.raises(model_io.ModelFileError, match=match) as err:
            model_io.read_zoo_yaml(path)
        assert "\n" not in str(err.value), text
