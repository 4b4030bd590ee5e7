"""The environments PPO trains and validates on: layouts of several suites, mixed.

Training episodes draw a random suite of ``--suites`` and a random layout index of the
suites' ``train`` split; periodic validation replays the *same* ``--eval-episodes`` layouts
of the ``validation`` split every time (round robin over ``--eval-suites``, indices 0, 1,
...), so points of the learning curve are comparable. The leaderboard's ``test`` split is
never touched. Every layout runs with its suite's env settings merged under the policy's own
``--env-kwargs``, the suite's fixed keys (:data:`baselines.rollout.SUITE_FIXED_KEYS`)
winning, exactly as :mod:`baselines.evaluate` runs it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any, Final

import gymnasium as gym
import numpy as np

from baselines import metrics
from baselines.rollout import SUITE_FIXED_KEYS
from baselines.suites import Suite, get_suite
from frog_env.lockstep import Steps, run_alone, wrapped_step_requests

MODES: Final = ("random", "cycle")
"""How :class:`SuiteMixture` picks episodes: random draws (training) or a fixed cycle
(validation)."""


def load_suites(names: tuple[str, ...], goal_x: float | None = None) -> list[Suite]:
    """The named suites; with ``goal_x``, generated suites get that goal line."""
    if not names:
        raise ValueError("at least one suite is needed")
    out = [get_suite(n) for n in names]
    if goal_x is not None:
        out = [
            replace(s, terrain=replace(s.terrain, goal_x=float(goal_x)))
            if s.terrain is not None
            else s
            for s in out
        ]
    return out


def suite_env_kwargs(suite: Suite, extra: Mapping[str, Any]) -> dict[str, Any]:
    """``extra`` (the run's ``--env-kwargs``) merged over the suite's env settings, the
    suite's fixed keys winning: :func:`baselines.rollout.env_kwargs_for` for an env id and
    kwargs rather than a :class:`~baselines.policies.Policy`."""
    own = {k: v for k, v in extra.items() if k not in SUITE_FIXED_KEYS}
    return {**suite.env_kwargs, **own}


class SuiteMixture(gym.Env):
    """Episodes drawn from layouts of several suites, each in its suite's env settings.

    Holds one env per suite (they differ in perception and terrain settings) and forwards
    ``step`` to the one of the current episode. ``mode="random"``: each reset picks a random
    suite and a random layout index of ``split``; ``reset(seed=s)`` re-seeds that draw from
    ``SeedSequence([s, rank])`` (SB3 seeds worker ``rank`` with ``seed + rank``, so the pair
    is unique across training seeds). ``mode="cycle"``: episode ``k`` after a seeded reset
    (counted from 0) runs suite ``k % n`` with layout index ``k // n``: the same episodes in
    every evaluation. Each episode's env seed is ``suite.episode_seed(index, split)``.

    At episode end ``info["is_success"]`` tells whether the outcome (precedence of
    :func:`baselines.metrics.outcome`) is the suite's success outcome; SB3's evaluation
    reads it to log a success rate.
    """

    def __init__(
        self,
        env_id: str,
        suites: list[Suite],
        split: str,
        extra_kwargs: Mapping[str, Any] | None = None,
        mode: str = "random",
        rank: int = 0,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"mode={mode!r} must be one of {MODES}")
        self.suites, self.split, self.mode, self.rank = list(suites), split, mode, rank
        self.envs = [gym.make(env_id, **suite_env_kwargs(s, extra_kwargs or {})) for s in suites]
        self.observation_space = self.envs[0].observation_space
        self.action_space = self.envs[0].action_space
        for s, e in zip(self.suites, self.envs, strict=True):
            if e.observation_space != self.observation_space or e.action_space != self.action_space:
                raise ValueError(f"suite {s.name!r}: {env_id} has different spaces")
        self._rng = np.random.default_rng(np.random.SeedSequence([0, rank]))
        self._count = 0
        self._active = 0
        self._flags: dict[str, Any] = {}
        self.episode: tuple[str, int] | None = None
        """(suite name, layout index) of the current episode."""

    @property
    def unwrapped_env(self) -> gym.Env:
        """The inner env of the current episode."""
        return self.envs[self._active].unwrapped

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._rng = np.random.default_rng(np.random.SeedSequence([seed, self.rank]))
            self._count = 0
        if self.mode == "cycle":
            self._active = self._count % len(self.suites)
            index = self._count // len(self.suites)
        else:
            self._active = int(self._rng.integers(len(self.suites)))
            index = int(self._rng.integers(0, 1_000_000))
        self._count += 1
        suite = self.suites[self._active]
        self.episode = (suite.name, index)
        self._flags = {"violations": 0, "fell": False, "goal": False, "stopped": False}
        self._flags["diverged"] = False
        opts = {**(options or {}), "layout": suite.layout(index, self.split)}  # type: ignore[arg-type]
        return self.envs[self._active].reset(
            seed=suite.episode_seed(index, self.split),  # type: ignore[arg-type]
            options=opts,
        )

    def step(self, action: Any):
        return run_alone(self.step_requests(action))

    def step_requests(self, action: Any) -> Steps[tuple[Any, ...]]:
        """:meth:`step` as a generator of lockstep requests (:mod:`frog_env.lockstep`), for
        :class:`train.vec_lockstep.LockstepSubprocVecEnv`."""
        result = yield from wrapped_step_requests(self.envs[self._active], action)
        obs, reward, terminated, truncated, info = result
        f = self._flags
        f["violations"] = int(info.get("violations", f["violations"]))
        f["fell"] |= bool(info.get("fell", False))
        f["goal"] |= bool(info.get("goal_reached", False))
        f["stopped"] |= bool(info.get("stopped", False))
        f["diverged"] |= bool(info.get("physics_diverged", False))
        if terminated or truncated:
            result = metrics.outcome(**f)
            info = {**info, "outcome": result}
            info["is_success"] = result == self.suites[self._active].success_outcome
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        for e in self.envs:
            e.close()


def make_env(
    env_id: str,
    extra_kwargs: Mapping[str, Any],
    suites: list[Suite],
    split: str,
    mode: str = "random",
    rank: int = 0,
) -> Callable[[], gym.Env]:
    """A thunk for the vec env: :class:`SuiteMixture` in a Monitor (episode returns)."""
    extra = dict(extra_kwargs)

    def thunk() -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        return Monitor(SuiteMixture(env_id, suites, split, extra, mode=mode, rank=rank))

    return thunk
