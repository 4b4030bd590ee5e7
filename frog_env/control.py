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

from dataclasses import dataclass
from typing import Any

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


def _as_slice(dofs: NDArray[np.intp]) -> slice | NDArray[np.intp]:
    """A leg's two dof indices as a slice if they are consecutive (a view, no copy: the
    same numbers reach the same matrix products), else as they are."""
    a, b = (int(d) for d in dofs)
    return slice(a, b + 1) if b == a + 1 else dofs


def _block(dofs: slice | NDArray[np.intp]) -> tuple[Any, ...]:
    """The index of a leg's block of the joint-space inertia M."""
    return (dofs, dofs) if isinstance(dofs, slice) else np.ix_(dofs, dofs)


class InverseDynamics:
    """Stance and swing sub-models of each leg, evaluated on the live MuJoCo state."""

    def __init__(self, model: mujoco.MjModel, ids: RobotIds):
        self.model = model
        self.ids = ids
        self.trunk_mass = float(model.body_mass[ids.trunk])
        self._jac = np.zeros((3, model.nv))
        self._M = np.zeros((model.nv, model.nv))
        self._dofs = [_as_slice(ids.joint_dof[2 * i : 2 * i + 2]) for i in range(C.N_LEGS)]
        self._blocks = [_block(dofs) for dofs in self._dofs]  # each leg's block of M

    def torques(
        self, data: mujoco.MjData, qdd_des: FloatArray, stance: NDArray[np.bool_]
    ) -> FloatArray:
        """Feed-forward torques (N m, JOINT_NAMES order) for the desired joint accelerations."""
        m, ids = self.model, self.ids
        mujoco.mj_fullM(m, data, self._M)
        bias = data.qfrc_bias
        n_stance = max(int(np.count_nonzero(stance)), 1)
        share = self.trunk_mass / n_stance
        tau = np.empty(2 * C.N_LEGS)
        for i, (dofs, block) in enumerate(zip(self._dofs, self._blocks, strict=True)):
            qdd = qdd_des[2 * i : 2 * i + 2]
            t = self._M[block] @ qdd + bias[dofs]
            if stance[i]:
                mujoco.mj_jacSite(m, data, self._jac, None, int(ids.foot_sites[i]))
                J = self._jac[:, dofs]
                t = t - J.T @ (share * GRAVITY_UP)
            tau[2 * i : 2 * i + 2] = t
        return tau


def actuator_command(
    q_des: FloatArray,
    qd_des: FloatArray,
    tau_ff: FloatArray,
    ids: RobotIds,
    cfg: ControlConfig,
) -> FloatArray:
    """``ctrl = q_des + (tau_ff + kv qdot_des) / kp`` (see the module docstring)."""
    extra = np.zeros_like(q_des)
    if cfg.feedforward:
        extra = extra + tau_ff
    if cfg.velocity_feedforward:
        extra = extra + ids.kv * qd_des
    return q_des + extra / ids.kp
