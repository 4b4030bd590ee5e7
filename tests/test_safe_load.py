"""Loading a trained model never runs code it carries (issue 26).

A real tiny SB3 PPO model on ``FrogCrossFoothold-v0``'s spaces, saved by SB3 and exported by
:func:`baselines.model_io.export_policy`; payloads (a pickle that writes a marker file) are
injected into the zip's ``data`` entry, into ``vecnormalize.pkl`` and into ``policy.pt``.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hostile import Payload, inject_zip  # tests/hostile.py

import frog_env  # noqa: F401  (registers the ids)
from baselines import model_io
from baselines.policies import CROSS_ID, FOOTHOLD_ID, PolicyLoadError, SB3Policy, load_policy

ROOT = Path(__file__).resolve().parents[1]
SAFE_FILES = (model_io.POLICY_JSON, model_io.POLICY_WEIGHTS, model_io.VECNORMALIZE_NPZ)


@pytest.fixture(scope="module")
def clean_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run folder: SB3's model.zip and vecnormalize.pkl, config.json, and the safe files."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    folder = tmp_path_factory.mktemp("run")
    venv = VecNormalize(DummyVecEnv([lambda: gym.make(FOOTHOLD_ID)]), gamma=0.98)
    rng = np.random.default_rng(0)
    venv.obs_rms.mean[:] = rng.normal(size=venv.obs_rms.mean.shape)
    venv.obs_rms.var[:] = rng.uniform(0.01, 4.0, size=venv.obs_rms.var.shape)
    venv.obs_rms.count = 123.0
    kwargs = {"log_std_init": -3.0, "net_arch": [16, 16]}
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=8, policy_kwargs=kwargs, device="cpu")
    model.save(folder / "model.zip")
    venv.save(str(folder / "vecnormalize.pkl"))
    cfg = {"env_id": FOOTHOLD_ID, "env_kwargs": {}, "normalize": True}
    (folder / "config.json").write_text(json.dumps(cfg))
    written = model_io.export_policy(model, folder, env_id=FOOTHOLD_ID)
    assert [p.name for p in written] == [
        model_io.POLICY_WEIGHTS,
        model_io.VECNORMALIZE_NPZ,
        model_io.POLICY_JSON,
    ]
    venv.close()
    return folder


def _copy(src: Path, dst: Path, safe: bool = True) -> Path:
    shutil.copytree(src, dst)
    if not safe:
        for name in SAFE_FILES:
            (dst / name).unlink()
    return dst


def _observations(n: int = 64) -> np.ndarray:
    env = gym.make(FOOTHOLD_ID)
    obs, _ = env.reset(seed=0)
    env.observation_space.seed(1)
    samples = [env.observation_space.sample() for _ in range(n - 1)]
    env.close()
    batch = np.stack([obs, *samples]).astype(np.float32)
    return np.clip(batch, -20.0, 20.0)  # unbounded dims would sample +-1e38


def _sb3_actions(folder: Path, obs: np.ndarray, batch: bool = False) -> np.ndarray:
    """SB3's own deterministic actions (``PPO.load``, ``VecNormalize.load``): of the whole
    batch at once, or row by row as an evaluation acts (torch's batched matmuls may round
    differently from single rows, so each comparison uses the same form)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    model = PPO.load(folder / "model.zip", device="cpu")
    venv = VecNormalize.load(str(folder / "vecnormalize.pkl"), DummyVecEnv([_foothold]))
    venv.training = False
    if batch:
        actions, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    else:
        rows = [model.predict(venv.normalize_obs(o), deterministic=True)[0] for o in obs]
        actions = np.stack(rows)
    venv.close()
    return actions


def _foothold() -> gym.Env:
    return gym.make(FOOTHOLD_ID)


# --------------------------------------------------------------------------- same actions


def test_safe_loader_acts_exactly_as_sb3(clean_run: Path) -> None:
    policy = load_policy(str(clean_run / "model.zip"), "safe")
    assert isinstance(policy, SB3Policy) and isinstance(policy.vecnorm, model_io.NormStats)
    assert policy.env_id == FOOTHOLD_ID and policy.name == "safe"
    obs = _observations()
    batch, _ = policy.model.predict(policy.vecnorm.normalize_obs(obs), deterministic=True)
    assert np.array_equal(batch, _sb3_actions(clean_run, obs, batch=True))
    one_by_one = np.stack([policy.act(o) for o in obs])
    assert np.array_equal(one_by_one, _sb3_actions(clean_run, obs))
    trusted = load_policy(str(clean_run / "model.zip"), trust_pickle=True)
    assert np.array_equal(np.stack([trusted.act(o) for o in obs]), one_by_one)


def test_folder_and_policy_json_specs_load_the_same(clean_run: Path) -> None:
    obs = _observations(8)
    a = load_policy(str(clean_run / "model.zip"))
    for spec in (clean_run, clean_run / "policy.json"):
        b = load_policy(str(spec))
        assert np.array_equal(np.stack([b.act(o) for o in obs]), np.stack([a.act(o) for o in obs]))


# --------------------------------------------------------------------------- payloads


def test_payload_in_zip_data_is_real_and_never_run_by_default(
    clean_run: Path, tmp_path: Path
) -> None:
    marker = tmp_path / "marker"
    bare = _copy(clean_run, tmp_path / "bare", safe=False)
    inject_zip(bare / "model.zip", marker)
    with pytest.raises(PolicyLoadError, match=r"model\.zip: only in SB3's pickle form") as err:
        load_policy(str(bare / "model.zip"))
    assert "\n" not in str(err.value) and "--trust-pickle" in str(err.value)
    assert not marker.exists()
    # The payload is real: trusting the file runs it.
    with pytest.raises(PolicyLoadError):  # the payload is not a space: refused, but too late
        load_policy(str(bare / "model.zip"), trust_pickle=True)
    assert marker.exists()


def test_payload_in_zip_with_safe_files_loads_the_safe_form(
    clean_run: Path, tmp_path: Path
) -> None:
    marker = tmp_path / "marker"
    run = _copy(clean_run, tmp_path / "run")
    inject_zip(run / "model.zip", marker)
    (run / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    policy = load_policy(str(run / "model.zip"))
    obs = _observations(16)
    assert np.array_equal(np.stack([policy.act(o) for o in obs]), _sb3_actions(clean_run, obs))
    assert not marker.exists()


def test_payload_in_vecnormalize_pkl_refused(clean_run: Path, tmp_path: Path) -> None:
    marker = tmp_path / "marker"
    run = _copy(clean_run, tmp_path / "run")
    (run / "vecnormalize.npz").unlink()
    (run / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    with pytest.raises(PolicyLoadError, match=r"vecnormalize\.pkl: only in SB3's pickle form"):
        load_policy(str(run / "model.zip"))
    assert not marker.exists()
    (run / "vecnormalize.pkl").unlink()
    with pytest.raises(PolicyLoadError, match=r"vecnormalize\.npz: missing"):
        load_policy(str(run / "model.zip"))


def test_payload_refused_even_with_a_space_mismatch(clean_run: Path, tmp_path: Path) -> None:
    marker = tmp_path / "marker"
    for safe in (True, False):
        run = _copy(clean_run, tmp_path / f"run{safe}", safe=safe)
        inject_zip(run / "model.zip", marker)
        (run / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
        cfg = json.loads((run / "config.json").read_text())
        (run / "config.json").write_text(json.dumps({**cfg, "env_id": CROSS_ID}))
        with pytest.raises(PolicyLoadError):
            load_policy(str(run / "model.zip"))
        assert not marker.exists()


def test_payload_in_policy_pt_refused(clean_run: Path, tmp_path: Path) -> None:
    import torch

    marker = tmp_path / "marker"
    run = _copy(clean_run, tmp_path / "run")
    torch.save({"x": Payload(marker)}, run / "policy.pt")
    with pytest.raises(PolicyLoadError, match=r"policy\.pt: cannot load the weights") as err:
        load_policy(str(run / "model.zip"))
    assert "\n" not in str(err.value)
    assert not marker.exists()


def test_evaluate_cli_refuses_payload_without_running_it(clean_run: Path, tmp_path: Path) -> None:
    marker = tmp_path / "marker"
    bare = _copy(clean_run, tmp_path / "bare", safe=False)
    inject_zip(bare / "model.zip", marker)
    (bare / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    cmd = [sys.executable, "-m", "baselines.evaluate", "--policy", str(bare / "model.zip")]
    cmd += ["--suite", "flat", "--episodes", "1", "--out", str(tmp_path / "r.json")]
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert "only in SB3's pickle form" in proc.stderr and "Traceback" not in proc.stderr
    assert not marker.exists() and not (tmp_path / "r.json").exists()


# --------------------------------------------------------------------------- NaN, bad files


def test_nan_weight_refused_naming_file_and_tensor(clean_run: Path, tmp_path: Path) -> None:
    import torch

    run = _copy(clean_run, tmp_path / "run")
    state = torch.load(run / "policy.pt", weights_only=True)
    state["action_net.weight"][0, 0] = float("nan")
    torch.save(state, run / "policy.pt")
    with pytest.raises(PolicyLoadError, match=r"policy\.pt: tensor 'action_net\.weight' holds NaN"):
        load_policy(str(run / "model.zip"))


def test_nan_statistics_refused_naming_file_and_array(clean_run: Path, tmp_path: Path) -> None:
    run = _copy(clean_run, tmp_path / "run")
    with np.load(run / "vecnormalize.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["obs_var"][3] = np.nan
    np.savez(run / "vecnormalize.npz", **arrays)
    with pytest.raises(PolicyLoadError, match=r"vecnormalize\.npz: array 'obs_var' holds NaN"):
        load_policy(str(run / "model.zip"))


def test_nan_in_trusted_pickles_refused(clean_run: Path, tmp_path: Path) -> None:
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    run = _copy(clean_run, tmp_path / "run", safe=False)
    vn = VecNormalize.load(str(run / "vecnormalize.pkl"), DummyVecEnv([_foothold]))
    vn.obs_rms.mean[0] = np.nan
    vn.save(str(run / "vecnormalize.pkl"))
    vn.close()
    with pytest.raises(PolicyLoadError, match=r"vecnormalize\.pkl: array 'obs_mean' holds NaN"):
        load_policy(str(run / "model.zip"), trust_pickle=True)
    with zipfile.ZipFile(run / "model.zip") as archive:
        entries = {n: archive.read(n) for n in archive.namelist()}
    state = torch.load(io.BytesIO(entries["policy.pth"]), weights_only=True)
    state["value_net.bias"][0] = float("nan")
    buf = io.BytesIO()
    torch.save(state, buf)
    entries["policy.pth"] = buf.getvalue()
    with zipfile.ZipFile(run / "model.zip", "w") as archive:
        for name, raw in entries.items():
            archive.writestr(name, raw)
    with pytest.raises(PolicyLoadError, match=r"model\.zip: tensor 'value_net\.bias' holds NaN"):
        load_policy(str(run / "model.zip"), trust_pickle=True)


def test_stale_safe_files_refused(clean_run: Path, tmp_path: Path) -> None:
    import torch

    run = _copy(clean_run, tmp_path / "run")
    state = torch.load(run / "policy.pt", weights_only=True)
    state["action_net.bias"] += 1.0
    torch.save(state, run / "policy.pt")
    with pytest.raises(PolicyLoadError, match=r"model\.zip: its policy weights differ from"):
        load_policy(str(run / "model.zip"))


def test_truncated_zip_refused(clean_run: Path, tmp_path: Path) -> None:
    run = _copy(clean_run, tmp_path / "run")
    data = (run / "model.zip").read_bytes()
    (run / "model.zip").write_bytes(data[: len(data) // 2])
    with pytest.raises(PolicyLoadError, match=r"model\.zip: cannot load the SB3 PPO model"):
        load_policy(str(run / "model.zip"))


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d["policy_kwargs"].update(activation_fn="os.system"), "activation_fn"),
        (lambda d: d["policy_kwargs"].update(log_std_init=True), "log_std_init"),
        (lambda d: d["policy_kwargs"].update(ortho_init="yes"), "ortho_init"),
        (lambda d: d.update(extra=1), "exactly the keys"),
        (lambda d: d["observation_space"].update(shape=[110]), "observation_space.low"),
        (lambda d: d.update(env_id=CROSS_ID), "differs from"),
        (lambda d: d.update(normalization=None), "normalization null"),
        (lambda d: d["policy_kwargs"].update(net_arch=[8, 8]), "has shape"),
    ],
)
def test_bad_policy_json_refused_in_one_line(
    clean_run: Path, tmp_path: Path, edit, match: str
) -> None:
    run = _copy(clean_run, tmp_path / "run")
    doc = json.loads((run / "policy.json").read_text())
    edit(doc)
    (run / "policy.json").write_text(json.dumps(doc))
    with pytest.raises(PolicyLoadError, match=match) as err:
        load_policy(str(run / "model.zip"))
    assert str(err.value).startswith(str(run)) and "\n" not in str(err.value)


def test_space_mismatch_names_the_model(clean_run: Path, tmp_path: Path) -> None:
    run = _copy(clean_run, tmp_path / "run")
    cfg = json.loads((run / "config.json").read_text())
    (run / "config.json").write_text(json.dumps({**cfg, "env_id": CROSS_ID}))
    with pytest.raises(PolicyLoadError, match=r"model\.zip: the model's observation_space") as err:
        load_policy(str(run / "model.zip"))
    assert f"Box(111,) float32 does not match {CROSS_ID}'s Box(91,)" in str(err.value)


def test_folder_without_run_files_refused_in_one_line(clean_run: Path, tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(PolicyLoadError, match="not a run folder") as err:
        load_policy(str(empty))
    assert str(err.value).startswith(str(empty)) and "\n" not in str(err.value)
    bare = _copy(clean_run, tmp_path / "bare", safe=False)
    (bare / "config.json").unlink()
    with pytest.raises(PolicyLoadError, match=r"config\.json: run config missing") as err:
        load_policy(str(bare), trust_pickle=True)
    assert "\n" not in str(err.value)


def test_trust_pickle_must_be_a_bool(clean_run: Path) -> None:
    with pytest.raises(TypeError, match="trust_pickle must be True or False, got 'yes'"):
        load_policy(str(clean_run / "model.zip"), trust_pickle="yes")  # type: ignore[arg-type]


# --------------------------------------------------------------------------- convert


def test_convert_needs_trust_then_writes_the_safe_form(
    clean_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy(clean_run, tmp_path / "run", safe=False)
    shutil.copytree(run, run / "best")
    with pytest.raises(SystemExit) as exit_:
        model_io.main(["convert", str(run)])
    assert exit_.value.code == 2 and "--trust-pickle" in capsys.readouterr().err
    assert not (run / "policy.json").exists()
    assert model_io.main(["convert", str(run), "--trust-pickle"]) == 0
    for folder in (run, run / "best"):
        assert all((folder / name).is_file() for name in SAFE_FILES)
    doc = json.loads((run / "policy.json").read_text())
    assert doc["env_id"] == FOOTHOLD_ID and doc["policy_kwargs"]["net_arch"] == [16, 16]
    obs = _observations(16)
    policy = load_policy(str(run / "best" / "model.zip"))
    assert np.array_equal(np.stack([policy.act(o) for o in obs]), _sb3_actions(clean_run, obs))


def test_export_files_hold_plain_data(clean_run: Path) -> None:
    doc = json.loads((clean_run / "policy.json").read_text())
    assert doc["algorithm"] == "PPO" and doc["policy_kwargs"]["activation_fn"] == "Tanh"
    assert doc["observation_space"]["shape"] == [111] and doc["action_space"]["low"] == [-1.0] * 4
    with np.load(clean_run / "vecnormalize.npz", allow_pickle=False) as npz:
        assert npz["obs_count"] == 123.0 and npz["gamma"] == 0.98 and bool(npz["norm_reward"])
    buf = io.BytesIO((clean_run / "policy.pt").read_bytes())
    import torch

    state = torch.load(buf, weights_only=True)
    assert all(isinstance(v, torch.Tensor) for v in state.values())
