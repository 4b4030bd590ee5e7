"""Reward terms and episode-end tests, pure functions of the measured quantities.

Every term is rounded to a multiple of ``2**-QUANTUM_BITS`` (about 1e-9) and limited to
``+-MAX_TERM``, so the sum of the four terms is exact in floating point, whatever the
order: ``reward == sum(info[k] for k in reward keys)`` holds bit for bit in any order.
"""

from __future__ import annotations

from dataclasses import dataclass

QUANTUM_BITS = 30
"""Terms are multiples of 2**-30 (9.3e-10)."""
MAX_TERM = 1.0e6
"""|term| limit; four terms of at most 1e6 on a 2**-30 grid need < 53 bits, so sums are
exact."""
_SCALE = float(2**QUANTUM_BITS)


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
    """Named reward terms; the step reward is their sum (``info['reward_*']``).

    ``dx`` (m) forward trunk displacement over the step of ``dt`` (s), ``energy`` (J)
    positive actuator work; each term is :func:`quantise`d.
    """
    return {
        "reward_forward": quantise(weights.forward * dx / dt),
        "reward_energy": quantise(-weights.energy * energy),
        "reward_violation": quantise(-weights.violation * float(new_violations)),
        "reward_fall": quantise(-weights.fall if fell else 0.0),
    }


def quantise(value: float) -> float:
    """``value`` limited to ``+-MAX_TERM`` and rounded to a multiple of 2**-QUANTUM_BITS
    (NaN becomes 0)."""
    if value != value:
        return 0.0
    if value > MAX_TERM:
        value = MAX_TERM
    elif value < -MAX_TERM:
        value = -MAX_TERM
    return round(value * _SCALE) / _SCALE


def total(terms: dict[str, float]) -> float:
    """Sum of the terms (exact in any order for :func:`reward_terms`; sorted key order)."""
    out = 0.0
    for key in sorted(terms):
        out += terms[key]
    return out


def has_fallen(height: float, tilt: float, min_height: float, max_tilt: float) -> bool:
    """Fall: trunk centre below ``min_height`` (m) or tilted more than ``max_tilt`` (rad)."""
    return height < min_height or tilt > max_tilt
