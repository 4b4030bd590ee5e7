"""Motion amplitude adjustment (paper section II-B, eqs 5-8), pure numpy.

The CPG gives normalised signals x_i in [-1, 1]; this stage turns them into leg angles with
separate forward (theta+) and backward (theta-) amplitudes so each foot lands where the
planner wants it. Angles in rad, lengths in m. Leg order: ``frog_env.constants.LEGS``.

Units: the paper's u mixes angle and length. Here ``u`` is a length (m): the forward swing
that must be removed so a short step lands behind the hip, ``u = -L sin(phi_td)`` for a
touchdown leg angle ``phi_td < 0``. Eq. 8 saturates the hip signal at the angle
``-asin(u / L)``; eq. 6 subtracts the length ``u``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frog_env import libm
from frog_env.checks import check_fields

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class AmplitudeConfig:
    """Constants of eqs 5-8."""

    leg_length: float = 0.75
    """L (m), hip-to-foot distance in stance."""
    switch_rate: float = 20.0
    """alpha of eq. 5: how sharply the amplitude switches from theta- to theta+ at x = 0."""
    saturation_rate: float = 60.0
    """a of eq. 8 (1/rad): how sharply the hip signal saturates at -u."""
    max_amplitude: float = 0.4
    """Largest hip amplitude (rad), the paper's 0.4 rad."""

    def __post_init__(self) -> None:
        check_fields(self)
        for name in ("leg_length", "switch_rate", "saturation_rate", "max_amplitude"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"AmplitudeConfig.{name}={value!r} must be finite and > 0")
        if self.max_amplitude >= np.pi / 2:
            raise ValueError(f"AmplitudeConfig.max_amplitude={self.max_amplitude} must be < pi/2")


@dataclass(frozen=True)
class Amplitudes:
    """Amplitudes of one period for the four legs, and what had to be clipped."""

    theta_plus: FloatArray
    theta_minus: FloatArray
    u: FloatArray = field(default_factory=lambda: np.zeros(4))
    clipped: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(4, dtype=bool))
    """Legs whose requested amplitude exceeded ``max_amplitude`` (or asin's domain)."""

    @classmethod
    def zeros(cls) -> Amplitudes:
        return cls(np.zeros(4), np.zeros(4))


def _asin_clipped(ratio: FloatArray, limit: float) -> tuple[FloatArray, NDArray[np.bool_]]:
    """asin(ratio) limited to [-limit, limit]; reports which entries were limited."""
    lim = np.sin(limit)
    clipped = np.abs(ratio) > lim
    return libm.asin(np.clip(ratio, -lim, lim)), clipped


def switched_amplitude(
    x: ArrayLike, theta_plus: ArrayLike, theta_minus: ArrayLike, switch_rate: float
) -> FloatArray:
    """Eq. 5: ``k_theta = theta+ / (exp(-alpha x) + 1) + theta- / (exp(alpha x) + 1)``."""
    x = np.asarray(x, dtype=np.float64)
    w_plus = 0.5 * (1.0 + np.tanh(0.5 * switch_rate * x))  # = 1 / (exp(-alpha x) + 1)
    return np.asarray(theta_plus) * w_plus + np.asarray(theta_minus) * (1.0 - w_plus)


def saturate(signal: ArrayLike, u_angle: ArrayLike, rate: float) -> FloatArray:
    """Eq. 8 as a ceiling: ``X_bar = X / (exp(a (X + u)) + 1) - u / (exp(-a (X + u)) + 1)``.

    A logistic blend between X and the constant -u, i.e. a smooth ``min(X, -u)`` (rad): the
    swing of a short step stops at the leg angle -u short of neutral, and the next stance
    starts there. The transcription's signs give a smooth ``max`` (a floor), which would
    limit the backward sweep instead and land the foot a full theta- ahead; we swap the
    signs of the exponents, the reading that lands the foot on the planned foothold
    (docs/paper-mapping.md).
    """
    X = np.asarray(signal, dtype=np.float64)
    u = np.asarray(u_angle, dtype=np.float64)
    w = 0.5 * (1.0 + np.tanh(0.5 * rate * (X + u)))  # = 1 / (exp(-a (X + u)) + 1)
    return X * (1.0 - w) - u * w


def hip_signal(x: ArrayLike, amps: Amplitudes, cfg: AmplitudeConfig) -> FloatArray:
    """Leg angle (rad) of each leg: eq. 5 times x, then eq. 8 where ``u > 0``."""
    x = np.asarray(x, dtype=np.float64)
    X = switched_amplitude(x, amps.theta_plus, amps.theta_minus, cfg.switch_rate) * x
    u_angle = libm.asin(np.clip(amps.u / cfg.leg_length, 0.0, 1.0))
    return np.where(amps.u > 0.0, saturate(X, u_angle, cfg.saturation_rate), X)


def adjust_hip_displacement(H: float, prev: Amplitudes, cfg: AmplitudeConfig) -> float:
    """The rules on k_H below eq. 7 (lengths, m).

    * all previous forward amplitudes zero (starting from standstill): H is halved;
    * H smaller than what the previous forward amplitudes already provide: H is raised to
      ``max_i L sin(k-1_theta+_i)`` (the paper's ``max(k-1_theta+_i)`` read in length units).
    """
    forward = cfg.leg_length * np.sin(prev.theta_plus)
    if np.all(prev.theta_plus == 0.0):
        return 0.5 * H
    return float(max(H, float(np.max(forward))))


def theta_minus_from_H(
    H: float, prev: Amplitudes, cfg: AmplitudeConfig
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Eq. 6 solved for k_theta-: ``L sin(theta-) = H - L sin(k-1_theta+) + k-1_u``."""
    ratio = (H - cfg.leg_length * np.sin(prev.theta_plus) + prev.u) / cfg.leg_length
    theta, clipped = _asin_clipped(ratio, cfg.max_amplitude)
    return np.maximum(theta, 0.0), clipped


def forward_amplitude(
    S: ArrayLike, theta_minus: ArrayLike, cfg: AmplitudeConfig
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Eq. 7 solved for k_theta+, with the short-step rule of eq. 8.

    ``L sin(theta+) = S - L sin(theta-)``. If that is negative (a step shorter than the
    backward amplitude alone gives), theta+ = 0 and ``u = L sin(theta-) - S`` (m) is the
    forward swing to remove (eq. 8, ``k_u = k_theta- - k_S`` in consistent units).
    Returns (theta+, u, clipped).
    """
    S = np.asarray(S, dtype=np.float64)
    rest = S - cfg.leg_length * np.sin(np.asarray(theta_minus, dtype=np.float64))
    theta_plus, clipped = _asin_clipped(np.maximum(rest, 0.0) / cfg.leg_length, cfg.max_amplitude)
    u = np.maximum(-rest, 0.0)
    u_limit = cfg.leg_length * np.sin(cfg.max_amplitude)
    clipped = clipped | (u > u_limit)
    return theta_plus, np.minimum(u, u_limit), clipped


def adjust(H: float, S: ArrayLike, prev: Amplitudes, cfg: AmplitudeConfig) -> Amplitudes:
    """One period of amplitude adjustment: planner's (H, S_i) -> (theta+_i, theta-_i, u_i).

    Applies the H rules, eq. 6 for theta-, then eq. 7 / eq. 8 for theta+ and u.
    """
    H_eff = adjust_hip_displacement(float(H), prev, cfg)
    theta_minus, clip_minus = theta_minus_from_H(H_eff, prev, cfg)
    theta_plus, u, clip_plus = forward_amplitude(S, theta_minus, cfg)
    return Amplitudes(theta_plus, theta_minus, u, clip_minus | clip_plus)


def step_length(amps: Amplitudes, cfg: AmplitudeConfig) -> FloatArray:
    """Eq. 7 forward: ``S = L sin(theta-) + L sin(theta+) - u`` (m)."""
    L = cfg.leg_length
    return L * np.sin(amps.theta_minus) + L * np.sin(amps.theta_plus) - amps.u


def hip_displacement(amps: Amplitudes, prev: Amplitudes, cfg: AmplitudeConfig) -> FloatArray:
    """Eq. 6 forward: ``H = L sin(k-1_theta+) + L sin(k_theta-) - k-1_u`` per leg (m)."""
    L = cfg.leg_length
    return L * np.sin(prev.theta_plus) + L * np.sin(amps.theta_minus) - prev.u
