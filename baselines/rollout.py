"""One episode of a suite, and the env it runs in.

Below :mod:`baselines.evaluate`, :mod:`baselines.plot`, the leaderboard, training and the
benchmark scripts, which all run episodes the same way: the suite's layout and seed for an
index, the policy's env kwargs merged under the suite's fixed ones, the figures of
:mod:`baselines.metrics`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym

import frog_env  # noqa: F401  (registers the ids)
from baselines import metrics
from baselines.policies import Policy
from baselines.suites import Suite
from frog_env.lockstep import Steps, run_alone, run_queue, wrapped_step_requests

SUITE_FIXED_KEYS = ("terrain", "perception", "perturbation", "terminate_on_violation")
"""Env settings a suite always fixes, whatever the policy's env_kwargs say."""
INFO_KEYS = (
    "x_position",
    "y_position",
    "ground_y",
    "yaw",
    "time",
    "energy",
    "reward_energy",
    "touchdowns",
    "slides",
    "fell",
    "goal_reached",
    "physics_diverged",
    "stopped",
)
"""The info entries the metrics read (the rest is dropped to keep episodes small)."""


def env_kwargs_for(policy: Policy, suite: Suite, **extra: Any) -> dict[str, Any]:
    """The policy's env kwargs merged over the suite's; the suite's fixed keys win."""
    own = {k: v for k, v in dict(policy.env_kwargs).items() if k not in SUITE_FIXED_KEYS}
    return {**suite.env_kwargs, **own, **extra}


def make_env(policy: Policy, suite: Suite, **extra: Any) -> gym.Env:
    """The env of ``policy`` configured for ``suite`` (``extra``: e.g. render settings)."""
    return gym.make(policy.env_id, **env_kwargs_for(policy, suite, **extra))


def episode_indices(suite: Suite, episodes: int, seed: int) -> list[int]:
    """Layout indices of a run: ``seed + k`` for ``k < episodes`` (``layouts``: every file)."""
    if suite.kind == "files" and suite.name == "layouts":
        return list(range(len(suite.files)))
    return [seed + k for k in range(episodes)]


def run_episode(
    env: gym.Env,
    policy: Policy,
    suite: Suite,
    index: int,
    split: str = "test",
) -> dict[str, Any]:
    """One episode of ``suite`` (layout ``index`` of ``split``); its figures as a dict."""
    return run_alone(episode_steps(env, policy, suite, index, split))


def run_episodes(
    envs: Sequence[gym.Env],
    policies: Sequence[Policy],
    suite: Suite,
    indices: Sequence[int],
    split: str = "test",
    on_result: Callable[[int, dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """The episodes ``indices`` of ``suite``, ``len(envs)`` at a time in lockstep (robot
    ``k`` runs in ``envs[k]`` with ``policies[k]``; :func:`frog_env.lockstep.run_queue`):
    each episode's figures are those :func:`run_episode` gives it (``wall_time`` aside,
    which counts the robots stepped beside it). ``on_result(k, figures)`` is called as
    episode ``indices[k]`` ends."""
    if len(envs) != len(policies) or not envs:
        raise ValueError(f"{len(envs)} envs for {len(policies)} policies: one each, at least one")

    def job(index: int) -> Callable[[int], Steps[dict[str, Any]]]:
        return lambda k: episode_steps(envs[k], policies[k], suite, index, split)

    return run_queue([job(i) for i in indices], len(envs), on_result)


def episode_steps(
    env: gym.Env,
    policy: Policy,
    suite: Suite,
    index: int,
    split: str = "test",
) -> Steps[dict[str, Any]]:
    """:func:`run_episode` as a generator of lockstep requests (see :func:`run_episodes`)."""
    layout = suite.layout(index, split)  # type: ignore[arg-type]
    seed = suite.episode_seed(index, split)  # type: ignore[arg-type]
    wall = time.perf_counter()
    obs, reset_info = env.reset(seed=seed, options={"layout": layout})
    policy.reset(seed)
    infos: list[dict[str, Any]] = []
    truncated = False
    while True:
        step = wrapped_step_requests(env, policy.act(obs))
        obs, _, terminated, truncated, info = yield from step
        infos.append({k: info[k] for k in INFO_KEYS if k in info})
        if terminated or truncated:
            break
        if float(info.get("time", 0.0)) >= suite.max_time:
            truncated = True
            break
    ctl = getattr(env.unwrapped, "controller", None)
    weights = getattr(env.unwrapped, "weights", None)
    figures = metrics.episode_metrics(
        infos,
        periods=None if ctl is None else ctl.periods,
        footholds=None if ctl is None else ctl.footholds,
        success_outcome=suite.success_outcome,
        layout=suite.layout_name(index),
        energy_weight=getattr(weights, "energy", None),
    )
    head = {"suite": suite.name, "split": split, "index": int(index), "seed": seed}
    if "perturbation" in reset_info:
        head["perturbation"] = reset_info["perturbation"]
    tail = {"truncated": bool(truncated), "wall_time": time.perf_counter() - wall}
    return {**head, **figures, **tail}
