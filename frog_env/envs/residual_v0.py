"""Residual ids on the scripted baseline: ``FrogCrossFoothold-v0``, ``FrogCrossAmplitude-v0``.

Both run the paper's controller (:class:`frog_env.controller.ScriptedController`) inside the
env; the agent only adds a residual. A zero action reproduces the scripted baseline exactly
(same trajectory, same metrics, bit for bit; ``tests/test_residual.py``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env import intervals, robot
from frog_env.checks import flag, non_negative
from frog_env.controller import ControllerConfig, ScriptedController
from frog_env.envs.base import FrogBaseEnv
from frog_env.envs.frog_cross_v0 import check_action
from frog_env.feedback import FEEDBACK_PARTS, FEEDBACK_SIZE, Feedback, pitch_of
from frog_env.lockstep import Steps, run_alone

STILL_SPEED = 0.05
"""Trunk speed (m/s) below which a halted robot counts as at rest."""
STILL_TIME = 2.0
"""Seconds at rest, after the planner declared the way impassable, that end the episode."""
MAX_PERIOD_STEPS = 600
"""Safety bound on control steps inside one Foothold env step (12 s)."""
STEP_RESIDUAL_SCALE = 0.10
"""Default ``step_residual_scale`` of ``FrogCrossFoothold-v0`` (m per unit action)."""
AMPLITUDE_RESIDUAL_SCALE = 0.05
"""Default ``amplitude_residual_scale`` of ``FrogCrossAmplitude-v0`` (rad per unit action)."""
GAITS = ("trot", "walk", "stop")
CLEARANCE_CAP = 0.5
"""Largest clearance (m) reported in ``proposal_clearance`` (more is "far")."""
PROPOSAL_PARTS = {
    "proposal_steps": 4,
    "proposal_hip_displacement": 1,
    "proposal_gait": 3,
    "feet_x": 4,
    "proposal_clearance": 8,
}
"""Observation parts the residual ids append: the planner's proposal, the feet and the
proposed footholds' clearances to the perceived zones (20)."""
StepResult = tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]
"""What ``env.step`` returns: obs, reward, terminated, truncated, info."""
AMPLITUDE_PARTS = {"theta_plus": 4, "theta_minus": 4, "cpg_state": 8}
"""Further parts of ``FrogCrossAmplitude-v0``: current amplitudes and CPG state (16)."""


_NO_FEEDBACK = np.zeros(0)


class _ScriptedEnv(FrogBaseEnv):
    """Shared part: the inner controller, the stop-and-rest episode end, extra info."""

    has_controller = True

    def __init__(
        self,
        controller: ControllerConfig | None = None,
        planner_mode: str = "planner",
        record_trajectory: bool = False,
        feedback_obs: bool = False,
        foothold_penalty: float = 0.0,
        **kwargs: Any,
    ):
        if controller is not None and not isinstance(controller, ControllerConfig):
            raise ValueError(f"controller={controller!r} must be a ControllerConfig or None")
        if not isinstance(planner_mode, str) or planner_mode not in ("planner", "blind"):
            raise ValueError(f"planner_mode={planner_mode!r} must be 'planner' or 'blind'")
        self.record_trajectory = flag("record_trajectory", record_trajectory)
        self.feedback_obs = flag("feedback_obs", feedback_obs)
        foothold = non_negative("foothold_penalty", foothold_penalty)
        super().__init__(**kwargs)
        self.weights = replace(self.weights, foothold=foothold)
        self.feedback = Feedback(self.dt) if self.feedback_obs else None
        """Plan-against-reality summaries (``feedback_obs``), else None."""
        self.trajectory: list[dict[str, Any]] = []
        """Per control step (if ``record_trajectory``): t, q_des, q, foot and hip positions,
        contacts, CPG state, gait; for the paper's Fig. 4/5 style plots."""
        cfg = ControllerConfig() if controller is None else controller
        self.controller_config = replace(cfg, mode=planner_mode)
        self.update_perception_each_step = False
        self.controller: ScriptedController | None = None
        self._clearance_memo: tuple[Any, Any, NDArray[np.float64]] | None = None
        """(plan, map, clearances) of the last :meth:`_clearances`: they change once a
        period, while the amplitude id builds its observation every control step."""
        self._still = 0.0
        self.stopped = False

    def _extend_observation(self, parts: dict[str, int]) -> None:
        """Append unbounded float parts to ``observation_structure`` and the Box (then the
        feedback parts, with ``feedback_obs``)."""
        if self.feedback_obs:
            parts = {**parts, **FEEDBACK_PARTS}
        self.observation_structure = {**self.observation_structure, **parts}
        n = sum(parts.values())
        low = np.concatenate([self.observation_space.low, np.full(n, -np.inf, np.float32)])
        high = np.concatenate([self.observation_space.high, np.full(n, np.inf, np.float32)])
        self.observation_space = spaces.Box(low, high, dtype=np.float32)

    def _on_reset(self) -> None:
        self.controller = ScriptedController(
            self.belief_model(), self.sim.ids, self.dt, self.believed_config()
        )
        self.controller.reset(self.data)
        if self.feedback is not None:
            self.feedback.reset()
        self._clearance_memo = None
        self.trajectory = []
        self._still = 0.0
        self.stopped = False

    def believed_config(self) -> ControllerConfig:
        """The controller's config with this episode's kinematic miscalibration: a leg
        ``leg_length_scale`` times the true one in its kinematics (eqs 6-7: step length from
        hip amplitude, and the joint targets). The planner keeps its A_max."""
        cfg, scale = self.controller_config, self.perturbation.leg_length_scale
        if scale == 1.0:
            return cfg
        return replace(
            cfg, amplitude=replace(cfg.amplitude, leg_length=cfg.amplitude.leg_length * scale)
        )

    def _control_steps(self) -> Steps[bool]:
        """Finish the controller's control step, step the physics; True if the episode ends."""
        ctl = self.controller
        assert ctl is not None
        n_before, logs_before = len(self._acc.touchdowns), len(ctl.footholds)
        done = self._advance((yield from ctl.finish_steps(self.data)))
        ctl.on_touchdowns(self._acc.touchdowns[n_before:])
        if len(ctl.footholds) > logs_before:
            new = ctl.footholds[logs_before:]
            if self.weights.foothold:
                self._acc.foothold_error += sum(abs(rec.error) for rec in new)
            if self.feedback is not None:
                self.feedback.on_footholds(new)
        if self.feedback is not None and not self._acc.diverged:
            self._update_feedback(self.feedback, ctl)
        if self.record_trajectory:
            self._record()
        if ctl.halted:
            speed = float(np.linalg.norm(self.data.qvel[0:2]))
            self._still = self._still + self.dt if speed < STILL_SPEED else 0.0
            if self._still >= STILL_TIME:
                self.stopped = True
                done = True
        return done

    def _update_feedback(self, fb: Feedback, ctl: ScriptedController) -> None:
        d = self.data
        fb.on_control_step(
            d.qpos[self.sim.ids.joint_qpos],
            ctl.last_q_des,
            float(d.qpos[2]),
            pitch_of(d.qpos[3:7]),
            float(d.qvel[0]),
        )

    def _feedback_features(self) -> NDArray[np.float64]:
        """The feedback vector (``feedback_obs``), else an empty array."""
        return self.feedback.vector if self.feedback is not None else _NO_FEEDBACK

    def _record(self) -> None:
        ctl, d, ids = self.controller, self.data, self.sim.ids
        assert ctl is not None
        self.trajectory.append(
            {
                "t": float(d.time),
                "q_des": np.asarray(getattr(ctl, "last_q_des", np.zeros(8))).copy(),
                "q": d.qpos[ids.joint_qpos].copy(),
                "foot_pos": d.site_xpos[ids.foot_sites].copy(),
                "hip_pos": d.xpos[ids.hip_bodies].copy(),
                "contacts": self.sim.contacts().copy(),
                "cpg_state": ctl.cpg.state.copy(),
                "gait": "stop" if ctl.halted else ctl.cpg.gait,
                "trunk_pos": d.qpos[0:3].copy(),
            }
        )

    def _period_start_steps(self) -> Steps[bool]:
        """Advance the controller; True at a period boundary (a proposal awaits commit)."""
        ctl = self.controller
        assert ctl is not None and self.perception is not None
        return (yield from ctl.advance_steps(self.data, self.perception.map))

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """One env step: :meth:`step_requests` with its CPG work served at once."""
        return run_alone(self.step_requests(action))

    def step_requests(self, action: NDArray[np.float32]) -> Steps[StepResult]:
        """The env step as a generator of CPG requests (:mod:`frog_env.lockstep`): a vector
        env runs several robots' steps together and batches their CPG work."""
        raise NotImplementedError

    def _update_map(self) -> None:
        assert self.perception is not None
        qpos = self.data.qpos
        self.perception.update(
            float(qpos[0]), float(qpos[1]), robot.yaw_of(qpos[3:7]), ground_y=robot.ground_y(qpos)
        )

    def _extra_info(self) -> dict[str, Any]:
        ctl = self.controller
        assert ctl is not None
        plan = ctl.plan
        return {
            "stopped": self.stopped,
            "gait": ctl.cpg.gait if not ctl.halted else "stop",
            "planned_footholds": ctl.planned_footholds.copy(),
            "proposal_steps": None if plan is None else np.asarray(plan.steps).copy(),
            "amplitude_clip_events": ctl.clip_events,
        }

    def _controller_features(self) -> NDArray[np.float64]:
        """Planner proposal (S_i, H, gait one-hot), feet relative to the trunk (m) and the
        proposed footholds' clearances (:meth:`_clearances`)."""
        ctl = self.controller
        assert ctl is not None
        plan = ctl.plan
        steps = np.zeros(4) if plan is None else np.asarray(plan.steps, dtype=np.float64)
        H = 0.0 if plan is None else float(plan.hip_displacement)
        gait = "trot" if plan is None else ("stop" if plan.stop else plan.gait)
        one_hot = np.array([g == gait for g in GAITS], dtype=np.float64)
        feet = self.data.site_xpos[self.sim.ids.foot_sites][:, 0] - self.data.qpos[0]
        return np.concatenate([steps, [H], one_hot, feet, self._clearances()])

    def _clearances(self) -> NDArray[np.float64]:
        """Free distance (m) from each proposed foothold to the nearest perceived zone of its
        track ahead, then behind (LF, RF, LH, RH ahead; then behind), capped at
        ``CLEARANCE_CAP``; 0 and 0 for a foothold inside a zone.

        The map part of the observation samples the zones every 5 cm from the trunk
        forward; these say how far a residual can move each foothold before it lands in
        one, at the resolution the residual acts on."""
        ctl = self.controller
        assert ctl is not None
        plan, fmap = ctl.plan, ctl.forbidden_map
        memo = self._clearance_memo
        if memo is not None and memo[0] is plan and memo[1] is fmap:
            return memo[2]
        out = np.full(2 * C.N_LEGS, CLEARANCE_CAP)
        if plan is not None and fmap is not None:
            for i, x in enumerate(np.asarray(plan.footholds, dtype=np.float64)):
                track = fmap.tracks[C.LEG_TRACK[i]]
                out[i], out[C.N_LEGS + i] = intervals.gaps(track, float(x), CLEARANCE_CAP)
        self._clearance_memo = (plan, fmap, out)
        return out


class FrogCrossFootholdEnv(_ScriptedEnv):
    r"""The paper's controller with a learned per-leg step-length residual, one step per period.

    ## Description
    Same robot, terrain, perception, rewards and episode ends as ``FrogCross-v0`` (see its
    docstring). Inside, the scripted baseline (CPG + amplitude adjustment + PD/ID + the
    gait planner) walks the robot. Each env step is one gait period: the planner has just
    proposed the steps S_i, the hip displacement H and the gait (in the observation); the
    action adds a residual to each S_i before amplitude adjustment (eqs 6-7); the period
    then runs in physics until the next planning point (or the episode ends).

    ## Action Space
    ``Box(-1, 1, (4,), float32)``: step-length residuals of LF, RF, LH, RH, scaled by
    ``step_residual_scale`` (default 0.10 m). Residuals are not filtered: a step into a
    forbidden zone is counted and penalised. Out-of-range finite actions are clipped
    (``info["action_clipped"]``); NaN/inf raise ``ValueError``. A planner stop ignores the
    residual.

    ## Observation Space
    The 91 entries of ``FrogCross-v0`` followed by 20 (``observation_structure``):

    | Index   | Observation                                       | Unit |
    |---------|---------------------------------------------------|------|
    | 91-94   | proposed steps S_i, LF, RF, LH, RH                | m    |
    | 95      | proposed hip displacement H                       | m    |
    | 96-98   | proposed gait one-hot (trot, walk, stop)          |      |
    | 99-102  | feet x relative to the trunk centre               | m    |
    | 103-106 | free distance from each proposed foothold to the  | m    |
    |         | nearest perceived zone ahead on its track (<= 0.5)|      |
    | 107-110 | the same behind (0 and 0: foothold inside a zone) | m    |
    | 111-129 | only with ``feedback_obs=True``: the features of  |      |
    |         | :mod:`frog_env.feedback`                          |      |

    ## Rewards
    The sum of ``FrogCross-v0``'s per-control-step rewards over the period, term by term:
    ``reward_forward = forward_reward_weight * dx / dt`` and ``reward_slip = -slip_penalty *
    s / dt`` with ``dt`` one control step (0.02 s), not the period; energy, violations and
    the fall as in ``FrogCross-v0``. An episode's return is thus the return the same
    trajectory earns in ``FrogCross-v0`` (up to the 2**-30 rounding of each term): an 8 m
    crossing earns about +400 of forward reward, on the scale of the fall and violation
    penalties. (Before 2026-12-15 the rate terms were divided by the period's duration, so a
    crossing earned about +8, no more than standing still once its energy was paid.)

    ## Episode End
    As ``FrogCross-v0``, plus: when the planner declares the way impassable, the robot stops
    and, after ``2 s`` at rest, the episode terminates with ``info["stopped"] = True``.
    TimeLimit: 150 periods.

    ## Arguments
    Those of ``FrogCross-v0`` plus ``step_residual_scale`` (m, default 0.10, a real number
    >= 0), ``controller`` (a :class:`ControllerConfig`, or None for its defaults),
    ``planner_mode`` ("planner", or "blind": CPG trot with no planner),
    ``record_trajectory`` (True or False: keep ``env.unwrapped.trajectory``),
    ``feedback_obs`` (False; True appends the 19 plan-against-reality features of
    :mod:`frog_env.feedback` to the observation: foothold errors, joint tracking errors,
    trunk height, pitch and speed averages) and ``foothold_penalty`` (0.0, a real number
    >= 0: ``reward_foothold`` per metre between a touchdown and its planned foothold).

    ## Version History
    - v0: initial release (unreleased, changes before the first release: the baseline
      controller and ``reward_slip`` were added, the period's rate terms became the sum
      of its control steps', and on 2026-12-17 ``proposal_clearance`` joined the
      observation; results are comparable only at one commit).
    """

    rate_terms_per_control_step = True

    def __init__(self, step_residual_scale: float = STEP_RESIDUAL_SCALE, **kwargs: Any):
        self.step_residual_scale = non_negative("step_residual_scale", step_residual_scale)
        super().__init__(**kwargs)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self._extend_observation(PROPOSAL_PARTS)

    def _on_reset(self) -> None:
        super()._on_reset()
        run_alone(self._run_to_period_start())

    def _run_to_period_start(self) -> Steps[bool]:
        """Step physics until the controller reaches a planning point; True if it ended."""
        for _ in range(MAX_PERIOD_STEPS):
            if (yield from self._period_start_steps()):
                return False
            if (yield from self._control_steps()):
                return True
        return False

    def _get_obs(self) -> NDArray[np.float32]:
        base = super()._get_obs()
        if self.controller is None:
            n = sum(PROPOSAL_PARTS.values()) + (FEEDBACK_SIZE if self.feedback_obs else 0)
            return np.concatenate([base, np.zeros(n, np.float32)])
        extra = np.concatenate([self._controller_features(), self._feedback_features()])
        return np.concatenate([base, extra.astype(np.float32)])

    def step_requests(self, action: NDArray[np.float32]) -> Steps[StepResult]:
        act, clipped = check_action(action, self.action_space.shape)
        ctl = self.controller
        assert ctl is not None
        residual = act * self.step_residual_scale
        done = False
        if ctl.plan is not None and ctl.new_period:
            ctl.commit(self.data, residual)
            done = yield from self._control_steps()
        if not done:
            self._update_map()
            done = yield from self._run_to_period_start()
        info = self._extra_info()
        info["action_clipped"] = clipped
        info["residual"] = residual
        obs, reward, terminated, truncated, base_info = self._finish(info)
        return obs, reward, terminated or self.stopped, truncated, base_info


class FrogCrossAmplitudeEnv(_ScriptedEnv):
    r"""The paper's controller with learned residuals on each leg's hip amplitudes.

    ## Description
    As ``FrogCrossFoothold-v0``, but the agent acts at every control step (0.02 s) on the
    amplitudes of eq. 5: the residuals are added to each leg's forward (theta+) and backward
    (theta-) amplitude before the joint targets are computed.

    ## Action Space
    ``Box(-1, 1, (8,), float32)``: (theta+, theta-) residuals of LF, RF, LH, RH in that
    order, scaled by ``amplitude_residual_scale`` (default 0.05 rad, about 3.7 cm of foot
    travel each). Amplitudes are floored at 0 after the residual (reported in
    ``info["amplitude_floored"]``). Clipping and errors as ``FrogCross-v0``.

    ## Observation Space
    The 111 entries of ``FrogCrossFoothold-v0`` (the latest proposal stays in the
    observation through the period) followed by the current amplitudes (theta+ x4,
    theta- x4, rad) and the CPG state (x_i, y_i for LF, RF, LH, RH): 127 entries (146 with
    ``feedback_obs=True``, the feedback features last).

    ## Rewards, Episode End, Arguments
    As ``FrogCrossFoothold-v0`` (per control step; TimeLimit 3000 steps), with
    ``amplitude_residual_scale`` (rad) instead of ``step_residual_scale``.

    ## Version History
    - v0: initial release (unreleased, changes before the first release: the baseline
      controller and ``reward_slip`` were added, and on 2026-12-17 ``proposal_clearance``
      joined the observation; results are comparable only at one commit).
    """

    def __init__(self, amplitude_residual_scale: float = AMPLITUDE_RESIDUAL_SCALE, **kwargs: Any):
        self.amplitude_residual_scale = non_negative(
            "amplitude_residual_scale", amplitude_residual_scale
        )
        super().__init__(**kwargs)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(8,), dtype=np.float32)
        self._extend_observation({**PROPOSAL_PARTS, **AMPLITUDE_PARTS})

    def _get_obs(self) -> NDArray[np.float32]:
        base = super()._get_obs()
        ctl = self.controller
        if ctl is None:
            n = sum(PROPOSAL_PARTS.values()) + sum(AMPLITUDE_PARTS.values())
            n += FEEDBACK_SIZE if self.feedback_obs else 0
            return np.concatenate([base, np.zeros(n, np.float32)])
        extra = np.concatenate(
            [
                self._controller_features(),
                ctl.amps.theta_plus,
                ctl.amps.theta_minus,
                ctl.cpg.state.reshape(-1),
                self._feedback_features(),
            ]
        )
        return np.concatenate([base, extra.astype(np.float32)])

    def step_requests(self, action: NDArray[np.float32]) -> Steps[StepResult]:
        act, clipped = check_action(action, self.action_space.shape)
        ctl = self.controller
        assert ctl is not None
        ctl.amplitude_residual = act.reshape(C.N_LEGS, 2) * self.amplitude_residual_scale
        if (yield from self._period_start_steps()):
            ctl.commit(self.data, None)
        done = yield from self._control_steps()
        if ctl.new_period and not done:
            self._update_map()
        info = self._extra_info()
        info["action_clipped"] = clipped
        info["amplitude_floored"] = bool(ctl.amplitude_floored)
        obs, reward, terminated, truncated, base_info = self._finish(info)
        return obs, reward, terminated or self.stopped, truncated, base_info
