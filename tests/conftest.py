"""Shared test set-up: headless rendering and small env factories."""

from __future__ import annotations

import os

# MuJoCo picks its OpenGL backend when it is first imported: EGL (Debian's Mesa packages
# libegl1, libegl-mesa0, libgl1-mesa-dri) renders without a display. Set before any test
# module imports mujoco; an explicit MUJOCO_GL in the environment wins.
os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import pytest

import frog_env  # noqa: F401

ENV_ID = "frog_env/FrogCross-v0"


@pytest.fixture
def make_env():
    """``make_env(**kwargs)``: gym.make(FrogCross-v0), closed at the end of the test."""
    envs = []

    def _make(**kwargs):
        env = gym.make(ENV_ID, **kwargs)
        envs.append(env)
        return env

    yield _make
    for env in envs:
        env.close()


@pytest.fixture(autouse=True, scope="session")
def _sb3_logs_in_pytest_tmp(tmp_path_factory: pytest.TempPathFactory):
    """SB3 makes a logger folder for every ``learn`` without one (``/tmp/SB3-<time>``, even
    with no output format); keep those of the tests in pytest's own temporary folder."""
    old = os.environ.get("SB3_LOGDIR")
    os.environ["SB3_LOGDIR"] = str(tmp_path_factory.mktemp("sb3_logs"))
    yield
    if old is None:
        os.environ.pop("SB3_LOGDIR", None)
    else:
        os.environ["SB3_LOGDIR"] = old
