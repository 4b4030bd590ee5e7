"""Walk sequencing: when a leg may lift off in a walk period, and where the trunk must be.

Extension of the paper (documented in docs/paper-mapping.md). The paper's walk is the CPG's
four-beat rhythm RF -> LH -> RH -> LF with fixed timing. In physics that timing is not enough
to cross obstacles:

* after a trot -> walk switch the coupling of eqs 1-2 needs several cycles to move the
  oscillators to the walk offsets, so swings overlap and a leg may swing twice in one
  planned period;
* a stride (up to A_max = 0.45 m) lands ``S_i - (hip travel)`` ahead of where the foot lifted
  off relative to its hip. With the trunk moving only ``H`` per period the landing point is
  often beyond the hip-amplitude reach ``L sin(theta_max)`` (0.26 m), and the foot lands short,
  inside the forbidden area it was meant to stride over.

The sequencer therefore *gates* each lift-off of a walk period. A leg lifts off only

1. in its turn: every leg once per period, one swing at a time, with the other three feet
   down (a statically supported walk). The order is chosen per period
   (:func:`choose_order`): a long stride goes after the legs that must come forward first,
   and among equally good orders the lateral sequence RF -> LH -> LF -> RH ("crawl") is
   preferred, because the paper's diagonal sequence needs the centre of mass to move back
   between RH and LF (:func:`backward_shift`);
2. once the trunk is where that swing needs it (:func:`trunk_target`): far enough forward
   that the planned foothold lies within ``landing_reach`` ahead of the hip at touchdown,
   with the centre of mass on the safe side of the support triangle's diagonal edge, and
   never so far that a bearing foot ends up more than ``back_reach`` behind its hip. While a
   leg waits, the commanded trunk speed closes the gap (:func:`walk_trunk_speed`).

The CPG still shapes every swing and stance; a gated leg is only held at the end of its
stance. Everything here is pure numpy; the controller applies the gates to the CPG.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from frog_env.checks import check_fields
from frog_env.constants import HIP_X, LEG_INDEX, LEGS, N_LEGS, PAPER_SEQUENCE
from frog_env.scalar import clamp

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

WALK_ORDER: tuple[int, ...] = tuple(LEG_INDEX[leg] for leg in PAPER_SEQUENCE)
"""Leg indices (``LEGS`` order) in the paper's walk sequence RF -> LH -> RH -> LF."""
OTHER_DIAGONAL: tuple[tuple[int, int], ...] = tuple(
    (LEG_INDEX["RF"], LEG_INDEX["LH"])
    if leg in ("LF", "RH")
    else (LEG_INDEX["LF"], LEG_INDEX["RH"])
    for leg in LEGS
)
"""For each leg, the diagonal pair it does not belong to (its support edge when it swings)."""


@dataclass(frozen=True)
class SequencerConfig:
    """Parameters of the walk sequencing (lengths in m, times in s)."""

    enabled: bool = True
    """Gate walk lift-offs; False gives the paper's free-running CPG walk."""
    landing_reach: float = 0.22
    """Largest distance (m) ahead of its hip at which a gated swing should land. The
    hip-amplitude bound allows ``L sin(theta_max)`` = 0.26 m; the swing tracks a large
    amplitude with a lag, so aim well inside it."""
    gate_tolerance: float = 0.02
    """A leg may lift off when the predicted trunk position is within this (m) of the one it
    needs; the swing retargeting absorbs the rest."""
    trunk_gain: float = 2.0
    """Gain (1/s) from the trunk's shortfall to the commanded stance speed."""
    max_trunk_speed: float = 0.4
    """Largest commanded trunk speed (m/s) while catching up with a waiting leg."""
    stability_margin: float = 0.03
    """Distance (m) the centre of mass must be inside the support triangle's diagonal edge
    before a hind leg lifts off, and the trunk speed cap that keeps it there during a fore
    swing (:func:`trunk_target`)."""
    back_reach: float = 0.23
    """How far (m) a bearing foot may end up behind its hip when the trunk moves forward for
    a swing: the hip-amplitude reach ``L sin(theta_max)`` (0.26 m) less a margin."""
    hurry: float = 2.0
    """Extra stance phase speed, as a multiple of omega_stance, of the leg whose turn it is
    once its gates are open (the controller's ``_hurry``); 0: it waits for its phase."""
    max_hold: float = 2.0
    """Longest wait (s) of one lift-off for the trunk; then the leg swings anyway (the
    planner's walk may ask for a stride the stance legs cannot make room for)."""

    def __post_init__(self) -> None:
        check_fields(self)
        for name in (
            "landing_reach",
            "gate_tolerance",
            "trunk_gain",
            "max_trunk_speed",
            "stability_margin",
            "back_reach",
            "hurry",
            "max_hold",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"SequencerConfig.{name}={value!r} must be finite and >= 0")


def walk_order(offsets: tuple[float, ...]) -> tuple[int, ...]:
    """Leg indices in lift-off order of a four-beat gait's offsets (cycles), RF first."""
    o = np.mod(np.asarray(offsets, dtype=np.float64) - offsets[LEG_INDEX["RF"]], 1.0)
    return tuple(int(i) for i in np.argsort(o, kind="stable"))


def next_in_turn(swung: BoolArray, order: tuple[int, ...] = WALK_ORDER) -> int | None:
    """The first leg of ``order`` that has not swung in this period, or None."""
    for i in order:
        if not swung[i]:
            return i
    return None


def support_ready(leg: int, in_swing: BoolArray, down: BoolArray) -> bool:
    """True if every other leg is in stance (CPG) and its foot is on the ground."""
    others = np.arange(N_LEGS) != leg
    return bool(np.all(~in_swing[others]) and np.all(down[others]))


def support_line(leg: int, feet_x: FloatArray) -> float:
    """x (m) where the support triangle's diagonal edge crosses the centre line while
    ``leg`` swings.

    With ``leg`` lifted the three other feet carry the robot. Feet stand on two tracks
    symmetric about y = 0, so the edge between the two feet of the *other* diagonal pair
    crosses the centre line at the mean of their x. The centre of mass must stay on the side
    of ``leg``'s diagonal partner: ahead of this x for a hind leg, behind it for a fore leg.
    """
    a, b = OTHER_DIAGONAL[leg]
    return 0.5 * (float(feet_x[a]) + float(feet_x[b]))


def is_hind(leg: int) -> bool:
    return HIP_X[leg] < 0.0


def trunk_needed(footholds: FloatArray, cfg: SequencerConfig) -> FloatArray:
    """Trunk x (m) at which each planned foothold is ``landing_reach`` ahead of its hip."""
    return np.asarray(footholds, dtype=np.float64) - np.asarray(HIP_X) - cfg.landing_reach


def trunk_speed(trunk_x: float, needed: float, cfg: SequencerConfig) -> float:
    """Commanded trunk speed (m/s) that closes the shortfall ``needed - trunk_x``."""
    return clamp(cfg.trunk_gain * (needed - trunk_x), 0.0, cfg.max_trunk_speed)


def trunk_band_high(feet_x: FloatArray, bearing: BoolArray, cfg: SequencerConfig) -> float:
    """Furthest trunk x (m) at which no foot in ``bearing`` is more than ``back_reach``
    behind its hip (inf if none bears)."""
    if not bearing.any():
        return math.inf
    p = np.asarray(feet_x, dtype=np.float64) - np.asarray(HIP_X)
    return float(np.min(p[bearing])) + cfg.back_reach


def trunk_target(
    leg: int,
    trunk_x: float,
    com_offset: float,
    feet_x: FloatArray,
    needed: FloatArray,
    bearing: BoolArray,
    cfg: SequencerConfig,
) -> tuple[float, float]:
    """Where the trunk (its x, m) should be for a swing of ``leg``: (target, cap).

    * Reach: at least ``needed[leg]`` (:func:`trunk_needed`).
    * Stability: for a hind leg also ``stability_margin`` with the centre of mass ahead of
      the support edge (:func:`support_line`); for a fore leg the cap keeps it that far
      behind, unless the reach needs more (landing outside the forbidden area comes first).
    * Feasibility: never beyond :func:`trunk_band_high` of the feet that bear (the trunk
      would overstretch a stance leg); a requirement beyond it is cut to it, and the swing
      then goes from there.

    ``com_offset`` is centre-of-mass x minus trunk x (m).
    """
    line = support_line(leg, feet_x) - com_offset
    target = float(needed[leg])
    cap = math.inf
    if is_hind(leg):
        target = max(target, line + cfg.stability_margin)
    else:
        cap = max(line - cfg.stability_margin, target)
    high = trunk_band_high(feet_x, bearing, cfg)
    return min(target, high), min(cap, high)


def walk_trunk_speed(
    v_nominal: float, trunk_x: float, target: float, cap: float, cfg: SequencerConfig
) -> float:
    """Commanded trunk speed (m/s): up to ``target`` at the catch-up gain, at least the
    nominal speed, and slowing to a halt at ``cap``."""
    v = max(v_nominal, trunk_speed(trunk_x, target, cfg))
    return min(v, trunk_speed(trunk_x, cap, cfg))


def diagonal(leg: int) -> int:
    """0 for the diagonal pair (RF, LH), 1 for (LF, RH)."""
    return 0 if LEGS[leg] in ("RF", "LH") else 1


def backward_shift(a: int, b: int) -> bool:
    """True if a swing of ``b`` right after ``a`` needs the centre of mass to move back: a hind
    leg followed by the fore leg of its own diagonal (same support edge, opposite sides)."""
    return is_hind(a) and not is_hind(b) and diagonal(a) == diagonal(b)


def spread_excess(
    order: tuple[int, ...], p_old: FloatArray, p_new: FloatArray, cfg: SequencerConfig
) -> float:
    """Sum over the swings of ``order`` of how far (m) the new foothold lies beyond what the
    trunk can reach while the other feet bear: ``p_new[i] - min_j p[j]`` above
    ``landing_reach + back_reach``. ``p`` are footholds minus hip offsets (the trunk x that
    puts each foot under its hip), updated as the legs land."""
    limit = cfg.landing_reach + cfg.back_reach
    p = np.array(p_old, dtype=np.float64)
    excess = 0.0
    for i in order:
        others = np.arange(N_LEGS) != i
        excess += max(0.0, float(p_new[i] - np.min(p[others])) - limit)
        p[i] = p_new[i]
    return excess


def choose_order(
    feet_x: FloatArray,
    footholds: FloatArray,
    preferred: tuple[int, ...],
    previous: int | None,
    cfg: SequencerConfig,
) -> tuple[int, ...]:
    """Lift-off order of a walk period: every permutation of the four legs, ranked by

    1. :func:`spread_excess` (a long stride goes after the legs that must come forward for
       the trunk to reach it; rounded to 1 cm),
    2. the number of :func:`backward_shift` transitions, including the one from
       ``previous``, the last leg of the period before (static stability),
    3. closeness to ``preferred`` (the CPG gait's order).
    """
    hips = np.asarray(HIP_X)
    p_old = np.asarray(feet_x, dtype=np.float64) - hips
    p_new = np.asarray(footholds, dtype=np.float64) - hips
    best: tuple[tuple[float, int, int], tuple[int, ...]] | None = None
    for order in itertools.permutations(range(N_LEGS)):
        excess = round(spread_excess(order, p_old, p_new, cfg), 2)
        chain = ((previous,) if previous is not None else ()) + order
        shifts = sum(backward_shift(a, b) for a, b in itertools.pairwise(chain))
        distance = sum(abs(order.index(i) - preferred.index(i)) for i in range(N_LEGS))
        key = (excess, shifts, distance)
        if best is None or key < best[0]:
            best = (key, order)
    assert best is not None
    return best[1]
