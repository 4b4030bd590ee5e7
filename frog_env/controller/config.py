"""Every parameter of the scripted baseline (:class:`ControllerConfig`).

The paper's constants live in the stage configs (``PlannerConfig``, ``AmplitudeConfig``,
``CPGConfig``, ...); the flat fields here switch and tune the extensions, each described in
docs/paper-mapping.md (section 5, "Extensions") with the measurements behind its value.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from frog_env import constants as C
from frog_env.amplitude import AmplitudeConfig
from frog_env.checks import check_fields
from frog_env.control import ControlConfig
from frog_env.cpg import CPGConfig
from frog_env.joint_targets import JointTargetConfig
from frog_env.planner import PlannerConfig
from frog_env.sequencer import SequencerConfig

NON_NEGATIVE = (
    "start_ramp",
    "heading_gain",
    "lateral_gain",
    "max_heading_step",
    "trot_heading_gain",
    "trot_max_heading_step",
    "velocity_time_constant",
    "zone_clamp",
    "anchor_lag",
    "stop_anchor_lag",
    "hold_landing_reach",
)
"""Fields that must be finite and >= 0."""


@dataclass(frozen=True)
class ControllerConfig:
    """Every parameter of the scripted baseline, with the paper's defaults where it has one."""

    planner: PlannerConfig = field(default_factory=PlannerConfig)
    amplitude: AmplitudeConfig = field(
        default_factory=lambda: AmplitudeConfig(leg_length=C.LEG_LENGTH_EFFECTIVE)
    )
    joints: JointTargetConfig = field(default_factory=JointTargetConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    trot: CPGConfig = field(default_factory=lambda: CPGConfig.from_timing(0.8, 0.75))
    walk: CPGConfig = field(default_factory=lambda: CPGConfig.from_timing(1.0, 0.8))
    walk_gait: Literal["walk", "crawl"] = "crawl"
    """CPG offsets of the planner's walk periods: "walk", the paper's diagonal sequence
    RF -> LH -> RH -> LF, or "crawl" (default, extension), the lateral sequence
    RF -> LH -> LF -> RH, in which the trunk can keep the centre of mass inside the support
    triangle while only moving forward (``frog_env.sequencer``)."""
    mode: Literal["planner", "blind"] = "planner"
    """"blind": CPG trot with S_i = A everywhere (no planner), a leaderboard entry."""
    cpg_substeps: int = 4
    """RK4 substeps of the CPG (eqs 1-4) per control step."""
    start_ramp: float = 0.15
    """Seconds over which the knee lift fades in at the start (s)."""
    heading_gain: float = 1.0
    """Fraction of the yaw error corrected per period by the side-to-side step difference."""
    lateral_gain: float = 2.0
    """Desired yaw (rad) per metre of lateral drift, steering back to the centre line."""
    max_heading_step: float = 0.04
    """Largest heading correction added to or removed from a step (m)."""
    trot_heading_gain: float = 3.0
    """``heading_gain`` in trot periods (extension): a trot stands on a diagonal pair whose
    feet must slip sideways for the trunk to yaw, and the walk's gain stays below what breaks
    them loose (docs/paper-mapping.md, section 5, `heading_gain`)."""
    trot_max_heading_step: float = 0.08
    """``max_heading_step`` in trot periods (m)."""
    foothold_feedback: bool = True
    """Retarget theta+ during each swing from the measured hip and trunk velocity (else the
    planned eq. 7 amplitude is used open loop, as in the paper)."""
    max_foothold_correction: float = 0.05
    """Largest change (m) of a landing point, relative to the hip, made by the retargeting:
    the foot stays near where eq. 7 puts it, so it keeps catching the trunk."""
    max_foothold_correction_walk: float = 0.3
    """The same bound in walk periods: three feet carry the trunk, so the swing foot may go
    wherever the planner wants it (landing precisely at obstacle edges)."""
    stance_mode: Literal["planned", "walk_velocity"] = "walk_velocity"
    """How theta-_i is chosen at touchdown. "planned": the period's eq. 6 value from the
    planned previous amplitudes (the paper). "walk_velocity" (default, extension): in walk
    periods the anchored velocity stance (:mod:`frog_env.controller.stance`), in trot periods
    "planned"."""
    body_gain: float = 1.0
    """Feedback gain (1/s) of the trunk position on the commanded stance speed."""
    max_body_speed: float = 0.6
    """Limit (m/s) of the commanded stance speed."""
    max_body_error: float = 0.05
    """The trunk position error (m) is clipped to this before the feedback gain."""
    velocity_time_constant: float = 0.4
    """Filter time constant (s) of the trunk velocity used to predict the hip at touchdown."""
    trot_stagger: bool = True
    """Extension: plan in foot frames where the natural trot stagger (second pair A/2 ahead)
    counts as level, start the trot with a half step of the first pair, and start eq. 6 from
    the symmetric steady-trot split (:class:`frog_env.controller.period_planner.PeriodPlanner`)."""
    progress_tolerance: float = 0.12
    """Extension: a foot on the ground whose realised foothold is within this distance (m) of
    the one planned for it counts as standing on the planned one in k-1_L_i, so placement
    errors below the planner's margin neither accumulate nor trigger posture walks."""
    sequencer: SequencerConfig = field(default_factory=SequencerConfig)
    """Extension: gated walk lift-offs (one leg at a time in the paper's order, each once per
    period, after the trunk has come forward enough for its foothold); see
    ``frog_env.sequencer``."""
    hold_landing: bool = True
    """Extension (velocity stance): a foot whose swing has ended before it touched the
    ground keeps its world x (and seeks the ground) instead of its leg angle, with which it
    moves forward with the trunk and comes down ahead of its foothold."""
    hold_landing_trot: bool = True
    """Extension: in a trot period, a foot whose swing ends before it touches the ground,
    with a forbidden interval (inflated by the planner's margin) within
    ``hold_landing_reach`` ahead of it, takes the velocity stance for the rest of that
    stance, so ``hold_landing`` keeps it at its world x until it lands; False: the planned
    stance from touchdown on (measured: docs/paper-mapping.md, section 5)."""
    hold_landing_reach: float = 0.2
    """How far ahead of the foot (m) a zone makes ``hold_landing_trot`` act (unbounded, it
    changed the flat-ground trot: docs/paper-mapping.md)."""
    anchor_lead: float = 0.03
    """Largest distance (m) the anchored sweep's trunk reference may run ahead of the
    measured trunk: the push the stance legs give it."""
    anchor_lag: float = 0.06
    """Largest distance (m) the reference may lag behind the measured trunk: a trunk that runs
    ahead of it is braked by the stance legs, but not pulled back further than this."""
    stop_anchor_lag: float = 0.12
    """Extension: ``anchor_lag`` (m) while stopping, so the stance legs brake a trunk still
    moving at the stop instead of letting it drag their reference along
    (docs/paper-mapping.md, section 5, "Stop.")."""
    ground_seek: bool = True
    """Extension: lengthen a stance leg whose foot hangs in the air
    (:meth:`frog_env.controller.stance.StanceSweep.seek_ground`)."""
    seek_rate: float = 0.15
    """Lengthening speed (m/s) of a hanging stance leg."""
    seek_relax_rate: float = 0.05
    """Speed (m/s) at which the lengthening relaxes once the foot is loaded or swings."""
    max_extension: float = 0.04
    """Largest lengthening (m)."""
    follow_trunk: float = 0.5
    """Extension (s): in a walk the unblocked feet step at least to where the trunk will be
    after this long at its measured speed, less ``follow_back`` (``planner.support_steps``'
    ``trunk_floor``): a foot that steps only its lag N_i (often 0) right after a trot is
    left far behind the moving trunk. 0 disables it."""
    follow_back: float = 0.10
    """How far (m) behind its hip an unblocked foot may land in a walk (``follow_trunk``)."""
    pre_walk_step_scale: float = 0.75
    """Extension: a trot period followed by a walk uses this fraction of its steps, to slow
    the trunk down before the walk; 1 disables it."""
    max_trunk_accel: float = 0.6
    """Extension (m/s^2): rate limit of the commanded trunk speed in walk periods, so the
    stance legs brake the trunk from trot speed instead of stopping it dead (0: none)."""
    stance_brake: float = 0.06
    """Extension (rad): in the velocity stance the commanded trunk speed fades to 0 as the
    most swept-back stance leg comes within this angle of the amplitude bound. The clipped
    leg otherwise stays put while the trunk keeps moving over it, the feet end up far behind
    the hips and the robot tips. 0 disables it."""
    zone_clamp: float = 0.02
    """Extension (m): an anchored stance foot is never commanded into a forbidden interval
    inflated by this; less than the planner's margin, so a foot at an inflated edge is
    untouched. 0 disables it."""
    quiet_gated_lift_off: bool = True
    """Extension: while lift-offs are gated (a walk period or a stop), a stance leg whose
    one-step look-ahead crosses into its swing is fed forward like a leg already held at
    lift-off: the gate decides only in the next step, and the look-ahead's velocity and
    acceleration kicked a foot the gate then kept on the ground. Trot periods are unchanged.
    False: the look-ahead as in the paper's control (measured: docs/paper-mapping.md,
    section 5, "Walk sequencing")."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.mode not in ("planner", "blind"):
            raise ValueError(f"ControllerConfig.mode={self.mode!r} must be 'planner' or 'blind'")
        for name in NON_NEGATIVE:
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"ControllerConfig.{name}={value!r} must be finite and >= 0")

    def velocity_stance(self, walk_period: bool) -> bool:
        """Whether the stance legs follow the commanded trunk speed in a walk (True) or trot
        (False) period (``stance_mode``)."""
        return self.stance_mode == "walk_velocity" and walk_period
