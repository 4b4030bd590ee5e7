"""Per control step: the trunk speed the stance legs sweep at (extension).

The paper's stance sweeps are planned once per period (eq. 6). In the velocity stance every
stance leg instead moves its foot back at one commanded trunk speed ``v_cmd``: the period's
``H / T`` plus a feedback on the trunk's lag behind a reference that advances by H per
period, replaced in a gated walk by the sequencer's speed, rate limited and braked when a
stance leg nears its amplitude bound (:class:`TrunkConfig`, ``ControllerConfig.trunk``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from frog_env.checks import check_fields, check_non_negative
from frog_env.scalar import clamp

if TYPE_CHECKING:
    from .config import ControllerConfig


@dataclass(frozen=True)
class TrunkConfig:
    """The commanded trunk speed of the velocity stance and the trunk velocity filter (read
    by :class:`TrunkCommand`; ``max_body_speed`` also caps the gated walk's speed in
    :class:`~frog_env.controller.walk_gates.WalkGates`)."""

    body_gain: float = 1.0
    """Feedback gain (1/s) of the trunk position on the commanded stance speed."""
    max_body_speed: float = 0.6
    """Limit (m/s) of the commanded stance speed."""
    max_body_error: float = 0.05
    """The trunk position error (m) is clipped to this before the feedback gain."""
    velocity_time_constant: float = 0.4
    """Filter time constant (s) of the trunk velocity used to predict the hip at touchdown."""
    max_trunk_accel: float = 0.6
    """Extension (m/s^2): rate limit of the commanded trunk speed in walk periods, so the
    stance legs brake the trunk from trot speed instead of stopping it dead (0: none)."""

    def __post_init__(self) -> None:
        check_fields(self)
        check_non_negative(
            self,
            (
                "body_gain",
                "max_body_speed",
                "max_body_error",
                "velocity_time_constant",
                "max_trunk_accel",
            ),
        )

    @classmethod
    def paper(cls) -> TrunkConfig:
        """No rate limit of the trunk speed (``max_trunk_accel = 0``)."""
        return cls(max_trunk_accel=0.0)


class TrunkCommand:
    """Filtered trunk velocity, the period's H, the trunk reference and the speed command."""

    def __init__(self, cfg: ControllerConfig, dt: float) -> None:
        self.cfg, self.dt = cfg.trunk, dt
        self.v = 0.0
        """Trunk x velocity (m/s), low-pass filtered (``velocity_time_constant``)."""
        self.H = 0.0
        """The committed period's hip displacement H (m)."""
        self.x_ref = 0.0
        """Trunk reference (m): centred over the feet at the period start, then H per period."""
        self.v_cmd = 0.0
        """Commanded trunk speed (m/s)."""
        self._v_prev = 0.0

    def sense(self, trunk_vx: float) -> None:
        """Filter the measured trunk velocity (m/s)."""
        alpha = min(1.0, self.dt / max(self.cfg.velocity_time_constant, 1e-9))
        self.v += alpha * (trunk_vx - self.v)

    def start_period(self, H: float, x_ref: float) -> None:
        """A committed period's H (m) and trunk reference (m)."""
        self.H, self.x_ref = H, x_ref

    def nominal(self, trunk_x: float, period: float, stopping: bool) -> float:
        """Advance the reference by H / T and command ``H / T + body_gain * lag`` (0 while
        stopping); returns :attr:`v_cmd`."""
        cfg = self.cfg
        if not stopping:
            self.x_ref += self.H / period * self.dt
        lag = clamp(self.x_ref - trunk_x, -cfg.max_body_error, cfg.max_body_error)
        v = self.H / period + cfg.body_gain * lag
        self.v_cmd = 0.0 if stopping else clamp(v, 0.0, cfg.max_body_speed)
        return self.v_cmd

    def limit(self, v_cmd: float, walk_period: bool, brake: float) -> None:
        """Set :attr:`v_cmd` to ``v_cmd`` rate limited in walk periods (``max_trunk_accel``)
        and scaled by ``brake`` in [0, 1] (the stance brake)."""
        cfg = self.cfg
        if cfg.max_trunk_accel > 0.0 and walk_period:
            dv = cfg.max_trunk_accel * self.dt
            v_cmd = clamp(v_cmd, self._v_prev - dv, self._v_prev + dv)
        if brake != 1.0:
            v_cmd *= brake
        self.v_cmd = v_cmd
        self._v_prev = v_cmd
