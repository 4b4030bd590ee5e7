"""Oscillator state + amplitudes -> joint position targets (pure numpy).

The hip follows x_i through the amplitude adjustment (eqs 5 and 8) as a *leg angle*, the
knee flexes with y_i while y_i < 0 (swing) to lift the foot and stays at its stance flexion
while y_i >= 0 (paper, section II-A: "x_i is the hip joint trajectory, y_i (when y_i < 0) the
knee joint trajectory"). The leg angle becomes a hip joint angle through the knee
compensation of :mod:`frog_env.constants` (``hip = leg_angle + knee / 2``), so a knee flexion
shortens the leg without moving the foot fore or aft.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frog_env import constants as C
from frog_env import libm
from frog_env.amplitude import AmplitudeConfig, Amplitudes, hip_signal
from frog_env.checks import check_fields

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class JointTargetConfig:
    """Knee trajectory parameters (rad)."""

    knee_stance: float = C.KNEE_STANCE
    """Knee flexion in stance and at rest."""
    knee_lift: float = 0.8
    """Extra knee flexion at mid-swing (y_i = -1): about 0.12 m of foot clearance."""
    stance_profile: Literal["linear", "cosine", "affine"] = "affine"
    """How x_i drives the hip in stance. "cosine": x_i itself (the paper), so the hip sweeps
    fastest at mid-stance and stops at both ends; "linear": ``(2/pi) asin(x_i)``, the same
    end points at a constant sweep speed, so overlapping stance legs agree on one trunk
    velocity (extension, see docs/paper-mapping.md); "affine": linear in time from the landing
    angle (+theta+, or -asin(u/L) after eq. 8) straight to -theta-, so the hip sweeps at one
    constant speed over the whole stance even when theta+ != theta- (eq. 5's switch would give
    two speeds, one per half; extension). The swing always follows x_i."""

    level_hips: bool = True
    """Extension: lengthen the leg (less knee flexion) as it swings away from the vertical so
    the hip height is the same at every leg angle, ``2 l cos(knee/2) cos(leg) = const``. The
    paper neglects the AEP/PEP height difference, but with stiff position-controlled legs
    a few mm decide which feet carry the trunk: uncompensated, the trunk rocks onto the
    legs nearest the vertical."""
    swing_reach: float = 1.3
    """Extension: the swing's hip input is ``clip(-1 + reach (x + 1), -1, 1)``: with
    reach > 1 the leg reaches its forward amplitude before the end of the swing and the
    foot then comes down onto the foothold, instead of arriving and landing at once.
    1.0 is the paper's x_i. Default 1.3: with 1.0 long walk strides touched down 7-10 cm
    short, the trunk's pitch bringing the ground up before the swing had reached forward."""
    lift_exponent: float = 1.0
    """Shape of the knee lift over the swing, ``knee_lift * (-y)**p``: p < 1 keeps the foot
    high for longer before it comes down (long strides), p = 1 is the paper's y_i."""
    min_knee: float = 0.05
    """Smallest knee flexion (rad) the levelling may command (a straight knee is singular)."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.stance_profile not in ("linear", "cosine", "affine"):
            raise ValueError(
                f"JointTargetConfig.stance_profile={self.stance_profile!r} must be "
                "'linear', 'cosine' or 'affine'"
            )
        for name in ("knee_stance", "knee_lift"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"JointTargetConfig.{name}={value!r} must be finite and >= 0")


def knee_angle(y: ArrayLike, cfg: JointTargetConfig) -> FloatArray:
    """Knee flexion (rad): stance value plus ``knee_lift * (-y)`` while y < 0 (swing)."""
    y = np.asarray(y, dtype=np.float64)
    return cfg.knee_stance + cfg.knee_lift * libm.power(np.maximum(-y, 0.0), cfg.lift_exponent)


def shaped_hip_input(x: ArrayLike, y: ArrayLike, cfg: JointTargetConfig) -> FloatArray:
    """The oscillator output fed to eq. 5: x_i, or ``(2/pi) asin(x_i)`` in stance if linear."""
    x = np.clip(np.asarray(x, dtype=np.float64), -1.0, 1.0)
    swing = np.clip(-1.0 + cfg.swing_reach * (x + 1.0), -1.0, 1.0)
    if cfg.stance_profile == "cosine":
        return np.where(np.asarray(y) >= 0.0, x, swing)
    return np.where(np.asarray(y) >= 0.0, (2.0 / np.pi) * libm.asin(x), swing)


def joints_from_leg(leg_angle: ArrayLike, knee: ArrayLike) -> FloatArray:
    """Interleave (hip, knee) per leg in JOINT_NAMES order; hip = leg angle + knee / 2.
    Shapes (4,) -> (8,), or (..., 4) -> (..., 8) for a batch."""
    leg_angle = np.asarray(leg_angle, dtype=np.float64)
    knee = np.asarray(knee, dtype=np.float64)
    shape = np.broadcast_shapes(leg_angle.shape, knee.shape)
    q = np.empty((*shape[:-1], 2 * C.N_LEGS))
    q[..., 0::2] = leg_angle + 0.5 * knee
    q[..., 1::2] = knee
    return q


def joint_targets(
    state: ArrayLike,
    amps: Amplitudes,
    amp_cfg: AmplitudeConfig,
    cfg: JointTargetConfig,
    scale: float = 1.0,
    stance_angle: ArrayLike | None = None,
    extension: ArrayLike | None = None,
) -> FloatArray:
    """The 8 joint targets (rad) for CPG state (4, 2); ``scale`` in [0, 1] fades the knee lift in.

    Elementwise over legs, so a batch works the same, bit for bit: states (..., 4, 2) with
    amplitudes, ``stance_angle`` and ``extension`` that broadcast to (..., 4) and ``scale``
    to (..., 1) give targets (..., 8). A NaN ``stance_angle`` entry is the same as None for
    that leg, zero ``extension`` the same as None.

    Only the knee lift is scaled: the hip amplitudes start at 0 (``Amplitudes.zeros``), so
    the leg angle starts continuous anyway, and scaling it made the first steps land up to
    0.15 m short of their footholds. ``extension`` (m, per leg) lengthens the levelled legs
    (the controller's ground seeking); None or zeros leave them at the stance height.
    """
    s = np.asarray(state, dtype=np.float64)
    x, y = s[..., 0], s[..., 1]
    leg = hip_signal(shaped_hip_input(x, y, cfg), amps, amp_cfg)
    if cfg.stance_profile == "affine":
        xl = (2.0 / np.pi) * libm.asin(np.clip(x, -1.0, 1.0))
        start = np.where(
            amps.u > 0.0,
            -libm.asin(np.clip(amps.u / amp_cfg.leg_length, 0.0, 1.0)),
            amps.theta_plus,
        )
        affine = start * 0.5 * (1.0 + xl) - amps.theta_minus * 0.5 * (1.0 - xl)
        leg = np.where(y >= 0.0, affine, leg)
    if stance_angle is not None:
        # Controller-integrated stance leg angles (the "velocity" stance mode); NaN entries
        # keep the phase-driven stance profile for that leg.
        sa = np.asarray(stance_angle, dtype=np.float64)
        leg = np.where((y >= 0.0) & np.isfinite(sa), sa, leg)
    base = level_knee(leg, cfg, extension) if cfg.level_hips else cfg.knee_stance
    knee = base + scale * (knee_angle(y, cfg) - cfg.knee_stance)
    return joints_from_leg(leg, knee)


def level_knee(
    leg_angle: ArrayLike, cfg: JointTargetConfig, extension: ArrayLike | None = None
) -> FloatArray:
    """Knee flexion (rad) that keeps the hip height of the stance knee at this leg angle,
    ``2 l cos(knee/2) cos(leg) = 2 l cos(knee_stance/2) + extension`` (l: thigh = shank)."""
    c = np.cos(0.5 * cfg.knee_stance)
    if extension is not None:
        c = c + np.asarray(extension, dtype=np.float64) / (2.0 * C.THIGH_LENGTH)
    c = c / np.cos(np.asarray(leg_angle, dtype=np.float64))
    return np.maximum(2.0 * libm.acos(np.clip(c, -1.0, 1.0)), cfg.min_knee)


def leg_angles(q: ArrayLike) -> FloatArray:
    """Inverse of :func:`joints_from_leg` for the hips: leg angle = hip - knee / 2 (rad)."""
    q = np.asarray(q, dtype=np.float64)
    return q[..., 0::2] - 0.5 * q[..., 1::2]
