"""Builds the MuJoCo model of BRUCE from the shared URDF.

`mujoco.MjSpec` adds what a URDF cannot say: the free joint, the ground (a plane or a terrain
height field), rotor inertia, PD
position actuators (torque clipped to the BEAR limit), sole sites and foot touch sensors.
"""

from __future__ import annotations

import mujoco
import numpy as np

from footfall.robot import constants as C
from footfall.sim.physics import PhysicsConfig
from footfall.terrain import Terrain

# Collision filter: robot geoms touch the ground only (no self-collision, as in PyBullet's default).
_ROBOT_CONTYPE, _ROBOT_CONAFFINITY = 2, 1
_GROUND_CONTYPE, _GROUND_CONAFFINITY = 1, 2


def site_name(foot_link: str) -> str:
    return foot_link.replace("ankle_pitch_link", "sole")


GROUND_GROUP = 3  # geom group of the ground: height-map rays see only it


def _add_ground(spec: mujoco.MjSpec, cfg: PhysicsConfig, terrain: Terrain | None) -> None:
    """A plane, or the terrain's height field (MuJoCo: rows along y, heights = pos_z + data size_z)."""
    floor = spec.worldbody.add_geom()
    floor.name = "floor"
    floor.friction = [cfg.ground_friction, 0.005, 0.0001]
    floor.contype, floor.conaffinity = _GROUND_CONTYPE, _GROUND_CONAFFINITY
    floor.group = GROUND_GROUP
    if terrain is None:
        floor.type = mujoco.mjtGeom.mjGEOM_PLANE
        floor.size = [0, 0, 0.05]
        return
    h = terrain.heights_m
    low, span = float(h.min()), max(float(h.max() - h.min()), 1e-6)
    field = spec.add_hfield()
    field.name = "terrain"
    field.nrow, field.ncol = h.shape
    sx, sy = terrain.size_xy_m
    field.size = [sx / 2, sy / 2, span, 0.1]
    field.userdata = ((h - low) / span).ravel().tolist()
    floor.type = mujoco.mjtGeom.mjGEOM_HFIELD
    floor.hfieldname = "terrain"
    floor.pos = [*terrain.center_xy, low]
    # MuJoCo's native CCD (GJK/EPA) tilts the contact normals of the feet on the field's prisms:
    # on flat cells of a field with any relief the shipped LS policy drifted 0.6 m sideways in 3 s
    # (0.6 m/s commanded, none on a plane or a field without relief). libccd's MPR does not.
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_NATIVECCD


def build_spec(cfg: PhysicsConfig = PhysicsConfig(), terrain: Terrain | None = None) -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(C.URDF_PATH))
    spec.option.timestep = cfg.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.iterations = cfg.solver_iterations
    spec.option.ls_iterations = cfg.ls_iterations

    base = spec.body("base_link")
    base.add_freejoint().name = "root"
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = _ROBOT_CONTYPE, _ROBOT_CONAFFINITY

    _add_ground(spec, cfg, terrain)

    for name, kp, kd in zip(C.LEG_JOINTS, cfg.kp_nm_per_rad, cfg.kd_nms_per_rad):
        spec.joint(name).armature = cfg.armature_kgm2
        act = spec.add_actuator()
        act.name = name
        act.target = name
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        # tau = kp (q_des - q) - kd qdot, clipped; kd is integrated implicitly by implicitfast.
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = kp
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm[:3] = [0.0, -kp, -kd]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-C.TORQUE_LIMIT_NM, C.TORQUE_LIMIT_NM]

    for link in C.FOOT_LINKS:
        body = spec.body(link)
        sole = body.add_site()
        sole.name = site_name(link)
        sole.pos = list(C.SOLE_POINT_M)
        # Touch volume around both contact spheres; the sensor sums normal forces inside it.
        zone = body.add_site()
        zone.name = site_name(link) + "_zone"
        zone.type = mujoco.mjtGeom.mjGEOM_BOX
        zone.pos = [C.SOLE_DEPTH_M - 0.006, (C.TOE_Y_M + C.HEEL_Y_M) / 2, 0.0]
        zone.size = [0.012, (C.TOE_Y_M - C.HEEL_Y_M) / 2 + 0.015, 0.02]
        touch = spec.add_sensor()
        touch.name = site_name(link) + "_touch"
        touch.type = mujoco.mjtSensor.mjSENS_TOUCH
        touch.objtype = mujoco.mjtObj.mjOBJ_SITE
        touch.objname = zone.name

    key = spec.add_key()
    key.name = "home"
    model = spec.compile()
    key.qpos = home_qpos(model)
    return spec


def home_qpos(model: mujoco.MjModel) -> np.ndarray:
    """Nominal standing configuration with the soles on flat ground."""
    qpos = model.qpos0.copy()
    qpos[:7] = [0.0, 0.0, C.NOMINAL_BASE_HEIGHT_M, 1.0, 0.0, 0.0, 0.0]
    for name, q in zip(C.LEG_JOINTS, C.NOMINAL_POSE_RAD):
        qpos[model.joint(name).qposadr[0]] = q
    return qpos


def build_model(cfg: PhysicsConfig = PhysicsConfig(), terrain: Terrain | None = None) -> mujoco.MjModel:
    return build_spec(cfg, terrain).compile()
