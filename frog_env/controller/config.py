"""Every parameter of the scripted baseline (:class:`ControllerConfig`).

The paper's constants live in the stage configs of the pure-numpy modules (``PlannerConfig``,
``AmplitudeConfig``, ``CPGConfig``, ...). The controller's extensions are grouped by concern
into small configs, each defined by the stage module (``frog_env/controller/``) that reads
it:

* ``gait_plan``: :class:`GaitPlanConfig`, ``period_planner`` (and the swing's trunk
  following);
* ``heading``: :class:`HeadingConfig`, ``heading``;
* ``trunk``: :class:`TrunkConfig`, ``trunk``;
* ``stance``: :class:`StanceConfig`, ``stance``;
* ``seek``: :class:`GroundSeekConfig`, ``stance`` (ground seeking);
* ``swing``: :class:`SwingConfig`, ``swing`` (and the stop gates of ``walk_gates``);
* ``actuation``: :class:`ActuationConfig`, ``actuation``.

``walk_gait``, ``cpg_substeps`` (the oscillator's, next to its ``trot`` and ``walk`` timing)
and ``mode`` stay on :class:`ControllerConfig`. Each extension is described in
docs/paper-mapping.md (section 5, "Extensions") with the measurements behind its value;
:meth:`ControllerConfig.paper` switches every one of them off.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from frog_env import constants as C
from frog_env.amplitude import AmplitudeConfig
from frog_env.checks import check_fields, integer
from frog_env.control import ControlConfig
from frog_env.cpg import CPGConfig
from frog_env.joint_targets import JointTargetConfig
from frog_env.planner import PlannerConfig
from frog_env.sequencer import SequencerConfig

from .actuation import ActuationConfig
from .heading import HeadingConfig
from .period_planner import GaitPlanConfig
from .stance import GroundSeekConfig, StanceConfig
from .swing import SwingConfig
from .trunk import TrunkConfig

PAPER_PLANNER = PlannerConfig(
    support_spread=None,
    edge_clearance=0.0,
    early_stop=False,
    split_long_posture=False,
    squeeze_margin=None,
)
"""Algorithm 1 as the paper writes it: every ``PlannerConfig`` extension off
(docs/paper-mapping.md, section 1, "Extensions")."""
PAPER_JOINTS = JointTargetConfig(stance_profile="cosine", level_hips=False, swing_reach=1.0)
"""The paper's joint targets: the hip follows x_i in stance and swing, no hip levelling
(docs/paper-mapping.md, section 3)."""


@dataclass(frozen=True)
class ControllerConfig:
    """Every parameter of the scripted baseline, with the paper's defaults where it has one,
    and the extensions on (:meth:`paper` switches them off)."""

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
    sequencer: SequencerConfig = field(default_factory=SequencerConfig)
    """Extension: gated walk lift-offs (one leg at a time in the paper's order, each once per
    period, after the trunk has come forward enough for its foothold); see
    ``frog_env.sequencer``. ``enabled=False``: the paper's free-running CPG walk."""
    gait_plan: GaitPlanConfig = field(default_factory=GaitPlanConfig)
    """Around Algorithm 1's plans: trot stagger, realised-foothold tolerance, trunk
    following, the shortened trot before a walk (``period_planner``)."""
    heading: HeadingConfig = field(default_factory=HeadingConfig)
    """The heading correction (``heading``)."""
    trunk: TrunkConfig = field(default_factory=TrunkConfig)
    """The commanded trunk speed of the velocity stance (``trunk``)."""
    stance: StanceConfig = field(default_factory=StanceConfig)
    """theta-_i: the planned or the anchored velocity stance and its extensions (``stance``)."""
    seek: GroundSeekConfig = field(default_factory=GroundSeekConfig)
    """Ground seeking of hanging stance feet (``stance``)."""
    swing: SwingConfig = field(default_factory=SwingConfig)
    """The swing retargeting and the stop swings (``swing``)."""
    actuation: ActuationConfig = field(default_factory=ActuationConfig)
    """The start ramp and the gated feed-forward look-ahead (``actuation``)."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.mode not in ("planner", "blind"):
            raise ValueError(f"ControllerConfig.mode={self.mode!r} must be 'planner' or 'blind'")
        if integer("ControllerConfig.cpg_substeps", self.cpg_substeps) < 1:
            raise ValueError(f"ControllerConfig.cpg_substeps={self.cpg_substeps!r} must be >= 1")

    @classmethod
    def paper(cls) -> ControllerConfig:
        """The paper's controller: every extension off, the paper's constants kept.

        Off against the default (each group's ``paper()``; docs/paper-mapping.md, section 5,
        "ControllerConfig.paper()"):

        * ``planner``: ``support_spread=None``, ``edge_clearance=0``, ``early_stop=False``,
          ``split_long_posture=False``, ``squeeze_margin=None`` (Algorithm 1 verbatim);
        * ``joints``: ``stance_profile="cosine"``, ``level_hips=False``, ``swing_reach=1``;
        * ``walk_gait="walk"`` (the diagonal sequence), ``sequencer.enabled=False`` (the
          free-running CPG walk);
        * ``gait_plan``: ``trot_stagger=False``, ``progress_tolerance=0``,
          ``follow_trunk=0``, ``pre_walk_step_scale=1``;
        * ``heading``: ``heading_gain=0``, ``trot_heading_gain=0``;
        * ``trunk``: ``max_trunk_accel=0``;
        * ``stance``: ``stance_mode="planned"`` (eq. 6 in every period),
          ``stop_anchor_lag=anchor_lag``, ``hold_landing=False``, ``hold_landing_trot=False``,
          ``stance_brake=0``, ``zone_clamp=0``;
        * ``seek``: ``ground_seek=False``;
        * ``swing``: ``foothold_feedback=False`` (eqs 7-8 open loop),
          ``stop_clear_of_zones=False``;
        * ``actuation``: ``start_ramp=0``, ``quiet_gated_lift_off=False``.

        Kept: the timing (the paper gives none), ``AmplitudeConfig`` (L is the stance-knee
        lever arm, an interpretation), ``control`` (PD + inverse dynamics is the paper's
        section II-C), and the readings of the paper's ambiguities (docs/paper-mapping.md).
        Parameters of extensions that are off keep their values (they are not read).
        """
        return cls(
            planner=PAPER_PLANNER,
            joints=PAPER_JOINTS,
            walk_gait="walk",
            sequencer=SequencerConfig(enabled=False),
            gait_plan=GaitPlanConfig.paper(),
            heading=HeadingConfig.paper(),
            trunk=TrunkConfig.paper(),
            stance=StanceConfig.paper(),
            seek=GroundSeekConfig.paper(),
            swing=SwingConfig.paper(),
            actuation=ActuationConfig.paper(),
        )


__all__ = [
    "PAPER_JOINTS",
    "PAPER_PLANNER",
    "ActuationConfig",
    "ControllerConfig",
    "GaitPlanConfig",
    "GroundSeekConfig",
    "HeadingConfig",
    "StanceConfig",
    "SwingConfig",
    "TrunkConfig",
]
