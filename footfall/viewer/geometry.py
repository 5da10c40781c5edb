"""The robot's geometry as triangle meshes, posed from a `RobotState`.

A kinematic copy of the robot's MuJoCo model (the one training builds, so every geom the
simulation collides with is here, and visual geoms where the model has them) is posed from the
state with `mj_kinematics`; each geom becomes one mesh in its own frame and a world pose per frame.
Works for any backend: only `RobotState` is read.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from footfall.robot.spec import RobotSpec
from footfall.sim.mujoco_model import build_model
from footfall.sim.state import RobotState

_RINGS, _SEGMENTS = 8, 16  # per hemisphere, around the axis


def _revolved(profile: list[tuple[float, float]], segments: int = _SEGMENTS) -> tuple[np.ndarray, np.ndarray]:
    """A closed surface of revolution about z from (radius, z) points, first and last on the axis."""
    angles = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    verts = [(0.0, 0.0, profile[0][1])]
    for r, z in profile[1:-1]:
        verts += [(r * np.cos(a), r * np.sin(a), z) for a in angles]
    verts.append((0.0, 0.0, profile[-1][1]))
    faces, rings = [], len(profile) - 2
    for s in range(segments):
        t = (s + 1) % segments
        faces.append((0, 1 + t, 1 + s))
        for k in range(rings - 1):
            a, b = 1 + k * segments, 1 + (k + 1) * segments
            faces += [(a + s, a + t, b + t), (a + s, b + t, b + s)]
        last = 1 + (rings - 1) * segments
        faces.append((len(verts) - 1, last + s, last + t))
    return np.array(verts, np.float32), np.array(faces, np.int32)


def capsule(radius_m: float, half_length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """A capsule along z (MuJoCo's): hemispheres of radius_m at +-half_length_m; a sphere at 0."""
    polar = np.linspace(np.pi, 0.0, 2 * _RINGS + 1)  # from the bottom pole to the top
    profile = [(radius_m * np.sin(p), radius_m * np.cos(p) + (half_length_m if p < np.pi / 2 else -half_length_m))
               for p in polar]
    if half_length_m > 0:  # both rings of the equator, one per hemisphere
        profile.insert(_RINGS + 1, (radius_m, half_length_m))
    return _revolved(profile)


def cylinder(radius_m: float, half_length_m: float) -> tuple[np.ndarray, np.ndarray]:
    return _revolved([(0.0, -half_length_m), (radius_m, -half_length_m), (radius_m, half_length_m),
                      (0.0, half_length_m)])


def box(half_extents_m) -> tuple[np.ndarray, np.ndarray]:
    hx, hy, hz = half_extents_m
    verts = np.array([(x, y, z) for x in (-hx, hx) for y in (-hy, hy) for z in (-hz, hz)], np.float32)
    faces = np.array([(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
                      (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)], np.int32)
    return verts, faces


def geom_mesh(model: mujoco.MjModel, g: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Geom g as (vertices (V, 3) m, faces (F, 3)) in its own frame; None for a type not drawn."""
    kind, size = model.geom_type[g], model.geom_size[g]
    t = mujoco.mjtGeom
    if kind == t.mjGEOM_BOX:
        return box(size)
    if kind == t.mjGEOM_SPHERE:
        return capsule(size[0], 0.0)
    if kind == t.mjGEOM_CAPSULE:
        return capsule(size[0], size[1])
    if kind == t.mjGEOM_CYLINDER:
        return cylinder(size[0], size[1])
    if kind == t.mjGEOM_ELLIPSOID:
        verts, faces = capsule(1.0, 0.0)
        return verts * size.astype(np.float32), faces
    if kind == t.mjGEOM_MESH:
        m = model.geom_dataid[g]
        v0, nv = model.mesh_vertadr[m], model.mesh_vertnum[m]
        f0, nf = model.mesh_faceadr[m], model.mesh_facenum[m]
        return model.mesh_vert[v0:v0 + nv].astype(np.float32), model.mesh_face[f0:f0 + nf].astype(np.int32)
    return None


@dataclass
class GeomPart:
    name: str
    vertices: np.ndarray
    faces: np.ndarray
    rgba: tuple[float, float, float, float]


class RobotPoser:
    """The robot's geoms and their world poses for a state."""

    def __init__(self, robot: RobotSpec):
        self.model = build_model(robot)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._qpos_adr = np.array([m.joint(j).qposadr[0] for j in robot.joint_names])
        self.geoms, self.parts = [], []
        for g in range(m.ngeom):
            if m.geom_bodyid[g] == 0 or m.geom_rgba[g, 3] == 0:  # the ground; invisible geoms
                continue
            mesh = geom_mesh(m, g)
            if mesh is None:
                continue
            self.geoms.append(g)
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
            self.parts.append(GeomPart(name, *mesh, tuple(float(c) for c in m.geom_rgba[g])))

    def poses(self, state: RobotState, row: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Per drawn geom: positions (G, 3) m and orientations (G, 4) w-x-y-z, world frame."""
        d = self.data
        d.qpos[:3] = state.base_pos[row].numpy()
        d.qpos[3:7] = state.base_quat[row].numpy()
        d.qpos[self._qpos_adr] = state.joint_pos[row].numpy()
        mujoco.mj_kinematics(self.model, d)
        quats = np.empty((len(self.geoms), 4))
        for k, g in enumerate(self.geoms):
            mujoco.mju_mat2Quat(quats[k], d.geom_xmat[g])
        return d.geom_xpos[self.geoms].copy(), quats
