"""Headless rendering (MUJOCO_GL=egl, set in conftest.py before mujoco is imported).

Skipped with the reason when no OpenGL backend works on this machine (see docs/physics.md
for the packages EGL needs).
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

ENV_ID = "frog_env/FrogCross-v0"
LAYOUT = {
    "version": 1,
    "goal_x": 6.0,
    "mode": "mark",
    "obstacles": [{"x_min": 0.8, "x_max": 1.3, "y_min": -0.6, "y_max": 0.6}],
}
SIZE = {"width": 160, "height": 120}


@functools.cache
def _gl_problem() -> str | None:
    """None if an offscreen GL context can be made with this MUJOCO_GL, else why not.

    Probed in a subprocess, because a broken GL stack can abort the process."""
    backend = os.environ.get("MUJOCO_GL", "")
    code = "import mujoco; c = mujoco.GLContext(32, 32); c.make_current(); c.free()"
    try:
        res = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
        )
    except subprocess.TimeoutExpired:
        return f"MUJOCO_GL={backend}: creating a GL context timed out"
    if res.returncode != 0:
        tail = (res.stderr.strip().splitlines() or ["?"])[-1]
        return f"MUJOCO_GL={backend}: no offscreen OpenGL ({tail})"
    return None


@pytest.fixture
def gl() -> None:
    problem = _gl_problem()
    if problem:
        pytest.skip(problem)


def _frame(render_mode: str, **kwargs) -> np.ndarray:
    env = gym.make(ENV_ID, render_mode=render_mode, **SIZE, **kwargs)
    try:
        env.reset(seed=0, options={"layout": LAYOUT})
        env.step(np.zeros(8, dtype=np.float32))
        return np.asarray(env.render())
    finally:
        env.close()


def _red(img: np.ndarray) -> np.ndarray:
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r > 140) & (g < 70) & (b < 70)


def test_rgb_array_from_the_track_camera_shows_the_obstacle(gl) -> None:
    img = _frame("rgb_array")
    assert img.shape == (SIZE["height"], SIZE["width"], 3) and img.dtype == np.uint8
    assert img.std() > 5.0  # not a constant image
    assert _red(img).sum() > 50  # the red mark near the robot is in view


def test_rgb_array_without_obstacles_has_no_red(gl) -> None:
    env = gym.make(ENV_ID, render_mode="rgb_array", **SIZE)
    try:
        env.reset(seed=0, options={"layout": {**LAYOUT, "obstacles": []}})
        img = np.asarray(env.render())
    finally:
        env.close()
    assert _red(img).sum() < 5


def test_head_camera_sees_the_ground_ahead(gl) -> None:
    img = _frame("rgb_array", camera_name="head")
    assert img.shape == (SIZE["height"], SIZE["width"], 3)
    assert _red(img).sum() > 50


def test_depth_array(gl) -> None:
    depth = _frame("depth_array")
    assert depth.shape == (SIZE["height"], SIZE["width"]) and depth.dtype == np.float32
    assert np.isfinite(depth).all()
    assert depth.max() - depth.min() > 1e-3
