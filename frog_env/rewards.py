"""Reward terms and episode-end tests, pure functions of the measured quantities."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (see the env docstrings)."""

    forward: float = 1.0
    """Per m/s of trunk forward velocity over the step."""
    energy: float = 0.002
    """Per joule of positive actuator work in the step."""
    violation: float = 10.0
    """Per touchdown inside a forbidden zone."""
    fall: float = 50.0
    """Once, when the robot falls (or the physics diverges)."""

    def __post_init__(self) -> None:
        for name in ("forward", "energy", "violation", "fall"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or value != value or abs(value) == float("inf"):
                raise ValueError(f"reward weight {name}={value!r} must be a finite number")


def reward_terms(
    weights: RewardWeights,
    dx: float,
    dt: float,
    energy: float,
    new_violations: int,
    fell: bool,
) -> dict[str, float]:
    """Named reward terms; the step reward is their sum (``info['reward_*']``)."""
    return {
        "reward_forward": weights.forward * dx / dt,
        "reward_energy": -weights.energy * energy,
        "reward_violation": -weights.violation * float(new_violations),
        "reward_fall": -weights.fall if fell else 0.0,
    }


def total(terms: dict[str, float]) -> float:
    """Sum of the terms in a fixed order, so the identity holds bit for bit."""
    out = 0.0
    for key in sorted(terms):
        out += terms[key]
    return out


def has_fallen(height: float, tilt: float, min_height: float, max_tilt: float) -> bool:
    """Fall: trunk centre below ``min_height`` (m) or tilted more than ``max_tilt`` (rad)."""
    return height < min_height or tilt > max_tilt
