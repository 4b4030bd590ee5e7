"""Hand-written residual entries: reachability checks of the residual action spaces.

A learned entry that does not beat the paper's controller may fail because learning failed
or because its action space cannot help. A few lines of hand-written feedback in the same
action space tell the two apart (issue 25). Each class here is a
:class:`baselines.policies.Policy`: ``--policy baselines.handwritten:FootholdFeedback`` in
``baselines.evaluate``, ``--entry NAME=baselines.handwritten:FootholdFeedback`` on the board.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from baselines.policies import AMPLITUDE_ID, FOOTHOLD_ID
from frog_env import constants as C
from frog_env.amplitude import AmplitudeConfig
from frog_env.checks import non_negative, real
from frog_env.controller import ControllerConfig
from frog_env.cpg import CPGConfig
from frog_env.envs.residual_v0 import AMPLITUDE_RESIDUAL_SCALE, STEP_RESIDUAL_SCALE
from frog_env.feedback import FEEDBACK_PARTS, FEEDBACK_SIZE
from frog_env.observation import observation_structure

_MEAN_START: Final = FEEDBACK_PARTS["foothold_error_last"]
"""Offset of ``foothold_error_mean`` inside the feedback vector."""
LEG_LENGTH: Final = AmplitudeConfig().leg_length
"""The controller's leg length (m): foot travel per radian of hip rotation near vertical."""
MAX_CORRECTION: Final = 0.05
"""Largest step correction (m) :class:`FootholdFeedback` makes: the planner's safety margin,
so a corrected foothold stays outside the zones the planner kept it clear of."""


def foothold_bias(obs: NDArray[np.float32]) -> NDArray[np.float64]:
    """Each leg's averaged foothold error (m) from an observation with the feedback features
    last (``feedback_obs=True``)."""
    start = obs.shape[-1] - FEEDBACK_SIZE + _MEAN_START
    return obs[start : start + 4].astype(np.float64)


def own_spec(policy: Any, at_defaults: bool) -> None:
    """Drop the class's spec from ``policy`` unless it was built with the defaults.

    A spec (``"package.module:ClassName"``) rebuilds a policy with no arguments, which is how
    evaluation workers get theirs (:func:`baselines.policies.load_class`); a policy built
    with other arguments must travel to them whole (pickled), or every worker would run the
    default one.
    """
    if not at_defaults:
        policy.spec = None


class _BiasFeedback:
    """Shared part: the env id's ``feedback_obs`` and a gain; no state between steps."""

    def __init__(self, name: str, gain: float, other_defaults: bool = True) -> None:
        self.name = name
        self.gain = non_negative("gain", gain)
        self.env_kwargs: dict[str, Any] = {"feedback_obs": True}
        own_spec(self, self.gain == 1.0 and other_defaults)

    def reset(self, seed: int | None) -> None:
        del seed


class FootholdFeedback(_BiasFeedback):
    """Aim each leg's step against its foothold bias: residual = -gain x the leg's averaged
    foothold error, at most :data:`MAX_CORRECTION`.

    ``FrogCrossFoothold-v0`` with ``feedback_obs=True``: the error is the realised touchdown
    minus the foothold planned for it *including* the residual, so a steady bias b (feet land
    short under a payload, long with a leg believed too short) gives a residual -b and the
    foot lands on the planner's foothold; the correction does not wind up.
    """

    env_id = FOOTHOLD_ID
    spec: str | None = "baselines.handwritten:FootholdFeedback"

    def __init__(
        self, name: str = "foothold_feedback", gain: float = 1.0, cap: float = MAX_CORRECTION
    ) -> None:
        self.cap = non_negative("cap", cap)
        super().__init__(name, gain, self.cap == MAX_CORRECTION)

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        step = np.clip(-self.gain * foothold_bias(obs), -self.cap, self.cap)
        return (step / STEP_RESIDUAL_SCALE).astype(np.float32)


class AmplitudeFeedback(_BiasFeedback):
    """The same rule in the amplitude space: each leg's forward amplitude theta+ (eq. 7) is
    changed by -gain x its averaged foothold error / leg length, the small-angle foot travel
    of a hip rotation, at most one ``amplitude_residual_scale`` (0.05 rad, about 3.7 cm).

    ``FrogCrossAmplitude-v0`` with ``feedback_obs=True``; the backward amplitudes theta-
    keep the controller's values (zero residual).
    """

    env_id = AMPLITUDE_ID
    spec: str | None = "baselines.handwritten:AmplitudeFeedback"

    def __init__(self, name: str = "amplitude_feedback", gain: float = 1.0) -> None:
        super().__init__(name, gain)

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        theta = -self.gain * foothold_bias(obs) / LEG_LENGTH
        action = np.zeros((4, 2))
        action[:, 0] = np.clip(theta / AMPLITUDE_RESIDUAL_SCALE, -1.0, 1.0)
        return action.reshape(-1).astype(np.float32)


class ConstantStep:
    """The same step residual (m) for every leg in every period, whatever the observation:
    the simplest probe of whether the step-residual space has room on a suite
    (``benchmarks.constant_step``). ``step = 0`` is the paper's controller."""

    env_id = FOOTHOLD_ID
    spec: str | None = "baselines.handwritten:ConstantStep"

    def __init__(self, step: float = 0.0, name: str | None = None) -> None:
        self.step = real("step", step)
        if abs(self.step) > STEP_RESIDUAL_SCALE:
            raise ValueError(
                f"step must be within +-{STEP_RESIDUAL_SCALE} m (one action unit), got {step!r}"
            )
        self.name = name or f"constant_step_{100 * self.step:+g}cm"
        self.env_kwargs: dict[str, Any] = {}
        self._action = np.full(4, self.step / STEP_RESIDUAL_SCALE, dtype=np.float32)
        own_spec(self, self.step == 0.0)

    def reset(self, seed: int | None) -> None:
        del seed

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        del obs
        return self._action.copy()


_FRONT, _HIND = np.array([1.0, 1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0, 1.0])
AMPLITUDE_SHAPES: Final[dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]] = {
    "longer": (_FRONT + _HIND, _FRONT + _HIND),
    "shorter": (-_FRONT - _HIND, -_FRONT - _HIND),
    "lean_forward": (_FRONT + _HIND, -_FRONT - _HIND),
    "lean_back": (-_FRONT - _HIND, _FRONT + _HIND),
    "front_forward": (_FRONT, -_FRONT),
    "hind_back": (-_HIND, _HIND),
    "spread": (_FRONT - _HIND, _HIND - _FRONT),
    "narrow": (_HIND - _FRONT, _FRONT - _HIND),
}
"""Signs of a :class:`ConstantAmplitude`'s (theta+, theta-) residuals, per leg (LF, RF, LH,
RH): ``longer`` strides with both amplitudes up, ``lean_forward`` shifts every leg's sweep
forward (theta+ up, theta- down), ``spread`` moves the front feet forward and the hind feet
back, widening the support under the trunk; ``shorter``, ``lean_back`` and ``narrow`` are
their opposites."""


class ConstantAmplitude:
    """The same amplitude residual at every control step, whatever the observation: the
    amplitude space's counterpart of :class:`ConstantStep` (``benchmarks.constant_amplitude``).
    ``size`` (rad, at most one ``amplitude_residual_scale``) times the signs of ``shape``
    (:data:`AMPLITUDE_SHAPES`); ``size = 0`` is the paper's controller."""

    env_id = AMPLITUDE_ID
    spec: str | None = "baselines.handwritten:ConstantAmplitude"

    def __init__(self, shape: str = "longer", size: float = 0.0, name: str | None = None) -> None:
        if shape not in AMPLITUDE_SHAPES:
            raise ValueError(f"shape={shape!r} must be one of {', '.join(AMPLITUDE_SHAPES)}")
        self.shape = shape
        self.size = real("size", size)
        if abs(self.size) > AMPLITUDE_RESIDUAL_SCALE:
            raise ValueError(
                f"size must be within +-{AMPLITUDE_RESIDUAL_SCALE} rad (one action unit), "
                f"got {size!r}"
            )
        self.name = name or f"constant_amplitude_{shape}_{1000 * self.size:+g}mrad"
        self.env_kwargs: dict[str, Any] = {}
        plus, minus = AMPLITUDE_SHAPES[shape]
        units = self.size / AMPLITUDE_RESIDUAL_SCALE * np.stack([plus, minus], axis=1)
        self._action = units.reshape(-1).astype(np.float32)
        own_spec(self, self.shape == "longer" and self.size == 0.0)

    def reset(self, seed: int | None) -> None:
        del seed

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        del obs
        return self._action.copy()


TEMPO_RANGE: Final = (0.5, 2.0)
"""Accepted :class:`Tempo` scales (the CPG periods' factor)."""


class Tempo:
    """The paper's controller with both CPG periods (trot 0.8 s, walk 1.0 s; duty factors
    kept) ``scale`` times as long: the same footholds at another speed, the probe of whether
    a slower or faster gait alone helps on a suite (``benchmarks.tempo``). ``scale = 1`` is
    the paper's controller. The zero residual of the foothold id."""

    env_id = FOOTHOLD_ID
    spec: str | None = "baselines.handwritten:Tempo"

    def __init__(self, scale: float = 1.0, name: str | None = None) -> None:
        self.scale = real("scale", scale)
        lo, hi = TEMPO_RANGE
        if not lo <= self.scale <= hi:
            raise ValueError(f"scale must be in [{lo}, {hi}], got {scale!r}")
        self.name = name or f"tempo_x{self.scale:g}"
        base = ControllerConfig()
        cfg = replace(base, trot=self._slowed(base.trot), walk=self._slowed(base.walk))
        self.env_kwargs: dict[str, Any] = {"controller": cfg}
        own_spec(self, self.scale == 1.0)

    def _slowed(self, cpg: CPGConfig) -> CPGConfig:
        """``cpg`` with both frequencies (eq. 4) divided by the scale: every period and
        phase duration ``scale`` times as long (1: the same config, bit for bit)."""
        return replace(
            cpg,
            omega_stance=cpg.omega_stance / self.scale,
            omega_swing=cpg.omega_swing / self.scale,
        )

    def reset(self, seed: int | None) -> None:
        del seed

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        del obs
        return np.zeros(C.N_LEGS, dtype=np.float32)


def _offset(part: str) -> int:
    """Index of the first entry of ``part`` in the observation (:mod:`frog_env.observation`)."""
    parts = list(observation_structure(1).items())
    names = [name for name, _ in parts]
    return sum(size for _, size in parts[: names.index(part)])


_FORWARD_SPEED: Final = _offset("trunk_linvel")
"""Index of the trunk's forward velocity (trunk frame, m/s) in the observation."""


class OverspeedBrake:
    """Shorten every leg's push-off while the trunk runs too fast: theta- (the stance
    amplitude, eqs 6-7) changed by ``-gain x (v - speed)`` rad when the trunk's forward
    velocity v (m/s) is above ``speed``, at most one ``amplitude_residual_scale``; theta+
    keeps the controller's value, so the feet still land where the planner put them.

    Under low friction the baseline's falls come after the trunk has sped up to two or three
    times its walking speed and then pitches over its front legs (``benchmarks.fall_modes``,
    docs/training.md). ``FrogCrossAmplitude-v0``; no state between steps.
    """

    env_id = AMPLITUDE_ID
    spec: str | None = "baselines.handwritten:OverspeedBrake"

    def __init__(
        self, name: str = "overspeed_brake", gain: float = 0.4, speed: float = 0.3
    ) -> None:
        self.name = name
        self.gain = non_negative("gain", gain)
        self.speed = non_negative("speed", speed)
        self.env_kwargs: dict[str, Any] = {}
        own_spec(self, self.gain == 0.4 and self.speed == 0.3)

    def reset(self, seed: int | None) -> None:
        del seed

    def act(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        over = max(0.0, float(obs[_FORWARD_SPEED]) - self.speed)
        units = min(1.0, self.gain * over / AMPLITUDE_RESIDUAL_SCALE)
        action = np.zeros((4, 2), dtype=np.float32)
        action[:, 1] = -units
        return action.reshape(-1)
