"""Periodic validation during training, and the choice of the best checkpoint.

:class:`ValidationCallback` scores the policy on the same validation episodes before
training, every ``eval_freq`` steps and at the end, and hands every evaluation that beats
all earlier ones (success rate, then mean return) to a ``on_new_best`` function, which
saves the checkpoint. It uses SB3's public API only (``evaluate_policy`` and its per-step
``callback``, ``sync_envs_normalization``, the logger), so an SB3 upgrade cannot silently
change what it reads.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecEnv, sync_envs_normalization

from baselines.results_io import atomic_write_bytes

EVAL_SEED: Final = 0
"""Reset seed passed to the validation env before each evaluation (restarts its cycle)."""
EVALUATIONS: Final = "evaluations.npz"
"""Raw results of every evaluation (SB3 EvalCallback's format), in the callback's log dir."""


@dataclass(frozen=True)
class Checkpoint:
    """One evaluation of the model: when, and how it scored on the validation episodes."""

    timesteps: int
    success_rate: float
    mean_return: float
    episodes: int

    @property
    def score(self) -> tuple[float, float]:
        """What "better" means: higher success rate, then higher mean return."""
        return (self.success_rate, self.mean_return)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def in_final_rollout(num_timesteps: int, total_timesteps: int, rollout: int) -> bool:
    """Whether step ``num_timesteps`` (counted over all envs) lies in the last rollout of a
    ``total_timesteps`` run whose rollouts hold ``rollout`` steps each.

    PPO collects whole rollouts until it has at least ``total_timesteps`` steps, so a run ends
    at ``ceil(total / rollout) * rollout`` steps, after one more update. A periodic validation
    due inside that last rollout would score the model before its last update, a few steps
    before the validation at the end; :class:`ValidationCallback` skips it.
    """
    if rollout < 1 or total_timesteps < 1:
        raise ValueError(
            f"rollout and total_timesteps must be >= 1, got {rollout}, {total_timesteps}"
        )
    last = -(-total_timesteps // rollout)  # ceil
    return -(-num_timesteps // rollout) >= last


class ValidationCallback(BaseCallback):
    """Evaluate on fixed validation episodes at the start, every ``eval_freq`` callback calls
    (not in the final rollout) and at the end; keep the best.

    Before each evaluation the validation env is re-seeded with :data:`EVAL_SEED` (it replays
    the same episodes) and, if the model trains with VecNormalize, gets a copy of the
    training statistics. Each evaluation is appended to ``log_dir/evaluations.npz`` and
    logged (``eval/mean_reward``, ``eval/mean_ep_length``, ``eval/success_rate``); one whose
    :attr:`Checkpoint.score` beats every earlier one (the first wins a tie) becomes
    :attr:`best` and is passed to ``on_new_best``.
    """

    def __init__(
        self,
        eval_env: VecEnv,
        *,
        n_eval_episodes: int,
        eval_freq: int,
        total_timesteps: int,
        rollout: int,
        log_dir: Path,
        on_new_best: Callable[[Checkpoint], None],
    ) -> None:
        super().__init__(verbose=0)
        self.eval_env = eval_env
        self.n_eval_episodes = n_eval_episodes
        self.eval_freq = eval_freq
        self.total_timesteps = total_timesteps
        self.rollout = rollout
        self.log_dir = log_dir
        self.on_new_best = on_new_best
        self.best: Checkpoint | None = None
        self.history: list[Checkpoint] = []
        self._raw: dict[str, list[Any]] = {
            "timesteps": [],
            "results": [],
            "ep_lengths": [],
            "successes": [],
        }
        self._last_eval: int | None = None

    def _on_training_start(self) -> None:
        self.evaluate()

    def _on_step(self) -> bool:
        due = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if due and not in_final_rollout(self.num_timesteps, self.total_timesteps, self.rollout):
            self.evaluate()
        return True

    def _on_training_end(self) -> None:
        if self._last_eval != self.num_timesteps:
            self.evaluate()

    def evaluate(self) -> Checkpoint:
        """One evaluation of the current model on the validation episodes."""
        self.eval_env.seed(EVAL_SEED)
        if self.model.get_vec_normalize_env() is not None:
            sync_envs_normalization(self.training_env, self.eval_env)
        successes: list[bool] = []

        def collect(locals_: dict[str, Any], _globals: dict[str, Any]) -> None:
            # evaluate_policy's documented per-step hook: the step's info and done flag
            if locals_["done"] and locals_["info"].get("is_success") is not None:
                successes.append(bool(locals_["info"]["is_success"]))

        returns, lengths = evaluate_policy(
            self.model,
            self.eval_env,
            n_eval_episodes=self.n_eval_episodes,
            deterministic=True,
            return_episode_rewards=True,
            warn=False,
            callback=collect,
        )
        self._last_eval = self.num_timesteps
        self._save_raw(returns, lengths, successes)  # type: ignore[arg-type]
        mean_return = float(np.mean(returns))
        self.logger.record("eval/mean_reward", mean_return)
        self.logger.record("eval/mean_ep_length", np.mean(lengths))
        if successes:
            self.logger.record("eval/success_rate", np.mean(successes))
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(self.num_timesteps)
        checkpoint = Checkpoint(
            timesteps=int(self.num_timesteps),
            success_rate=float(np.mean(successes)) if successes else 0.0,
            mean_return=mean_return,
            episodes=len(successes),
        )
        self.history.append(checkpoint)
        if self.best is None or checkpoint.score > self.best.score:
            self.best = checkpoint
            self.on_new_best(checkpoint)
        return checkpoint

    def _save_raw(self, returns: list[float], lengths: list[int], successes: list[bool]) -> None:
        raw = self._raw
        raw["timesteps"].append(self.num_timesteps)
        raw["results"].append(returns)
        raw["ep_lengths"].append(lengths)
        if successes:
            raw["successes"].append(successes)
        arrays = {k: v for k, v in raw.items() if v}
        buf = io.BytesIO()
        np.savez(buf, **arrays)  # type: ignore[arg-type]
        atomic_write_bytes(self.log_dir / EVALUATIONS, buf.getvalue())


def actor_parameters(policy: Any) -> list[Any]:
    """The parameters that move the action distribution of an SB3 ``ActorCriticPolicy``:
    the policy branch of its MLP, the mean-action layer and the log std (the features
    extractor of ``MlpPolicy`` is a parameter-free flatten)."""
    params = [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters()]
    log_std = getattr(policy, "log_std", None)
    return params if log_std is None else [*params, log_std]


class CriticWarmup(BaseCallback):
    """Hold the actor still for the first ``updates`` PPO updates, so the value function
    first learns the returns of the policy it starts from (residual policy learning: with a
    zero-initialised actor, the paper's controller) and the first advantages the actor sees
    are not the noise of an untrained critic.

    The actor's parameters stop taking gradients (Adam skips a parameter without one), so
    the rollouts of those updates are the initial policy's, exactly; they are released
    before update ``updates + 1``.
    """

    def __init__(self, updates: int):
        super().__init__()
        if isinstance(updates, bool) or not isinstance(updates, int) or updates < 0:
            raise ValueError(f"updates={updates!r} must be an integer >= 0")
        self.updates = updates
        self.rollouts = 0
        self.frozen = False

    def _set_actor(self, trainable: bool) -> None:
        for p in actor_parameters(self.model.policy):
            p.requires_grad_(trainable)
        self.frozen = not trainable

    def _on_training_start(self) -> None:
        if self.updates > 0:
            self._set_actor(False)

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        # called after collecting rollout k, before the update that trains on it
        self.rollouts += 1
        if self.frozen and self.rollouts > self.updates:
            self._set_actor(True)
        self.logger.record("train/actor_frozen", float(self.frozen))
