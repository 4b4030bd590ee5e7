"""``frog_env/FrogCross-v0``: FROG crossing planar obstacles with joint position targets."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env.checks import show
from frog_env.envs.base import FrogBaseEnv

HIP_ACTION_SCALE = 0.6
"""rad of hip target per unit action."""
KNEE_ACTION_SCALE = 0.6
"""rad of knee target per unit action."""


def check_action(action: Any, shape: tuple[int, ...]) -> tuple[NDArray[np.float64], bool]:
    """Validate an action: real numbers, right shape, finite; returns it clipped to [-1, 1]
    and a clip flag.

    Raises ValueError naming the offending entries for NaN/inf, giving the shapes, or the
    dtype of booleans, complex numbers (whose imaginary part numpy's cast would drop with a
    warning) and strings.
    """
    if isinstance(action, np.ndarray) and action.dtype.kind == "f":
        arr = action  # float32 or float64: used as is (read only)
    else:
        try:
            raw = np.asarray(action)
        except (TypeError, ValueError) as err:
            raise ValueError(f"action must be an array of shape {shape}: {err}") from None
        if raw.dtype.kind not in "fiu":
            raise ValueError(
                f"action must be real numbers of shape {shape}, got {raw.dtype} values: "
                f"{show(action, 120)}"
            )
        arr = raw.astype(np.float64)
    if arr.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {arr.shape}: {arr.tolist()}")
    values = arr.tolist() if len(shape) == 1 else arr.ravel().tolist()
    if not math.isfinite(sum(values)):  # NaN or inf somewhere (or a sum overflow)
        bad = ~np.isfinite(arr.ravel())
        if bad.any():
            raise ValueError(
                f"action has non-finite entries at indices {np.nonzero(bad)[0].tolist()}: {values}"
            )
    if max(values) > 1.0 or min(values) < -1.0:
        return np.clip(arr, -1.0, 1.0), True
    return arr, False


class FrogCrossEnv(FrogBaseEnv):
    r"""FROG, a 55 kg pitch-only quadruped, crossing flat ground with planar obstacles.

    ## Description
    FROG (after Wu, Shao & Wang, *Gait Planning of Crossing Planar Obstacles for A Quadruped
    Robot*) has a hip pitch and a knee pitch joint per leg, so each foot moves on a straight
    track parallel to x: the left feet (LF, LH) on y = +0.30 m, the right feet (RF, RH) on
    y = -0.30 m. The ground carries axis-aligned rectangular obstacles where a foot must not
    land: flat coloured marks (``mode="mark"``) or real holes (``mode="ditch"``). The episode
    succeeds when the trunk centre passes the layout's ``goal_x``.

    In this id the policy commands the 8 joints directly. The paper's controller (CPG +
    amplitude adjustment + gait planner) is the scripted baseline of the residual ids
    ``FrogCrossFoothold-v0`` and ``FrogCrossAmplitude-v0``.

    ## Action Space
    ``Box(-1, 1, (8,), float32)``: normalised joint position targets around the nominal pose,
    ``q_target = q_nominal + scale * action`` (hip scale 0.6 rad, knee scale 0.6 rad), tracked
    by MuJoCo PD servos at every physics step (kp = 800 N m/rad, kv = 20 N m s/rad, torque
    limit 120 N m, set in ``assets/frog.xml``). The action is held for the control period
    ``dt = frame_skip x timestep = 8 x 0.0025 s = 0.02 s`` (timestep chosen by
    ``benchmarks/timestep.py``, see ``docs/physics.md``). Finite actions outside [-1, 1]
    are clipped and reported in ``info["action_clipped"]``; NaN or inf raise ``ValueError``.

    | Num | Action            | Joint     | Unit              |
    |-----|-------------------|-----------|-------------------|
    | 0   | LF hip target     | LF_hip    | 0.6 rad per unit  |
    | 1   | LF knee target    | LF_knee   | 0.6 rad per unit  |
    | 2   | RF hip target     | RF_hip    | 0.6 rad per unit  |
    | 3   | RF knee target    | RF_knee   | 0.6 rad per unit  |
    | 4   | LH hip target     | LH_hip    | 0.6 rad per unit  |
    | 5   | LH knee target    | LH_knee   | 0.6 rad per unit  |
    | 6   | RH hip target     | RH_hip    | 0.6 rad per unit  |
    | 7   | RH knee target    | RH_knee   | 0.6 rad per unit  |

    ## Observation Space
    One float32 ``Box``; ``env.unwrapped.observation_structure`` gives the parts in order.
    With the default ``map_samples=30`` it has 91 entries:

    | Index   | Observation                                          | Min  | Max | Unit  |
    |---------|------------------------------------------------------|------|-----|-------|
    | 0       | trunk centre height                                  | -inf | inf | m     |
    | 1-4     | trunk orientation quaternion (w, x, y, z)            | -1   | 1   |       |
    | 5-7     | trunk linear velocity, trunk frame                   | -inf | inf | m/s   |
    | 8-10    | trunk angular velocity, trunk frame                  | -inf | inf | rad/s |
    | 11-18   | joint angles, LF_hip, LF_knee, RF_hip, ... RH_knee    | -inf | inf | rad   |
    | 19-26   | joint velocities, same order                         | -inf | inf | rad/s |
    | 27-30   | foot contact (touch force > 5 N), LF, RF, LH, RH     | 0    | 1   |       |
    | 31-60   | left track forbidden map, 30 samples over [x, x+1.5] | 0    | 1   |       |
    | 61-90   | right track forbidden map, same sampling             | 0    | 1   |       |

    The map is what the perception model sees (``perception=``): perfect by default, or the
    paper's camera (limited range and field of view, blind area treated as flat) with
    boundary noise.

    ## Rewards
    ``reward = reward_forward + reward_energy + reward_violation + reward_fall + reward_slip
    + reward_near_miss + reward_foothold``, each in ``info`` (they sum exactly to the reward):

    - ``reward_forward = forward_reward_weight * dx / dt`` (trunk forward velocity over the step);
    - ``reward_energy = -energy_cost_weight * W``, W the positive actuator work (J) in the step;
    - ``reward_violation = -violation_penalty * n``, n touchdowns inside a forbidden zone;
    - ``reward_fall = -fall_penalty`` when the robot falls or the physics diverges;
    - ``reward_slip = -slip_penalty * s / dt``, s (m, ``info["foot_slide"]``) the horizontal
      distance the feet moved over the ground in the contacts that ended in the step (from
      where each contact began to where it ended). The scripted trot's feet, rolling on their
      spheres and creeping, slide about 1 cm a stance (0.24 m per metre of travel); without
      this term PPO from scratch learnt to skate, its loaded feet sliding about 1 m/s.
    - ``reward_near_miss = -near_miss_penalty * sum(1 - d / near_miss_margin)`` over the
      step's clean touchdowns whose foot centre lies d < ``near_miss_margin`` from a true zone
      (:func:`frog_env.rewards.near_miss`); off by default (weight 0): a shaping signal that
      comes before the violations it warns of;
    - ``reward_foothold``: 0 here; in the residual ids ``-foothold_penalty`` per metre between
      a touchdown and the foothold planned for it (off by default).

    Each term is rounded to a multiple of 2**-30 (and limited to +-1e6), so their sum is
    exact in floating point in any order: ``reward == sum(info[k] for k in reward keys)``.

    ## Starting State
    Nominal standing pose (``constants.NOMINAL_QPOS_JOINTS``: knee 0.9 rad, hip 0.45 rad,
    half the knee, so the feet stand under the hips) plus uniform joint noise of
    ``reset_noise_scale`` rad, feet on the ground; the robot then stands 1 s under the PD
    hold of that pose inside ``reset`` (so it starts loaded and at rest, not sagging into
    its servos' static deflection) and is put back at x = y = 0 facing +x with
    zero velocity and time 0. ``reset(seed=s)`` generates a layout from the env's terrain
    config and ``s``; ``reset(options={"layout": path_or_dict_or_Layout})`` uses that layout.

    ## Episode End
    Terminated when the trunk centre passes ``goal_x`` (success), the robot falls (trunk centre
    below ``min_trunk_height`` or tilt above ``max_tilt``), a foot lands in a forbidden zone
    (if ``terminate_on_violation``), or the physics diverges (``info["physics_diverged"]``:
    a MuJoCo bad-state warning, or a trunk faster than ``sim.MAX_TRUNK_SPEED`` = 100 m/s;
    a finite reward, the last finite observation, no reset behind the user's back: MuJoCo's
    auto-reset is disabled and ``env.unwrapped.data`` keeps the diverged state). Truncated by the
    TimeLimit wrapper: 3000 steps (60 s) by default.

    ## Info
    ``x_position``, ``y_position`` (trunk centre), ``ground_y`` (m, where the trunk's z axis
    meets the ground: the lateral position of the feet's tracks, which unlike ``y_position``
    does not sway when the trunk rolls), ``x_velocity``, ``yaw``, ``violations`` (episode count),
    ``touchdowns`` (this step's landings: leg, x, y, t, in_zone; a foot that regains contact
    within 1 cm of where it lost it, a bounce or a rock, is no new landing), ``fell``,
    ``goal_reached``,
    ``physics_diverged``, ``time``, ``energy`` (J, this step), ``foot_slide`` (m, this step),
    ``action_clipped`` and the ``reward_*`` terms.

    ## Arguments
    ``gym.make("frog_env/FrogCross-v0", **kwargs)``:

    | Argument               | Default       | Meaning                                            |
    |------------------------|---------------|----------------------------------------------------|
    | xml_file               | "scene.xml"   | bare names resolve in frog_env/assets, paths pass; |
    |                        |               | its timestep in [1e-4, 0.01] s                     |
    | frame_skip             | 8             | physics steps per control step (dt = 0.02 s),      |
    |                        |               | 1 to 1000                                          |
    | terrain                | TerrainConfig()| layout generator config (dataclass or dict)       |
    | perception             | PerceptionConfig() | perfect / camera, boundary noise              |
    | forward_reward_weight  | 1.0           |                                                    |
    | energy_cost_weight     | 0.002         | per J                                              |
    | violation_penalty      | 10.0          | per touchdown in a zone                            |
    | fall_penalty           | 50.0          |                                                    |
    | slip_penalty           | 0.5           | per m/s of foot slide (``reward_slip``)            |
    | near_miss_penalty      | 0.0           | per near miss (``reward_near_miss``)               |
    | near_miss_margin       | 0.05          | m, (0, 1]: the planner's margin                    |
    | terminate_on_violation | True          | False: count violations and go on                  |
    | min_trunk_height       | 0.45          | m                                                  |
    | max_tilt               | 0.6           | rad                                                |
    | map_length, map_samples| 1.5, 30       | m ahead of the trunk centre, samples per track     |
    |                        |               | (1 to 1000)                                        |
    | reset_noise_scale      | 0.01          | rad, at most 0.5                                   |
    | render_mode            | None          | "human", "rgb_array", "depth_array"                |
    | width, height          | 640, 480      | render size, 1 to 8192 pixels                      |
    | camera_name            | None ("track")| "track" (follows the robot) or "head" (59.4 deg)   |

    Layouts: at most ``terrain.MAX_OBSTACLES`` (1000) obstacles; a ``ditch`` layout's ground
    at most ``scene.MAX_GROUND_TILES`` (10,000) tiles; a terrain config at most 500 expected
    obstacles (``density`` x obstacle zone length). Bad values raise a one-line
    ``ValueError`` naming the argument and the value: booleans are not numbers, strings are
    not flags.

    ## Version History
    - v0: initial release (unreleased, changes before the first release: the baseline
      controller and ``reward_slip`` were added; results are comparable only at one commit).
    """

    def __init__(self, **kwargs: Any):
        super().__init__(**kwargs)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(8,), dtype=np.float32)
        self.action_scale = np.array(
            [HIP_ACTION_SCALE, KNEE_ACTION_SCALE] * C.N_LEGS, dtype=np.float64
        )
        self.nominal = np.asarray(C.NOMINAL_QPOS_JOINTS, dtype=np.float64)
        self._action_shape = (8,)
        self._ctrl = np.zeros(8)
        """Buffer of the joint targets (the sim copies them into ``data.ctrl``)."""

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        act, clipped = check_action(action, self._action_shape)
        # nominal + action_scale * act, without allocating two temporaries
        ctrl = np.multiply(self.action_scale, act, out=self._ctrl)
        self._advance(np.add(self.nominal, ctrl, out=ctrl))
        return self._finish({"action_clipped": clipped})
