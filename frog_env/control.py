"""Joint targets -> actuator commands: PD plus an inverse-dynamics feed-forward (section II-C).

The PD runs inside MuJoCo at every physics step (``general`` actuators in ``assets/frog.xml``:
``torque = kp (ctrl - q) - kv qdot``, clipped to the motor limit). A feed-forward torque
``tau_ff`` and the desired velocity are folded into the command,

    ctrl = q_des + (tau_ff + kv qdot_des) / kp,

so the motor applies ``kp (q_des - q) + kv (qdot_des - qdot) + tau_ff`` and the torque limit
holds for the sum.

The feed-forward follows the paper's two sub-models of a leg, evaluated on the MuJoCo model
(reference [17] of the paper is not given, so this is our reading):

* swing leg, rooted at the hip: the 2-link chain with the trunk held fixed,
  ``tau = M_ll qdd_des + c_l`` (``M_ll`` the leg block of the joint-space inertia, ``c_l``
  gravity and velocity terms of the leg links);
* stance leg, rooted at the foot: the chain carries its share of the trunk,
  ``tau = c_l - J^T m_share (g_up + a_hip)`` with ``a_hip = -J qdd_des`` the hip's
  acceleration relative to the planted foot and ``m_share`` the trunk mass over the number of
  stance legs. ``J`` is the foot Jacobian with respect to the leg's two joints.

This is the only controller stage that imports MuJoCo.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env.checks import check_fields
from frog_env.robot import RobotIds

FloatArray = NDArray[np.float64]
GRAVITY_UP = np.array([0.0, 0.0, 9.81])


@dataclass(frozen=True)
class ControlConfig:
    """What the feed-forward includes."""

    feedforward: bool = True
    """False: plain PD (for the comparison in benchmarks/feedforward.py)."""
    velocity_feedforward: bool = True
    """Track qdot_des in the D term (``kv qdot_des``) instead of damping towards zero."""

    def __post_init__(self) -> None:
        check_fields(self)


class InverseDynamics:
    """Stance and swing sub-models of each leg, evaluated on the live MuJoCo state (one
    robot's model and buffers; :func:`feedforward_torques` evaluates a batch of them)."""

    def __init__(self, model: mujoco.MjModel, ids: RobotIds):
        self.model = model
        self.ids = ids
        self.trunk_mass = float(model.body_mass[ids.trunk])
        nv = model.nv
        dofs = np.asarray(ids.joint_dof, dtype=np.intp).reshape(C.N_LEGS, 2)
        self.dofs = dofs
        """Each leg's (hip, knee) dof indices, (4, 2)."""
        self.sites = [int(s) for s in ids.foot_sites]
        self.layout = (nv, dofs.tobytes())
        """Robots with equal layouts are evaluated as one batch."""
        self.block_index = dofs[:, :, None] * nv + dofs[:, None, :]
        """Each leg's 2x2 block of the inertia, as flat indices into M (4, 2, 2)."""
        legs = np.arange(C.N_LEGS)[:, None]
        self.jac_z_index = (legs * 3 + 2) * nv + dofs
        """The z row of each leg's foot Jacobian over its two dofs, as flat indices into
        the legs' (4, 3, nv) Jacobians (4, 2)."""

    def torques(
        self, data: mujoco.MjData, qdd_des: FloatArray, stance: NDArray[np.bool_]
    ) -> FloatArray:
        """Feed-forward torques (N m, JOINT_NAMES order) for the desired joint accelerations:
        :func:`feedforward_torques` of this robot alone."""
        qdd = np.asarray(qdd_des, dtype=np.float64)[None]
        return feedforward_torques([self], [data], qdd, np.asarray(stance)[None])[0]


def feedforward_torques(
    models: Sequence[InverseDynamics],
    datas: Sequence[mujoco.MjData],
    qdd_des: FloatArray,
    stance: NDArray[np.bool_],
) -> FloatArray:
    """Feed-forward torques (N m, (n, 8)) of ``n`` robots of one :attr:`~InverseDynamics.
    layout`: robot ``k``'s ``models[k]`` on ``datas[k]``, desired accelerations
    ``qdd_des[k]`` (8,) and stance legs ``stance[k]`` (4,) (module docstring:
    ``M_ll qdd_des + c_l``, minus ``J^T m_share g_up`` on a stance leg).

    MuJoCo fills each robot's inertia, bias forces and stance-foot Jacobians. The inertia
    products are one stacked ``matmul``, which gives every robot the bits of a 2x2 product
    of its own, so a robot's torques do not depend on the batch; ``J^T m_share g_up`` is
    the Jacobian's z row times ``m_share g`` (``g_up`` is vertical: the same bits as the
    2x3 product), and zero on a swing leg, whose Jacobian is left at zero."""
    n, first = len(models), models[0]
    nv = first.model.nv
    M = np.empty((n, nv, nv))
    bias = np.empty((n, nv))
    jac = np.zeros((n, C.N_LEGS, 3, nv))
    share = np.empty((n, 1, 1))
    for k, (idm, data, legs) in enumerate(zip(models, datas, stance.tolist(), strict=True)):
        if idm.layout != first.layout:
            raise ValueError(f"models[{k}] has another dof layout than models[0]")
        m = idm.model
        mujoco.mj_fullM(m, data, M[k])
        bias[k] = data.qfrc_bias
        count = 0
        for i, down in enumerate(legs):
            if down:
                mujoco.mj_jacSite(m, data, jac[k, i], None, idm.sites[i])
                count += 1
        share[k] = idm.trunk_mass / max(count, 1)
    # np.take gives a C-contiguous (n, 4, 2, 2), whose stacked matmul takes BLAS's 2x2
    # product for every block (a strided gather gave numpy's own loop: other bits).
    block = np.take(M.reshape(n, nv * nv), first.block_index, axis=1)
    qdd = np.asarray(qdd_des, dtype=np.float64).reshape(n, C.N_LEGS, 2, 1)
    tau = (block @ qdd)[..., 0] + bias[:, first.dofs]
    if stance.any():
        tau = tau - jac.reshape(n, -1)[:, first.jac_z_index] * (share * GRAVITY_UP[2])
    return tau.reshape(n, 2 * C.N_LEGS)


def actuator_command(
    q_des: FloatArray,
    qd_des: FloatArray,
    tau_ff: FloatArray,
    ids: RobotIds,
    cfg: ControlConfig,
) -> FloatArray:
    """``ctrl = q_des + (tau_ff + kv qdot_des) / kp`` (see the module docstring)."""
    return actuator_commands(q_des, qd_des, tau_ff, ids.kp, ids.kv, cfg)


def actuator_commands(
    q_des: FloatArray,
    qd_des: FloatArray,
    tau_ff: FloatArray,
    kp: FloatArray,
    kv: FloatArray,
    cfg: ControlConfig,
) -> FloatArray:
    """:func:`actuator_command` elementwise over rows of robots ((..., 8) arrays)."""
    extra = np.zeros_like(q_des)
    if cfg.feedforward:
        extra = extra + tau_ff
    if cfg.velocity_feedforward:
        extra = extra + kv * qd_des
    return q_des + extra / kp


def commands(
    models: Sequence[InverseDynamics],
    datas: Sequence[mujoco.MjData],
    targets: tuple[FloatArray, FloatArray, FloatArray],
    dt: FloatArray | float,
    stance: NDArray[np.bool_],
    kp: FloatArray,
    kv: FloatArray,
    cfg: ControlConfig,
) -> FloatArray:
    """Actuator commands (ctrl, (n, 8)) of ``n`` robots from their joint targets one
    control step back, now and one step ahead (``targets``: three (n, 8) arrays, rad).
    Their central differences over each robot's ``dt`` ((n, 1), or one float for all; s)
    are the desired velocity and acceleration; the acceleration goes through
    :func:`feedforward_torques` with the ``stance`` legs (n, 4), and
    :func:`actuator_commands` folds the torques into ctrl. Elementwise per robot but for
    the torques' products, which keep each robot's bits as well."""
    q_prev, q_des, q_next = targets
    qd_des = (q_next - q_prev) / (2 * dt)
    if cfg.feedforward:
        qdd_des = (q_next - 2 * q_des + q_prev) / (dt * dt)
        tau = feedforward_torques(models, datas, qdd_des, stance)
    else:
        tau = np.zeros_like(q_des)
    return actuator_commands(q_des, qd_des, tau, kp, kv, cfg)
