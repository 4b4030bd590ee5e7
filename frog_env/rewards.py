"""Reward terms and episode-end tests, pure functions of the measured quantities.

Every term is rounded to a multiple of ``2**-QUANTUM_BITS`` (about 1e-9) and limited to
``+-MAX_TERM``, so the sum of the five terms is exact in floating point, whatever the
order: ``reward == sum(info[k] for k in reward keys)`` holds bit for bit in any order.

Two shaping terms (issue 25) are off by default (weight 0): ``near_miss`` charges a clean
touchdown close to a true zone, ``foothold`` a touchdown away from its planned foothold. They
give a residual learner a signal before the failures it must avoid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from frog_env.checks import is_real

NEAR_MISS_MARGIN = 0.05
"""Default ``near_miss_margin`` (m): the planner's safety margin (``PlannerConfig.margin``),
the clearance it plans every foothold with."""

QUANTUM_BITS = 30
"""Terms are multiples of 2**-30 (9.3e-10)."""
MAX_TERM = 1.0e6
"""|term| limit; seven terms of at most 1e6 on a 2**-30 grid need < 53 bits (7e6 * 2**30 <
2**53), so sums are exact."""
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
    slip: float = 0.5
    """Per m/s of foot slide: metres a foot moved over the ground while in contact (charged
    when the contact ends), over the step's duration."""
    near_miss: float = 0.0
    """Per clean touchdown at the edge of a true zone, fading linearly to 0 at the near-miss
    margin (:func:`near_miss`). Off by default."""
    foothold: float = 0.0
    """Per metre between a touchdown and the foothold the controller planned for it (the
    residual ids). Off by default."""

    def __post_init__(self) -> None:
        for name in ("forward", "energy", "violation", "fall", "slip", "near_miss", "foothold"):
            value = getattr(self, name)
            if not is_real(value) or value != value or abs(value) == float("inf"):
                raise ValueError(f"reward weight {name}={value!r} must be a finite number")


def reward_and_terms(
    weights: RewardWeights,
    dx: float,
    dt: float,
    energy: float,
    new_violations: int,
    fell: bool,
    slide: float = 0.0,
    closeness: float = 0.0,
    foothold_error: float = 0.0,
) -> tuple[float, dict[str, float]]:
    """The step reward and its named terms (``info['reward_*']``), the reward their sum.

    ``dx`` (m) forward trunk displacement over the step of ``dt`` (s), ``energy`` (J)
    positive actuator work, ``slide`` (m) the foot slide of the contacts that ended in the
    step, ``closeness`` the sum of :func:`near_miss` over the step's touchdowns and
    ``foothold_error`` (m) the summed distance of its touchdowns to their planned footholds;
    each term is :func:`quantise`d.

    A zero violation count, no fall or no slide gives a 0.0 term without calling :func:`quantise`
    (which maps a finite weight times 0 to 0.0 too); the total adds the terms in
    :func:`total`'s (sorted key) order.
    """
    forward = quantise(weights.forward * dx / dt)
    energy_term = quantise(-weights.energy * energy)
    violation = quantise(-weights.violation * float(new_violations)) if new_violations else 0.0
    fall = quantise(-weights.fall) if fell else 0.0
    slip = quantise(-weights.slip * slide / dt) if slide else 0.0
    near = quantise(-weights.near_miss * closeness) if closeness else 0.0
    foothold = quantise(-weights.foothold * foothold_error) if foothold_error else 0.0
    terms = {
        "reward_forward": forward,
        "reward_energy": energy_term,
        "reward_violation": violation,
        "reward_fall": fall,
        "reward_slip": slip,
        "reward_near_miss": near,
        "reward_foothold": foothold,
    }
    # sorted(terms): energy, fall, foothold, forward, near_miss, slip, violation
    return 0.0 + energy_term + fall + foothold + forward + near + slip + violation, terms


def near_miss(
    x: float, y: float, rects: Sequence[tuple[float, float, float, float]], margin: float
) -> float:
    """How close a clean touchdown at (x, y) came to a zone: ``1 - d / margin`` for the
    nearest zone rectangle ``(x_min, x_max, y_min, y_max)`` at distance ``d < margin`` from
    the foot centre, else 0 (also 0 inside a zone: that is a violation, charged as one)."""
    best = 0.0
    for x_min, x_max, y_min, y_max in rects:
        dx = max(x_min - x, 0.0, x - x_max)
        dy = max(y_min - y, 0.0, y - y_max)
        if dx == 0.0 and dy == 0.0:
            return 0.0
        d = math.hypot(dx, dy)
        if d < margin:
            best = max(best, 1.0 - d / margin)
    return best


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
    """Sum of the terms (exact in any order for :func:`reward_and_terms`' terms; sorted key
    order)."""
    out = 0.0
    for key in sorted(terms):
        out += terms[key]
    return out


def has_fallen(height: float, tilt: float, min_height: float, max_tilt: float) -> bool:
    """Fall: trunk centre below ``min_height`` (m) or tilted more than ``max_tilt`` (rad)."""
    return height < min_height or tilt > max_tilt
