"""`footfall robot check`: a robot description against its model, in both simulators.

Two checks. The models: every body's mass, centre of mass and principal inertia and every driven
joint's axis, limits and origin (its child body's pose at the zero configuration) must agree
between MuJoCo's model and PyBullet's, which load the same model file (PyBullet through
robot/pybullet_model.py), and the description's limits must be the model's. The stance: the
robot, put down at its nominal pose and held there by its PD gains for 2 s, must stand in both.
Each disagreement is one line of `problems`.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import pybullet as pb
import torch

from footfall.controller.loop import Terminations, fallen
from footfall.robot.pybullet_model import source_urdf
from footfall.robot.spec import RobotSpec
from footfall.sim.backends import make_backend
from footfall.sim.mujoco_model import build_model
from footfall.sim.physics import PhysicsConfig
from footfall.sim.pybullet_backend import inertial_offset, reset_base_pose

REL_TOL = 1e-5  # the URDF text holds 9 significant digits
ABS_TOL = 1e-7
STAND_S = 2.0
MAX_SAG = 0.1  # of the nominal base height, after STAND_S
WEIGHT_TOL = 0.1  # feet carrying m g within this share


@dataclass
class Body:
    mass_kg: float
    com_m: np.ndarray  # in the body frame
    inertia_kgm2: np.ndarray  # principal moments, ascending
    pos_m: np.ndarray  # world frame at the zero configuration, base at the origin
    quat_wxyz: np.ndarray


@dataclass
class Hinge:
    axis: np.ndarray  # in the child body's frame
    limit_rad: tuple[float, float]
    child: str


@dataclass
class Model:
    bodies: dict[str, Body] = field(default_factory=dict)
    joints: dict[str, Hinge] = field(default_factory=dict)


def mujoco_model(robot: RobotSpec) -> Model:
    m = build_model(robot)
    d = mujoco.MjData(m)
    d.qpos[:7] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]  # the base at the origin, as PyBullet's
    mujoco.mj_kinematics(m, d)
    out = Model()
    for b in range(1, m.nbody):
        out.bodies[m.body(b).name] = Body(float(m.body_mass[b]), m.body_ipos[b].copy(), np.sort(m.body_inertia[b]),
                                          d.xpos[b].copy(), d.xquat[b].copy())
    for j in range(m.njnt):
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            out.joints[m.joint(j).name] = Hinge(m.jnt_axis[j].copy(), tuple(m.jnt_range[j]),
                                                m.body(m.jnt_bodyid[j]).name)
    return out


def pybullet_model(robot: RobotSpec) -> Model:
    c = pb.connect(pb.DIRECT)
    try:
        with tempfile.TemporaryDirectory(prefix="footfall-check-") as tmp:
            path = Path(tmp) / f"{robot.name}.urdf"
            path.write_text(source_urdf(robot))
            r = pb.loadURDF(str(path), flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        reset_base_pose(c, r, inertial_offset(c, r), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))
        out = Model()
        names = {-1: pb.getBodyInfo(r, physicsClientId=c)[0].decode()}
        for j in range(pb.getNumJoints(r, physicsClientId=c)):
            info = pb.getJointInfo(r, j, physicsClientId=c)
            names[j] = info[12].decode()
            if info[2] == pb.JOINT_REVOLUTE:
                # PyBullet gives the axis in the child's principal inertia frame: into the link frame
                inertial = pb.getDynamicsInfo(r, j, physicsClientId=c)[4]
                rot = np.array(pb.getMatrixFromQuaternion(inertial)).reshape(3, 3)
                out.joints[info[1].decode()] = Hinge(rot @ np.array(info[13]), (info[8], info[9]), names[j])
        for link, name in names.items():
            dyn = pb.getDynamicsInfo(r, link, physicsClientId=c)
            if link == -1:
                pos, quat = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)
            else:
                state = pb.getLinkState(r, link, computeForwardKinematics=True, physicsClientId=c)
                pos, quat = state[4], state[5]
            out.bodies[name] = Body(dyn[0], np.array(dyn[3]), np.sort(dyn[2]), np.array(pos),
                                    np.array([quat[3], quat[0], quat[1], quat[2]]))
        return out
    finally:
        pb.disconnect(c)


def _differs(a, b) -> bool:
    return not np.allclose(np.asarray(a, float), np.asarray(b, float), rtol=REL_TOL, atol=ABS_TOL)


def _same_rotation(q1: np.ndarray, q2: np.ndarray) -> bool:
    return abs(abs(float(np.dot(q1, q2))) - 1.0) < 1e-6


def compare_models(robot: RobotSpec, mj: Model, bullet: Model) -> list[str]:
    """What differs between the two simulators' models, and between the description and the model."""
    problems = []
    for name in sorted(mj.bodies.keys() ^ bullet.bodies.keys()):
        problems.append(f"body {name}: only in {'MuJoCo' if name in mj.bodies else 'PyBullet'}'s model")
    for name in sorted(mj.bodies.keys() & bullet.bodies.keys()):
        a, b = mj.bodies[name], bullet.bodies[name]
        for what, x, y in (("mass", a.mass_kg, b.mass_kg), ("centre of mass", a.com_m, b.com_m),
                           ("principal inertia", a.inertia_kgm2, b.inertia_kgm2), ("origin", a.pos_m, b.pos_m)):
            if _differs(x, y):
                problems.append(f"body {name}: {what} {np.round(x, 6)} in MuJoCo, {np.round(y, 6)} in PyBullet")
        if not _same_rotation(a.quat_wxyz, b.quat_wxyz):
            problems.append(f"body {name}: orientation {np.round(a.quat_wxyz, 4)} in MuJoCo, "
                            f"{np.round(b.quat_wxyz, 4)} in PyBullet")
    for joint in robot.joints:
        a, b = mj.joints.get(joint.name), bullet.joints.get(joint.name)
        if a is None or b is None:
            problems.append(f"joint {joint.name}: not a hinge in {'MuJoCo' if a is None else 'PyBullet'}'s model")
            continue
        if a.child != b.child:
            problems.append(f"joint {joint.name}: moves {a.child} in MuJoCo, {b.child} in PyBullet")
        if _differs(a.axis, b.axis):
            problems.append(f"joint {joint.name}: axis {np.round(a.axis, 6)} in MuJoCo, {np.round(b.axis, 6)} in PyBullet")
        for where, limit in (("MuJoCo", a.limit_rad), ("PyBullet", b.limit_rad)):
            if _differs(limit, joint.limit_rad):
                problems.append(f"joint {joint.name}: limits {np.round(limit, 6)} in {where}'s model, "
                                f"{joint.limit_rad} in the description")
    return problems


def stand(robot: RobotSpec, sim_name: str, seconds: float = STAND_S) -> tuple[dict, list[str]]:
    """Put the robot down at its nominal pose and hold it there under PD: what it did, what is wrong."""
    sim = make_backend(sim_name, robot, 1, 0.02, PhysicsConfig())
    ids = torch.tensor([0])
    sim.set_state(ids, torch.tensor([[0.0, 0.0, robot.nominal_base_height_m]]), torch.tensor([[1.0, 0, 0, 0]]),
                  torch.tensor([robot.nominal_pose_rad]))
    targets = torch.tensor([robot.nominal_pose_rad])
    fell_at = None
    terminations = Terminations().for_robot(robot)
    for k in range(int(round(seconds / sim.control_dt_s))):
        sim.step(targets)
        if fell_at is None and bool(fallen(sim.state(), terminations)[0]):
            fell_at = (k + 1) * sim.control_dt_s
    s = sim.state()
    if hasattr(sim, "close"):
        sim.close()
    height, weight = float(s.base_pos[0, 2]), float(s.foot_force_z.sum())
    feet = (s.foot_pos[0] - s.base_pos[0]).numpy()
    record = {"base_height_m": height, "feet_force_n": weight, "fell_at_s": fell_at,
              "feet_in_base_m": feet.round(4).tolist()}
    problems = []
    if fell_at is not None:
        problems.append(f"{sim_name}: fell after {fell_at:.2f} s standing at the nominal pose")
    if height < (1 - MAX_SAG) * robot.nominal_base_height_m:
        problems.append(f"{sim_name}: the base sank to {height:.3f} m (nominal_base_height_m "
                        f"{robot.nominal_base_height_m:g}): the gains cannot hold the pose, or the soles are not "
                        f"at the ground")
    expected = robot.total_mass_kg * 9.81
    if abs(weight - expected) > WEIGHT_TOL * expected:
        problems.append(f"{sim_name}: the feet carry {weight:.1f} N, not the robot's weight {expected:.1f} N "
                        f"(total_mass_kg {robot.total_mass_kg:g}, or the foot bodies or the sole are wrong)")
    return record, problems


def mass_problems(robot: RobotSpec, mj: Model) -> list[str]:
    model_mass = sum(b.mass_kg for b in mj.bodies.values())
    if abs(model_mass - robot.total_mass_kg) > 0.02 * robot.total_mass_kg:
        return [f"total_mass_kg {robot.total_mass_kg:g}: the model weighs {model_mass:.3f} kg"]
    return []


def check_robot(robot: RobotSpec) -> tuple[dict, list[str]]:
    """(what was measured, what is wrong) for a robot description."""
    mj, bullet = mujoco_model(robot), pybullet_model(robot)
    problems = compare_models(robot, mj, bullet) + mass_problems(robot, mj)
    record = {"robot": robot.name, "bodies": len(mj.bodies), "joints": robot.num_joints,
              "model_mass_kg": sum(b.mass_kg for b in mj.bodies.values())}
    for sim_name in ("mujoco", "pybullet"):
        record[sim_name], found = stand(robot, sim_name)
        problems += found
    return record, problems
