"""Writes `bruce.urdf` from `constants.py`: `python -m footfall.robot.urdf`.

One file loaded by both MuJoCo and PyBullet. Collision shapes are primitives: a box torso,
cylinders for thighs and shanks, and two spheres per line foot (toe and heel). The arms are
welded (fixed joints) at their nominal pose. `tests/test_robot.py` checks the committed file is
what this module writes.
"""

from __future__ import annotations

import numpy as np

from footfall.robot import constants as C


def rpy_to_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def matrix_to_rpy(m: np.ndarray) -> tuple[float, float, float]:
    pitch = np.arcsin(-np.clip(m[2, 0], -1.0, 1.0))
    if abs(m[2, 0]) < 1 - 1e-9:
        roll = np.arctan2(m[2, 1], m[2, 2])
        yaw = np.arctan2(m[1, 0], m[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = np.arctan2(-m[0, 1], m[1, 1])
    return float(roll), float(pitch), float(yaw)


def _f(v) -> str:
    return " ".join(f"{x:.9g}" for x in v)


def _collision(link: str) -> list[str]:
    """Collision elements for a link, in its own frame."""
    if link == "base_link":
        return ['<collision><origin xyz="0.02 0 0.07"/><geometry><box size="0.11 0.17 0.2"/></geometry></collision>']
    if link.startswith("hip_pitch_link"):
        return ['<collision><origin xyz="0.1 0 0" rpy="0 1.57079633 0"/>'
                '<geometry><cylinder radius="0.022" length="0.15"/></geometry></collision>']
    if link.startswith("knee_pitch_link"):
        return ['<collision><origin xyz="0.1 0 0" rpy="0 1.57079633 0"/>'
                '<geometry><cylinder radius="0.018" length="0.15"/></geometry></collision>']
    if link in C.FOOT_LINKS:
        x = C.SOLE_DEPTH_M - C.FOOT_SPHERE_RADIUS_M
        return [f'<collision name="{link}_{tag}"><origin xyz="{_f((x, y, 0.0))}"/>'
                f'<geometry><sphere radius="{C.FOOT_SPHERE_RADIUS_M}"/></geometry></collision>'
                for tag, y in (("toe", C.TOE_Y_M), ("heel", C.HEEL_Y_M))]
    return []


_DARK, _LIGHT = '<material name="dark"><color rgba="0.25 0.27 0.3 1"/></material>', \
    '<material name="light"><color rgba="0.78 0.8 0.83 1"/></material>'


def _visual(link: str) -> list[str]:
    """Visual-only shapes (MuJoCo discards them): the collision shapes plus hips, soles and arms."""
    shapes = [c.replace("<collision", "<visual").replace("</collision>", f"{_LIGHT}</visual>")
              for c in _collision(link) if "sphere" not in c]
    if link.startswith("hip_yaw_link"):
        shapes.append(f'<visual><origin xyz="0 0 0.005"/><geometry><box size="0.05 0.06 0.05"/></geometry>{_DARK}</visual>')
    if link in C.FOOT_LINKS:
        mid = (C.TOE_Y_M + C.HEEL_Y_M) / 2
        length = C.TOE_Y_M - C.HEEL_Y_M + 2 * C.FOOT_SPHERE_RADIUS_M
        shapes.append(f'<visual><origin xyz="{_f((C.SOLE_DEPTH_M - 0.006, mid, 0.0))}"/>'
                      f'<geometry><box size="0.012 {length:.6g} 0.03"/></geometry>{_DARK}</visual>')
    if link.startswith(("shoulder_roll_link", "elbow_pitch_link")):
        shapes.append('<visual><origin xyz="0.055 0 0" rpy="0 1.57079633 0"/>'
                      f'<geometry><cylinder radius="0.015" length="0.11"/></geometry>{_LIGHT}</visual>')
    return shapes


def _link(name: str, rotor_inertia_kgm2: float) -> str:
    i = C.INERTIALS[name]
    ixx, ixy, ixz, iyy, iyz, izz = i.inertia
    if name in _ACTUATED_CHILDREN:  # a thin disk about the joint axis (the link frame's z)
        ixx, iyy, izz = ixx + rotor_inertia_kgm2 / 2, iyy + rotor_inertia_kgm2 / 2, izz + rotor_inertia_kgm2
    body = [f'  <link name="{name}">',
            f'    <inertial><origin xyz="{_f(i.com_m)}"/><mass value="{i.mass_kg:.9g}"/>'
            f'<inertia ixx="{ixx:.9g}" ixy="{ixy:.9g}" ixz="{ixz:.9g}" iyy="{iyy:.9g}" iyz="{iyz:.9g}" izz="{izz:.9g}"/>'
            '</inertial>']
    body += [f"    {c}" for c in _collision(name) + _visual(name)]
    body.append("  </link>")
    return "\n".join(body)


def _joint(j: C.JointSpec) -> str:
    if j.limit_rad is None:  # welded arm joint: fold the nominal angle into the origin
        rot = rpy_to_matrix(j.rpy) @ rpy_to_matrix((0.0, 0.0, C.ARM_POSE_RAD[j.name]))
        return (f'  <joint name="{j.name}" type="fixed"><parent link="{j.parent}"/><child link="{j.child}"/>'
                f'<origin xyz="{_f(j.xyz)}" rpy="{_f(matrix_to_rpy(rot))}"/></joint>')
    lo, hi = j.limit_rad
    return (f'  <joint name="{j.name}" type="revolute"><parent link="{j.parent}"/><child link="{j.child}"/>'
            f'<origin xyz="{_f(j.xyz)}" rpy="{_f(j.rpy)}"/><axis xyz="0 0 1"/>'
            f'<limit lower="{lo:.9g}" upper="{hi:.9g}" effort="{C.TORQUE_LIMIT_NM}" velocity="100"/>'
            f'<dynamics damping="{C.JOINT_DAMPING_NMS}"/></joint>')


_ACTUATED_CHILDREN = {j.child for j in C.JOINTS if j.limit_rad is not None}


def urdf_text(rotor_inertia_kgm2: float = 0.0) -> str:
    """The URDF. rotor_inertia_kgm2 > 0 folds a rotor inertia into each leg link about its joint
    axis, for simulators without joint armature (PyBullet)."""
    parts = ['<?xml version="1.0"?>',
             "<!-- Generated by footfall.robot.urdf from footfall/robot/constants.py; do not edit. -->",
             '<robot name="bruce">',
             # MuJoCo would otherwise fuse the root link into the world body; PyBullet ignores this tag.
             '  <mujoco><compiler fusestatic="false" discardvisual="true" balanceinertia="false"/></mujoco>']
    parts += [_link(name, rotor_inertia_kgm2) for name in C.INERTIALS]
    parts += [_joint(j) for j in C.JOINTS]
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


if __name__ == "__main__":
    C.URDF_PATH.write_text(urdf_text())
    print(f"wrote {C.URDF_PATH}")
