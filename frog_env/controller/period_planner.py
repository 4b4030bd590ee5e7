"""Once per gait period: Algorithm 1 on the realised footholds (the planner stage).

A period starts when RF, the first leg of the paper's sequence, lifts off. The planner then
reads k-1_L_i, where each foot really stands in its foot frame, and the perceived map, and
proposes the steps S_i, the hip displacement H and the gait (``frog_env.planner``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env.perception import ForbiddenMap
from frog_env.planner import Plan, blind_plan, plan_period, steps_free

from .config import ControllerConfig

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
TROT_FIRST = np.array([leg in ("RF", "LH") for leg in C.LEGS])
"""The trot pair that swings first (the paper's RF+LH)."""


class PeriodPlanner:
    """Foot frames, the pending proposal and the count of committed plans."""

    def __init__(self, cfg: ControllerConfig) -> None:
        self.cfg = cfg
        self.origins = np.asarray(C.HIP_X, dtype=np.float64).copy()
        """World x (m) of each foot frame's origin: the foot's position at the reset."""
        self.plan: Plan | None = None
        """The latest proposal (None before the first period)."""
        self.progress = np.zeros(C.N_LEGS)
        """k-1_L_i (m) the latest proposal was made from."""
        self.count = 0
        """Plans committed so far."""

    def reset(self, feet_x: FloatArray) -> None:
        """Start of an episode: foot frames at the feet's initial x (m)."""
        self.origins = feet_x.copy()

    def frame_shift(self) -> FloatArray:
        """Extension (trot stagger): shift (m) of each foot frame's origin given to the planner.

        In a trot with equal eq. 6-7 amplitudes the second pair (LF, RH) lands half a period,
        i.e. A/2 of trunk travel, after the first (RF, LH): its footholds are A/2 ahead. The
        planner's "level" (equal progress) is read in frames where the first pair's origin is
        A/2 behind, so level = the natural trot posture, and a posture-adjustment walk
        restores it before a trot. World footholds are unchanged by the shift.
        """
        if not self.cfg.trot_stagger:
            return np.zeros(C.N_LEGS)
        return np.where(TROT_FIRST, -0.5 * self.cfg.planner.step_length, 0.0)

    def realised_progress(
        self, feet_x: FloatArray, targets: FloatArray, in_swing: BoolArray
    ) -> FloatArray:
        """k-1_L_i: realised foothold of each foot on the ground (its planned one if within
        ``progress_tolerance``), else its planned one."""
        close = np.abs(feet_x - targets) <= self.cfg.progress_tolerance
        x = np.where(in_swing | close, targets, feet_x)
        return x - self.origins

    def propose(
        self, progress: FloatArray, fmap: ForbiddenMap, trunk_x: float, trunk_v: float
    ) -> Plan:
        """Algorithm 1 for the period that starts now, from ``progress`` (k-1_L_i), with the
        trunk at ``trunk_x`` (m) moving at ``trunk_v`` (m/s, filtered)."""
        cfg = self.cfg
        if cfg.mode == "blind":
            plan = blind_plan(progress, self.origins, cfg.planner)
        elif cfg.trot_stagger and self.count == 0:
            # Gait initiation: the first trot pair (RF, LH) steps A/2, the second A, which
            # sets up the stagger. Trot only if those footholds are free.
            plan = plan_period(progress, self.origins, fmap.tracks, cfg.planner)
            if plan.gait == "trot":
                steps0 = np.where(TROT_FIRST, 0.5, 1.0) * cfg.planner.step_length
                plan = dataclasses.replace(
                    plan, steps=steps0, hip_displacement=float(np.mean(steps0))
                )
        else:
            shift = self.frame_shift()
            floor = None
            if cfg.sequencer.enabled and cfg.follow_trunk > 0.0:
                x = trunk_x + max(trunk_v, 0.0) * cfg.follow_trunk
                floor = x - cfg.follow_back
            plan = plan_period(
                progress - shift, self.origins + shift, fmap.tracks, cfg.planner, floor
            )
            if plan.gait == "trot" and 0.0 < cfg.pre_walk_step_scale < 1.0:
                plan = self._slow_before_walk(plan, progress - shift, shift, fmap)
        self.plan = plan
        self.progress = progress
        return plan

    def _slow_before_walk(
        self, plan: Plan, progress: FloatArray, shift: FloatArray, fmap: ForbiddenMap
    ) -> Plan:
        """Extension: if the period after this trot would be a walk, trot this one with
        shorter steps (``pre_walk_step_scale``), when those footholds are free too.

        The walk's first swings cannot brake a trunk still moving at trot speed: with every
        foot behind its hip nothing pushes it back, and it runs ahead of the feet."""
        cfg = self.cfg
        origins = self.origins + shift
        after = plan_period(plan.progress, origins, fmap.tracks, cfg.planner)
        if after.gait == "trot":
            return plan
        steps = np.asarray(plan.steps) * cfg.pre_walk_step_scale
        if not steps_free(progress, origins, fmap.tracks, steps, cfg.planner):
            return plan
        steps.setflags(write=False)
        progress_new = progress + steps
        progress_new.setflags(write=False)
        return dataclasses.replace(
            plan,
            steps=steps,
            hip_displacement=float(np.mean(steps)),
            progress=progress_new,
            footholds=plan.footholds - np.asarray(plan.steps) + steps,
            reason=plan.reason + "; shortened: a walk follows",
        )
