"""Once per gait period: Algorithm 1 on the realised footholds (the planner stage).

A period starts when RF, the first leg of the paper's sequence, lifts off. The planner then
reads k-1_L_i, where each foot really stands in its foot frame, and the perceived map, and
proposes the steps S_i, the hip displacement H and the gait (``frog_env.planner``). The
controller's extensions of that planning: :class:`GaitPlanConfig`
(``ControllerConfig.gait_plan``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env.checks import check_fields, check_non_negative
from frog_env.perception import ForbiddenMap
from frog_env.planner import Plan, blind_plan, plan_period, steps_free

if TYPE_CHECKING:
    from .config import ControllerConfig

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
TROT_FIRST = np.array([leg in ("RF", "LH") for leg in C.LEGS])
"""The trot pair that swings first (the paper's RF+LH)."""


@dataclass(frozen=True)
class GaitPlanConfig:
    """What the controller adds to Algorithm 1 around each period's plan (read by
    :class:`PeriodPlanner`; ``trot_stagger`` also by the driver's gait initiation,
    ``follow_trunk`` and ``follow_back`` also by
    :meth:`~frog_env.controller.swing.SwingRetarget.follow_trunk`)."""

    trot_stagger: bool = True
    """Extension: plan in foot frames where the natural trot stagger (second pair A/2 ahead)
    counts as level, start the trot with a half step of the first pair, and start eq. 6 from
    the symmetric steady-trot split (:class:`frog_env.controller.period_planner.PeriodPlanner`)."""
    progress_tolerance: float = 0.12
    """Extension: a foot on the ground whose realised foothold is within this distance (m) of
    the one planned for it counts as standing on the planned one in k-1_L_i, so placement
    errors below the planner's margin neither accumulate nor trigger posture walks. 0: every
    foot on the ground where it really stands."""
    follow_trunk: float = 0.5
    """Extension (s): in a walk the unblocked feet step at least to where the trunk will be
    after this long at its measured speed, less ``follow_back`` (``planner.support_steps``'
    ``trunk_floor``): a foot that steps only its lag N_i (often 0) right after a trot is
    left far behind the moving trunk. 0 disables it."""
    follow_back: float = 0.10
    """How far (m) behind its hip an unblocked foot may land in a walk (``follow_trunk``)."""
    pre_walk_step_scale: float = 0.75
    """Extension: a trot period followed by a walk uses this fraction (in (0, 1]) of its
    steps, to slow the trunk down before the walk; 1 disables it."""

    def __post_init__(self) -> None:
        check_fields(self)
        check_non_negative(self, ("progress_tolerance", "follow_trunk", "follow_back"))
        if not 0.0 < self.pre_walk_step_scale <= 1.0:
            raise ValueError(
                f"GaitPlanConfig.pre_walk_step_scale={self.pre_walk_step_scale!r} must be in (0, 1]"
            )

    @classmethod
    def paper(cls) -> GaitPlanConfig:
        """Algorithm 1's periods as they come: no trot stagger, no tolerance on the realised
        footholds, no trunk following, no shortened trot before a walk."""
        return cls(
            trot_stagger=False, progress_tolerance=0.0, follow_trunk=0.0, pre_walk_step_scale=1.0
        )


class PeriodPlanner:
    """Foot frames, the pending proposal and the count of committed plans."""

    def __init__(self, cfg: ControllerConfig) -> None:
        self.cfg = cfg
        self.plan_cfg = cfg.gait_plan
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
        if not self.plan_cfg.trot_stagger:
            return np.zeros(C.N_LEGS)
        return np.where(TROT_FIRST, -0.5 * self.cfg.planner.step_length, 0.0)

    def realised_progress(
        self, feet_x: FloatArray, targets: FloatArray, in_swing: BoolArray
    ) -> FloatArray:
        """k-1_L_i: realised foothold of each foot on the ground (its planned one if within
        ``progress_tolerance``), else its planned one."""
        close = np.abs(feet_x - targets) <= self.plan_cfg.progress_tolerance
        x = np.where(in_swing | close, targets, feet_x)
        return x - self.origins

    def propose(
        self, progress: FloatArray, fmap: ForbiddenMap, trunk_x: float, trunk_v: float
    ) -> Plan:
        """Algorithm 1 for the period that starts now, from ``progress`` (k-1_L_i), with the
        trunk at ``trunk_x`` (m) moving at ``trunk_v`` (m/s, filtered)."""
        cfg, ext = self.cfg, self.plan_cfg
        if cfg.mode == "blind":
            plan = blind_plan(progress, self.origins, cfg.planner)
        elif ext.trot_stagger and self.count == 0:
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
            if cfg.sequencer.enabled and ext.follow_trunk > 0.0:
                x = trunk_x + max(trunk_v, 0.0) * ext.follow_trunk
                floor = x - ext.follow_back
            plan = plan_period(
                progress - shift, self.origins + shift, fmap.tracks, cfg.planner, floor
            )
            if plan.gait == "trot" and ext.pre_walk_step_scale < 1.0:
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
        steps = np.asarray(plan.steps) * self.plan_cfg.pre_walk_step_scale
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
