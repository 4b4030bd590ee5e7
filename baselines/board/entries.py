"""Who is on the leaderboard, and the configurations it runs in.

Entries (:data:`BUILTIN_ENTRIES`):

================== ======== ==================================================================
name               kind     what
================== ======== ==================================================================
scripted           builtin  the paper's controller (``FrogCrossFoothold-v0``, zero residual)
blind              builtin  CPG trot, no planner (``planner_mode="blind"``)
random             builtin  uniform random step residuals in [-1, 1]^4
foothold_feedback  builtin  hand-written: minus each leg's averaged foothold error
                            (:class:`baselines.handwritten.FootholdFeedback`), the
                            reachability check of the step-residual action space
amplitude_feedback builtin  the same rule on theta+
                            (:class:`baselines.handwritten.AmplitudeFeedback`), the
                            amplitude space's check
ppo_foothold       learned  PPO step-length residuals (``FrogCrossFoothold-v0``), train.ppo
ppo_amplitude      learned  PPO amplitude residuals (``FrogCrossAmplitude-v0``), train.ppo
ppo_scratch        learned  PPO from scratch on joint targets (``FrogCross-v0``), train.ppo
================== ======== ==================================================================

A user entry (``--entry NAME=SPEC``) is anything :func:`baselines.policies.load_policy`
accepts; the same NAME given several times is one entry with several seeds.

Configurations (``--config``; each flag given on the command line wins):

======= ============================================ ======== ====== ========= ==========
name    suites                                       episodes seeds  timesteps max time
======= ============================================ ======== ====== ========= ==========
full    nominal: flat sparse dense ditch noisy       20       0 1 2  train.ppo suite's
        impassable; robustness: payload slippery     100             defaults  (120 s,
        weak pushed miscalibrated robust                                       60 s)
small   flat sparse; robust                          1; 1     0      200       5 s
======= ============================================ ======== ====== ========= ==========

Episodes are per suite: ``episodes`` for a nominal suite, ``robust_episodes`` for one of
:data:`baselines.suites.ROBUST_SUITES` (a perturbation drawn per episode needs more of
them: the smallest paired difference the board can resolve,
:func:`baselines.stats.resolvable_difference`, is 25 points at 20 episodes, 5 at 100).
``small`` also trains with one env, 64-step rollouts, 1-episode evaluations only at start
and end, on 2 m training layouts: a smoke test of the whole chain, not a result.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

from baselines.policies import AMPLITUDE_ID, CROSS_ID, FOOTHOLD_ID
from baselines.suites import ROBUST_SUITES

NOMINAL_BOARD_SUITES: Final = ("flat", "sparse", "dense", "ditch", "noisy", "impassable")
"""The nominal track (the paper's job; fig6 is one layout, not a suite to rank on)."""
ROBUST_NAMES: Final = tuple(s.name for s in ROBUST_SUITES)
"""The robustness track."""
ALL_SUITES: Final = NOMINAL_BOARD_SUITES + ROBUST_NAMES
FIGURES: Final[tuple[tuple[str, str, float, str], ...]] = (
    ("success", "success %", 100.0, ".0f"),
    ("violations", "violations/ep", 1.0, ".2f"),
    ("fell", "falls %", 100.0, ".0f"),
    ("speed", "speed m/s", 1.0, ".3f"),
    ("cost_of_transport", "CoT", 1.0, ".2f"),
    ("foothold_error_mean", "foothold err cm", 100.0, ".1f"),
)
"""(episode figure, table header, display scale, format) of every leaderboard column."""
RATE_FIGURES: Final = ("success", "fell")
"""The figures that are 0/1 per episode (rates with a binomial interval)."""
BASELINE: Final = "scripted"
"""The entry every other is compared with, episode by episode."""
KINDS: Final = ("builtin", "learned", "user")


@dataclass(frozen=True)
class Entry:
    """One leaderboard row group."""

    name: str
    kind: str
    """``builtin`` (a :func:`load_policy` name), ``learned`` (trained here), ``user``."""
    description: str
    specs: tuple[str, ...] = ()
    """Policy specs (one per seed) of builtin and user entries."""
    env_id: str | None = None
    """Training env id of a learned entry."""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind={self.kind!r} must be one of {KINDS}")
        if (self.kind == "learned") != (self.env_id is not None):
            raise ValueError(f"entry {self.name!r}: env_id is for learned entries, and needed")


BUILTIN_ENTRIES: Final[tuple[Entry, ...]] = (
    Entry("scripted", "builtin", "the paper's controller (zero residual)", ("scripted",)),
    Entry("blind", "builtin", "CPG trot, no planner", ("blind",)),
    Entry("random", "builtin", "uniform random step residuals", ("random",)),
    Entry(
        "foothold_feedback",
        "builtin",
        "hand-written step residuals against each leg's foothold bias",
        ("baselines.handwritten:FootholdFeedback",),
    ),
    Entry(
        "amplitude_feedback",
        "builtin",
        "hand-written forward-amplitude residuals against each leg's foothold bias",
        ("baselines.handwritten:AmplitudeFeedback",),
    ),
    Entry("ppo_foothold", "learned", "PPO step-length residuals", env_id=FOOTHOLD_ID),
    Entry("ppo_amplitude", "learned", "PPO amplitude residuals", env_id=AMPLITUDE_ID),
    Entry("ppo_scratch", "learned", "PPO from scratch, joint targets", env_id=CROSS_ID),
)


@dataclass(frozen=True)
class Config:
    """A leaderboard configuration (see the module docstring)."""

    suites: tuple[str, ...] = ALL_SUITES
    episodes: int = 20
    """Test episodes (0..n-1) of every nominal suite."""
    robust_episodes: int = 100
    """Test episodes of every robustness suite (:data:`ROBUST_NAMES`)."""
    train_seeds: tuple[int, ...] = (0, 1, 2)
    timesteps: int | None = None
    """Training steps per run (None: train.ppo's per-env defaults)."""
    workers: int = 2
    robots: int = 1
    """Episodes each worker runs at once, in lockstep (``baselines.evaluate --robots``):
    the same figures, the controller ids' CPG and joint-target work batched."""
    max_time: float | None = None
    """Simulated seconds per evaluation episode (None: the suite's)."""
    train_args: tuple[str, ...] = ()
    """Extra ``train.ppo`` flags of every training run."""
    checkpoint: str = "best"
    """Which model of a training run is evaluated: ``"best"``, the run's best validation
    checkpoint (``<run>/best/``), or ``"final"``, its last."""
    backend: str = "process"
    """Worker pool of the episodes and the training runs (:mod:`baselines.backends`)."""
    ray_address: str | None = None
    """Ray cluster of ``backend="ray"`` (None: ``$RAY_ADDRESS``, else a local Ray)."""
    train_workers: int = 1
    """Training runs at a time. Each already runs ``n_envs`` env processes, so on one
    machine one at a time is the right default; a Ray cluster can take more."""

    def __post_init__(self) -> None:
        for name in ("episodes", "robust_episodes", "robots"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name}={value!r} must be an int >= 1")

    def episodes_of(self, suite: str) -> int:
        """Test episodes of ``suite``: :attr:`robust_episodes` on the robustness track."""
        return self.robust_episodes if suite in ROBUST_NAMES else self.episodes

    def suite_episodes(self) -> dict[str, int]:
        """``{suite: episodes}`` of the board, in table order."""
        return {s: self.episodes_of(s) for s in self.suites}


CONFIGS: Final[dict[str, Config]] = {
    "full": Config(robots=8),
    "small": Config(
        suites=("flat", "sparse", "robust"),
        episodes=1,
        robust_episodes=1,
        train_seeds=(0,),
        timesteps=200,
        workers=1,
        max_time=5.0,
        train_args=tuple(
            "--n-envs 1 --n-steps 64 --batch-size 64 --eval-freq 0 --eval-episodes 1 "
            "--goal-x 2".split()
        ),
    ),
}
