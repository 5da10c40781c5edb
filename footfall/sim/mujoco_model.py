"""Builds the MuJoCo model of a robot from its model file (URDF or MJCF) and its description.

The model file is read as it is (robot/model_spec.py: visual meshes that are absent dropped,
locked joints welded, the file's own actuators, sensors and keyframes left out); `mujoco.MjSpec`
adds what the task needs beyond the file: the free joint, the ground (a plane or a terrain height
field), rotor inertia, PD position actuators (torque clipped to each joint's limit), sole sites
and foot touch sensors.
"""

from __future__ import annotations

import mujoco
import numpy as np

from footfall.robot.model_spec import compile_spec, model_spec
from footfall.robot.spec import RobotSpec
from footfall.sim.physics import PhysicsConfig
from footfall.terrain import Terrain

# Collision filter: robot geoms touch the ground only (no self-collision, as in PyBullet's default).
_ROBOT_CONTYPE, _ROBOT_CONAFFINITY = 2, 1
_GROUND_CONTYPE, _GROUND_CONAFFINITY = 1, 2


SOLE_SITES = ("sole_r", "sole_l")  # right, left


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


def _load(robot: RobotSpec) -> mujoco.MjSpec:
    """The model file as an MjSpec without a free joint, actuators, sensors or keyframes of its own."""
    spec = model_spec(robot)
    for joint in spec.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            spec.delete(joint)
    return spec


def build_spec(robot: RobotSpec, cfg: PhysicsConfig = PhysicsConfig(), terrain: Terrain | None = None) -> mujoco.MjSpec:
    cfg = cfg.for_robot(robot)
    spec = _load(robot)
    spec.option.timestep = cfg.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.iterations = cfg.solver_iterations
    spec.option.ls_iterations = cfg.ls_iterations

    base = spec.body(robot.base_body)
    base.add_freejoint().name = "root"
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:  # a model's visual-only geoms stay so
            geom.contype, geom.conaffinity = _ROBOT_CONTYPE, _ROBOT_CONAFFINITY

    _add_ground(spec, cfg, terrain)

    for joint, kp, kd, armature in zip(robot.joints, cfg.kp_nm_per_rad, cfg.kd_nms_per_rad, cfg.armature_kgm2):
        name = joint.name
        spec.joint(name).armature = armature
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
        act.forcerange = [-joint.torque_limit_nm, joint.torque_limit_nm]

    sole = robot.sole
    for link, site_name in zip(robot.foot_bodies, SOLE_SITES):
        body = spec.body(link)
        point = body.add_site()
        point.name = site_name
        point.pos = list(sole.point_m)
        # Touch volume around the sole, toe to heel; the sensor sums normal forces inside it.
        zone = body.add_site()
        zone.name = site_name + "_zone"
        zone.type = mujoco.mjtGeom.mjGEOM_BOX
        zone.pos = list(sole.vector(sole.depth_m - 0.006, (sole.toe_m - sole.heel_m) / 2))
        zone.quat = _sole_quat(sole)
        # half-sizes along the sole's forward, left and up: its length plus 15 mm, its width, 12 mm
        zone.size = [(sole.toe_m + sole.heel_m) / 2 + 0.015, sole.width_m / 2, 0.012]
        touch = spec.add_sensor()
        touch.name = site_name + "_touch"
        touch.type = mujoco.mjtSensor.mjSENS_TOUCH
        touch.objtype = mujoco.mjtObj.mjOBJ_SITE
        touch.objname = zone.name

    key = spec.add_key()
    key.name = "home"
    model = compile_spec(spec, robot.model_path)
    key.qpos = home_qpos(robot, model)
    return spec


def _sole_quat(sole) -> np.ndarray:
    """The sole's frame (x forward, y left, z up) in the foot body's frame."""
    up = -np.asarray(sole.down)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([sole.forward, sole.left, up]).ravel())
    return quat


def home_qpos(robot: RobotSpec, model: mujoco.MjModel) -> np.ndarray:
    """Nominal standing configuration with the soles on flat ground."""
    qpos = model.qpos0.copy()
    qpos[:7] = [0.0, 0.0, robot.nominal_base_height_m, 1.0, 0.0, 0.0, 0.0]
    for name, q in zip(robot.joint_names, robot.nominal_pose_rad):
        qpos[model.joint(name).qposadr[0]] = q
    return qpos


def build_model(robot: RobotSpec, cfg: PhysicsConfig = PhysicsConfig(), terrain: Terrain | None = None) -> mujoco.MjModel:
    return build_spec(robot, cfg, terrain).compile()
