"""The paper's controller as a scripted policy: planner -> amplitudes -> CPG -> joints -> torques.

:class:`ScriptedController` runs once per control step. Each gait period (it starts when RF,
the first leg of the paper's sequence, lifts off) it reads the *realised* footholds and the
perceived forbidden map and asks the planner (Algorithm 1) for the steps S_i, the hip
displacement H and the gait. Each leg then turns its step into amplitudes at its own phase
events:

* at touchdown (stance start) the backward amplitude theta-_i from eq. 6 (the stance sweep);
* at lift-off (swing start), and again at every control step of the swing, the forward
  amplitude theta+_i (eq. 7) or the short-step saturation u_i (eq. 8), so that the foot lands
  on the planned world foothold given where the hip really is and how fast the trunk really
  moves (closing the loop on reality rather than on the plan).

One module per stage, each owning the state it writes:

========================  ===============================================================
``sensors``               the per-step measurements, read from ``MjData`` once
``map_view``              the perceived map's per-track queries, built once per map
``period_planner``        Algorithm 1 on the realised footholds, once per period
``amplitudes``            the period's planned amplitudes (eqs 6-7)
``heading``               the heading correction (extension)
``trunk``                 the commanded trunk speed of the velocity stance (extension)
``oscillator``            the CPG (eqs 1-4) and the controller's phase interventions
``walk_gates``            which lift-offs may happen in a walk or a stop (extension)
``stance``                theta-_i and the velocity stance's leg angles (eq. 6)
``swing``                 landing points and theta+_i, u_i (eqs 7-8)
``actuation``             joint targets (eq. 5) and PD + inverse-dynamics commands
``scripted``              the driver, :class:`ScriptedController`
========================  ===============================================================

The extensions are documented in docs/paper-mapping.md; their switches are grouped by the
stage that reads them (:mod:`.config`), and ``ControllerConfig.paper()`` turns them all off.
A residual can be added to the planner's S_i before amplitude adjustment
(:meth:`ScriptedController.commit`): the hook of ``FrogCrossFoothold-v0``;
``FrogCrossAmplitude-v0`` adds one to the amplitudes (``amplitude_residual``).
"""

from __future__ import annotations

from .config import (
    ActuationConfig,
    ControllerConfig,
    GaitPlanConfig,
    GroundSeekConfig,
    HeadingConfig,
    StanceConfig,
    SwingConfig,
    TrunkConfig,
)
from .logs import FootholdLog, PeriodLog
from .scripted import HOLD_PHASE_MARGIN, ScriptedController

__all__ = [
    "HOLD_PHASE_MARGIN",
    "ActuationConfig",
    "ControllerConfig",
    "FootholdLog",
    "GaitPlanConfig",
    "GroundSeekConfig",
    "HeadingConfig",
    "PeriodLog",
    "ScriptedController",
    "StanceConfig",
    "SwingConfig",
    "TrunkConfig",
]
