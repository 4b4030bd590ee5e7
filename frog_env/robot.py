"""Named accessors for FROG's MuJoCo state (names become ids once, at construction)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from frog_env import constants as C
from frog_env.scalar import clamp

FloatArray = NDArray[np.float64]


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    idx = mujoco.mj_name2id(model, kind, name)
    if idx < 0:
        raise ValueError(f"the model has no {kind.name.removeprefix('mjOBJ_').lower()} {name!r}")
    return int(idx)


@dataclass(frozen=True)
class RobotIds:
    """Ids and addresses of everything frog-env reads or drives, resolved by name."""

    trunk: int
    imu: int
    foot_sites: NDArray[np.int64]
    foot_geoms: NDArray[np.int64]
    hip_bodies: NDArray[np.int64]
    joint_qpos: NDArray[np.int64]
    joint_dof: NDArray[np.int64]
    actuators: NDArray[np.int64]
    touch_adr: NDArray[np.int64]
    kp: FloatArray
    kv: FloatArray
    torque_limit: FloatArray
    joint_range: FloatArray

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> RobotIds:
        obj = mujoco.mjtObj
        joints = [_id(model, obj.mjOBJ_JOINT, n) for n in C.JOINT_NAMES]
        acts = np.array([_id(model, obj.mjOBJ_ACTUATOR, n) for n in C.JOINT_NAMES])
        touch = [_id(model, obj.mjOBJ_SENSOR, n) for n in C.TOUCH_SENSORS]
        return cls(
            trunk=_id(model, obj.mjOBJ_BODY, C.TRUNK_BODY),
            imu=_id(model, obj.mjOBJ_SITE, C.IMU_SITE),
            foot_sites=np.array([_id(model, obj.mjOBJ_SITE, n) for n in C.FOOT_SITES]),
            foot_geoms=np.array([_id(model, obj.mjOBJ_GEOM, n) for n in C.FOOT_GEOMS]),
            hip_bodies=np.array([_id(model, obj.mjOBJ_BODY, n) for n in C.HIP_BODIES]),
            joint_qpos=np.array([model.jnt_qposadr[j] for j in joints]),
            joint_dof=np.array([model.jnt_dofadr[j] for j in joints]),
            actuators=acts,
            touch_adr=np.array([model.sensor_adr[s] for s in touch]),
            kp=model.actuator_gainprm[acts, 0].copy(),
            kv=-model.actuator_biasprm[acts, 2].copy(),
            torque_limit=model.actuator_forcerange[acts, 1].copy(),
            joint_range=model.jnt_range[joints].copy(),
        )


def trunk_quat(data: mujoco.MjData) -> FloatArray:
    """Trunk orientation quaternion (w, x, y, z)."""
    return data.qpos[3:7]


def yaw_pitch_roll(quat: FloatArray) -> tuple[float, float, float]:
    """Z-Y-X Euler angles (rad) of a (w, x, y, z) quaternion."""
    w, x, y, z = quat.tolist() if isinstance(quat, np.ndarray) else quat
    yaw = yaw_of((w, x, y, z))
    pitch = math.asin(clamp(2 * (w * y - z * x), -1.0, 1.0))
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    return yaw, pitch, roll


def yaw_of(quat: FloatArray | list[float] | tuple[float, ...]) -> float:
    """Heading (rad) of a (w, x, y, z) quaternion: the Z-Y-X yaw angle."""
    w, x, y, z = quat.tolist() if isinstance(quat, np.ndarray) else quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def ground_y(qpos: FloatArray | list[float]) -> float:
    """World y (m) where the trunk's z axis meets the ground (z = 0).

    The trunk's centre sways sideways when it rolls about the line of its feet (6 deg of
    roll at 0.69 m moves it 7 cm), while the feet stay on their tracks. This point does not
    move with that roll: it is the lateral position of the legs' planes at the ground.
    """
    _, y0, z, w, x, y, qz = (qpos.tolist() if isinstance(qpos, np.ndarray) else qpos)[:7]
    axis_y = 2.0 * (y * qz - w * x)
    axis_z = 1.0 - 2.0 * (x * x + y * y)
    if axis_z < 0.5:  # tilted past 60 deg (fallen): no meaningful ground point
        return float(y0)
    return float(y0 - z * axis_y / axis_z)


def tilt(quat: FloatArray) -> float:
    """Angle (rad) between the trunk's z axis and the world vertical."""
    _w, x, y, _ = quat.tolist() if isinstance(quat, np.ndarray) else quat
    cos_tilt = 1.0 - 2.0 * (x * x + y * y)
    return math.acos(clamp(cos_tilt, -1.0, 1.0))


def body_velocity(data: mujoco.MjData) -> tuple[FloatArray, FloatArray]:
    """Trunk linear velocity (m/s) and angular velocity (rad/s), both in the trunk frame."""
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, data.qpos[3:7])
    rot = rot.reshape(3, 3)
    return rot.T @ data.qvel[0:3], data.qvel[3:6].copy()


def foot_positions(data: mujoco.MjData, ids: RobotIds) -> FloatArray:
    """World positions (m) of the four foot centres, shape (4, 3), LEGS order."""
    return data.site_xpos[ids.foot_sites]


def hip_positions(data: mujoco.MjData, ids: RobotIds) -> FloatArray:
    """World positions (m) of the four hip axes, shape (4, 3), LEGS order."""
    return data.xpos[ids.hip_bodies]


def foot_forces(data: mujoco.MjData, ids: RobotIds) -> FloatArray:
    """Touch sensor readings (N) of the four feet."""
    return data.sensordata[ids.touch_adr]


def joint_positions(data: mujoco.MjData, ids: RobotIds) -> FloatArray:
    """Hip and knee angles (rad), JOINT_NAMES order (8,)."""
    return data.qpos[ids.joint_qpos]


def joint_velocities(data: mujoco.MjData, ids: RobotIds) -> FloatArray:
    """Hip and knee velocities (rad/s), JOINT_NAMES order (8,)."""
    return data.qvel[ids.joint_dof]
