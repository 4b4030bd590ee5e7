"""The perceived forbidden map as the controller queries it, built once per map.

The planner (Algorithm 1) avoids each track's forbidden intervals inflated by its margin
(``planner.planning_intervals``); the controller's swing and stance rules ask the same
intervals where a foot may land or be commanded. A :class:`MapView` computes them for one
:class:`~frog_env.perception.ForbiddenMap` the first time they are asked and keeps them for
as long as that map is the perceived one (a new map comes once per gait period).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import intervals
from frog_env.perception import ForbiddenMap
from frog_env.planner import PlannerConfig, planning_intervals

FloatArray = NDArray[np.float64]


class MapView:
    """Per-track queries of one forbidden map, in world x (m); ``leg`` picks its track."""

    def __init__(self, fmap: ForbiddenMap, planner: PlannerConfig, zone_clamp: float) -> None:
        self.map = fmap
        self.planner = planner
        self.zone_clamp = zone_clamp

    @cached_property
    def planning(self) -> tuple[FloatArray, ...]:
        """Each track as the planner avoids it (``planner.planning_intervals``: inflated by
        its margin, squeezed where that alone would stop it)."""
        return tuple(planning_intervals(t, self.planner) for t in self.map.tracks)

    @cached_property
    def clamped(self) -> tuple[FloatArray, ...]:
        """Each track inflated by ``zone_clamp`` (where an anchored stance foot is never
        commanded)."""
        return tuple(intervals.inflate(t, self.zone_clamp) for t in self.map.tracks)

    def meets(self, leg: int, lo: float, hi: float) -> bool:
        """Whether a planning interval of ``leg``'s track overlaps the open stretch (lo, hi)."""
        track = self.planning[C.LEG_TRACK[leg]]
        return bool(np.any((track[:, 0] < hi) & (track[:, 1] > lo)))

    def near_edge(self, leg: int, x: float) -> float | None:
        """Near (rear) edge of the planning interval of ``leg``'s track that holds ``x``;
        None if ``x`` is free."""
        track = self.planning[C.LEG_TRACK[leg]]
        k = intervals.covering(track, x)
        return None if k < 0 else float(track[k, 0])

    def stop_target(self, leg: int, hip_td: float) -> float:
        """Where a stop sets ``leg``'s foot down: under its hip at touchdown ``hip_td``, or
        ``planner.edge_clearance`` behind the planning interval that point lies in."""
        edge = self.near_edge(leg, hip_td)
        return hip_td if edge is None else edge - self.planner.edge_clearance

    def crosses_back(self, leg: int, target: float, foot: float) -> bool:
        """Whether moving ``leg``'s foot back from ``foot`` to ``target`` passes over a
        planning interval of its track."""
        return target < foot and self.meets(leg, target, foot)

    @cached_property
    def clamped_legs(self) -> FloatArray:
        """:attr:`clamped` as each leg sees it: ``(4, K, 2)``, the intervals of the leg's
        track padded with NaN to the longer track's K (NaN holds no point)."""
        k = max(len(t) for t in self.clamped)
        out = np.full((C.N_LEGS, k, 2), np.nan)
        for leg, track in enumerate(C.LEG_TRACK):
            t = self.clamped[track]
            out[leg, : len(t)] = t
        return out

    def keep_out(self, anchor: FloatArray, command: FloatArray) -> FloatArray:
        """Per leg, the edge of the ``zone_clamp`` interval holding ``command`` (m, (4,))
        on ``anchor``'s side, NaN if ``command`` is free or ``anchor`` lies inside that
        interval (:func:`keep_out_edges`)."""
        return keep_out_edges(self.clamped_legs, anchor, command)


def keep_out_edges(zones: FloatArray, anchor: FloatArray, command: FloatArray) -> FloatArray:
    """The zone clamp's edges (m, NaN: none) of ``command`` points ``(..., 4)`` against
    ``zones`` ``(..., 4, K, 2)`` (each leg's intervals, NaN-padded, disjoint): the interval
    whose open interior holds the command (edges are free, as in
    :func:`frog_env.intervals.covering`), its near edge if ``anchor`` is at or behind it,
    its far edge if ``anchor`` is at or beyond it."""
    if zones.shape[-2] == 0:
        return np.full(np.shape(command), np.nan)
    lo, hi = zones[..., 0], zones[..., 1]
    point = command[..., None]
    inside = (lo < point) & (point < hi)
    # at most one interval per leg holds the point: its edges, -inf where none does
    lo_k = np.where(inside, lo, -np.inf).max(axis=-1)
    hi_k = np.where(inside, hi, -np.inf).max(axis=-1)
    edge = np.where(anchor <= lo_k, lo_k, np.where(anchor >= hi_k, hi_k, np.nan))
    return np.where(hi_k > -np.inf, edge, np.nan)
