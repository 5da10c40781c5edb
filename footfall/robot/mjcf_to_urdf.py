"""An MJCF robot as URDF, for simulators that read URDF only (PyBullet): one source of truth, the
MJCF, prepared as for MuJoCo (robot/model_spec.py), compiled by MuJoCo (defaults, classes and
orientations resolved) and written back out.

What carries over: every body as a link (mass, centre of mass, principal inertia and its frame),
every hinge as a revolute joint (axis, limits, damping, friction, effort limit), other bodies
welded, and collision geoms that are primitives (box, sphere, cylinder, capsule). Visual-only
geoms are left out. An MJCF that a URDF cannot say is refused with a RobotError: a body with
several joints, a joint away from its body's origin, a slide or ball joint, a collision mesh.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from footfall.errors import RobotError
from footfall.robot.geometry import matrix_to_rpy
from footfall.robot.model_spec import compile_spec


def _f(v) -> str:
    return " ".join(f"{x:.9g}" for x in v)


def _rpy(quat_wxyz) -> tuple[float, float, float]:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat_wxyz, dtype=np.float64))
    return matrix_to_rpy(mat.reshape(3, 3))


def _origin(pos, quat) -> str:
    return f'<origin xyz="{_f(pos)}" rpy="{_f(_rpy(quat))}"/>'


def _geometry(m: mujoco.MjModel, g: int) -> str | None:
    size, kind = m.geom_size[g], m.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return f'<box size="{_f(2 * size)}"/>'
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return f'<sphere radius="{size[0]:.9g}"/>'
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return f'<cylinder radius="{size[0]:.9g}" length="{2 * size[1]:.9g}"/>'
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return f'<capsule radius="{size[0]:.9g}" length="{2 * size[1]:.9g}"/>'
    return None


def _link(m: mujoco.MjModel, b: int, source: Path) -> str:
    name = m.body(b).name
    lines = [f'  <link name="{name}">',
             f'    <inertial>{_origin(m.body_ipos[b], m.body_iquat[b])}<mass value="{m.body_mass[b]:.9g}"/>'
             f'<inertia ixx="{m.body_inertia[b][0]:.9g}" ixy="0" ixz="0" iyy="{m.body_inertia[b][1]:.9g}" iyz="0" '
             f'izz="{m.body_inertia[b][2]:.9g}"/></inertial>']
    for g in np.flatnonzero(m.geom_bodyid == b):
        if not (m.geom_contype[g] or m.geom_conaffinity[g]):
            continue  # visual only
        geometry = _geometry(m, g)
        if geometry is None:
            raise RobotError(f"{source}: body {name!r} collides with a {mujoco.mjtGeom(m.geom_type[g]).name[7:].lower()} "
                             f"geom; the URDF for PyBullet holds primitives only (box, sphere, cylinder, capsule)")
        lines.append(f'    <collision name="{m.geom(g).name or f"{name}_{g}"}">'
                     f'{_origin(m.geom_pos[g], m.geom_quat[g])}<geometry>{geometry}</geometry></collision>')
    lines.append("  </link>")
    return "\n".join(lines)


def _joint(m: mujoco.MjModel, b: int, source: Path) -> str:
    child, parent = m.body(b).name, m.body(m.body_parentid[b]).name
    joints = list(range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]))
    origin = _origin(m.body_pos[b], m.body_quat[b])
    if not joints:
        return f'  <joint name="{parent}_to_{child}" type="fixed"><parent link="{parent}"/><child link="{child}"/>{origin}</joint>'
    j = joints[0]
    if len(joints) > 1 or m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
        raise RobotError(f"{source}: body {child!r} has a joint a URDF cannot hold (one hinge per body)")
    if np.abs(m.jnt_pos[j]).max() > 1e-9:
        raise RobotError(f"{source}: joint {m.joint(j).name!r} is away from its body's origin; a URDF joint "
                         f"frame is its child's")
    lo, hi = m.jnt_range[j] if m.jnt_limited[j] else (-np.pi, np.pi)
    dof = m.jnt_dofadr[j]
    effort = m.jnt_actfrcrange[j][1] if m.jnt_actfrclimited[j] else 1e3
    return (f'  <joint name="{m.joint(j).name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'{origin}<axis xyz="{_f(m.jnt_axis[j])}"/>'
            f'<limit lower="{lo:.9g}" upper="{hi:.9g}" effort="{effort:.9g}" velocity="100"/>'
            f'<dynamics damping="{m.dof_damping[dof]:.9g}" friction="{m.dof_frictionloss[dof]:.9g}"/></joint>')


def mjcf_to_urdf(spec: mujoco.MjSpec, source: Path) -> str:
    """The URDF text of the robot in `spec`, read from the MJCF `source` (its root body is the URDF's
    root link)."""
    m = compile_spec(spec, source)
    roots = [b for b in range(1, m.nbody) if m.body_parentid[b] == 0]
    if len(roots) != 1:
        raise RobotError(f"{source}: needs one root body under the world, found {len(roots)}")
    parts = ['<?xml version="1.0"?>', f"<!-- Converted by footfall.robot.mjcf_to_urdf from {source.name}. -->",
             f'<robot name="{m.names[:m.names.index(0)].decode() or source.stem}">']
    parts += [_link(m, b, source) for b in range(1, m.nbody)]
    parts += [_joint(m, b, source) for b in range(1, m.nbody) if b not in roots]
    parts.append("</robot>")
    return "\n".join(parts) + "\n"
