"""The robot's model file as a `mujoco.MjSpec`, the start of both simulators' models (MuJoCo's
directly, PyBullet's through robot/mjcf_to_urdf.py for an MJCF): the file as it is, `<include>`s
followed by MuJoCo's parser, without its own actuators, sensors and keyframes (the task adds its
own: sim/mujoco_model.py), with

- the visual-only mesh geoms (contype and conaffinity 0) whose mesh files are absent dropped, and
  the meshes no geom uses any more: a third-party model loads without its visual meshes, and its
  physics is unchanged. A collision mesh whose file is absent is an error naming it;
- each joint of `locked_rad` welded at its angle: the joint deleted, its body turned about the
  joint's axis to that angle;
- a joint that is neither driven nor locked refused: it would hang loose.

A `robot` here is a `RobotSpec` (robot/spec.py), known by the attributes it reads: its model file,
its driven joints and its locked ones.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

from footfall.errors import RobotError


def _mesh_file(spec: mujoco.MjSpec, mesh) -> Path | None:
    """The file a mesh asset is read from (None for a mesh given by its vertices)."""
    if not mesh.file:
        return None
    return Path(spec.modelfiledir) / spec.meshdir / mesh.file


def drop_absent_visual_meshes(spec: mujoco.MjSpec, source: Path) -> None:
    absent = {m.name or Path(m.file).stem: _mesh_file(spec, m) for m in spec.meshes}
    absent = {name: file for name, file in absent.items() if file is not None and not file.is_file()}
    for geom in list(spec.geoms):
        if geom.type != mujoco.mjtGeom.mjGEOM_MESH or geom.meshname not in absent:
            continue
        if geom.contype or geom.conaffinity:
            raise RobotError(f"{source}: collision mesh {geom.meshname!r}: its file {absent[geom.meshname]} "
                             f"does not exist")
        spec.delete(geom)
    used = {g.meshname for g in spec.geoms if g.type == mujoco.mjtGeom.mjGEOM_MESH}
    for mesh in list(spec.meshes):
        if (mesh.name or Path(mesh.file).stem) in absent and (mesh.name or Path(mesh.file).stem) not in used:
            spec.delete(mesh)


def _body_quat(spec: mujoco.MjSpec, body) -> np.ndarray:
    if body.alt.type == mujoco.mjtOrientation.mjORIENTATION_QUAT:
        q = np.array(body.quat, dtype=np.float64)
    else:
        q = np.array(spec.resolve_orientation(spec.compiler.degree, spec.compiler.eulerseq, body.alt))
    return q / np.linalg.norm(q)


def lock_joint(spec: mujoco.MjSpec, name: str, angle_rad: float, source: Path) -> None:
    """Weld hinge `name` at `angle_rad` (its qpos): the body keeps the pose the joint gave it there."""
    joint = spec.joint(name)
    body = joint.parent
    if joint.type != mujoco.mjtJoint.mjJNT_HINGE or len(body.joints) != 1:
        raise RobotError(f"{source}: locked_rad.{name}: only a hinge that is its body's one joint can be locked")
    ref = joint.ref * (math.pi / 180 if spec.compiler.degree else 1.0)
    axis = np.array(joint.axis, dtype=np.float64)
    axis /= np.linalg.norm(axis)
    turn = np.zeros(4)
    mujoco.mju_axisAngle2Quat(turn, axis, angle_rad - ref)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, turn)
    pivot = np.array(joint.pos, dtype=np.float64)  # in the body's frame
    shift = pivot - rot.reshape(3, 3) @ pivot  # the body origin moves when the pivot is off it
    q0 = _body_quat(spec, body)
    shift_parent = np.zeros(3)
    mujoco.mju_rotVecQuat(shift_parent, shift, q0)
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, q0, turn)
    body.pos = np.array(body.pos) + shift_parent
    body.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
    body.quat = quat
    spec.delete(joint)


def model_spec(robot) -> mujoco.MjSpec:
    """The robot's model file as an MjSpec, ready for a simulator (module docstring)."""
    source = robot.model_path
    try:
        spec = mujoco.MjSpec.from_file(str(source))
    except ValueError as err:
        raise RobotError(f"{source}: MuJoCo cannot read it ({err})") from None
    for element in [*spec.actuators, *spec.sensors, *spec.keys]:
        spec.delete(element)
    spec.compiler.fusestatic = False  # a body per link in both simulators (a URDF's default fuses welded ones)
    drop_absent_visual_meshes(spec, source)
    for name, angle in robot.locked_rad:
        lock_joint(spec, name, angle, source)
    driven = set(robot.joint_names)
    for joint in spec.joints:
        if joint.type != mujoco.mjtJoint.mjJNT_FREE and joint.name not in driven:
            raise RobotError(f"{source}: joint {joint.name!r} is neither driven ([[joints]]) nor locked "
                             f"(locked_rad): it would hang loose")
    return spec


def compile_spec(spec: mujoco.MjSpec, source: Path) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as err:
        raise RobotError(f"{source}: MuJoCo cannot compile it ({err})") from None
