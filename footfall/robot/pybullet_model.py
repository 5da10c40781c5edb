"""The URDF PyBullet loads for a robot, from the robot's own model file: the file itself if it is
a URDF (its `locked_rad` joints made fixed at their angles), the MJCF prepared as for MuJoCo and
converted otherwise (robot/model_spec.py, robot/mjcf_to_urdf.py), with each driven joint's rotor
inertia folded into its child link.

PyBullet has no joint armature, and without it a light foot (BRUCE's: 2.4e-5 kg m^2 about the
ankle) makes an explicit PD unstable at any practical step. The rotor is added as a thin disk
about the joint axis: exact for the joint's own inertia, slightly more for the joints above it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from footfall.errors import RobotError
from footfall.robot.geometry import axis_angle_to_matrix, matrix_to_rpy, rpy_to_matrix
from footfall.robot.spec import RobotSpec

_INERTIA_KEYS = (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2), ("izz", 2, 2))


def _floats(text: str | None, default: str) -> np.ndarray:
    return np.array([float(x) for x in (text or default).split()])


def lock_urdf_joints(urdf: str, locked_rad: dict[str, float], source) -> str:
    """`urdf` with each joint of `locked_rad` fixed at its angle: the rotation about its axis folded
    into its origin."""
    if not locked_rad:
        return urdf
    root = ET.fromstring(urdf)
    joints = {joint.get("name"): joint for joint in root.iter("joint")}
    for name, angle in locked_rad.items():
        joint = joints[name]
        if joint.get("type") not in ("revolute", "continuous"):
            raise RobotError(f"{source}: locked_rad.{name}: only a revolute joint can be locked")
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        axis = joint.find("axis")
        n = _floats(None if axis is None else axis.get("xyz"), "1 0 0")
        rot = rpy_to_matrix(_floats(origin.get("rpy"), "0 0 0")) @ axis_angle_to_matrix(n / np.linalg.norm(n), angle)
        origin.set("rpy", " ".join(f"{x:.9g}" for x in matrix_to_rpy(rot)))
        joint.set("type", "fixed")
        for child in [c for c in joint if c.tag not in ("parent", "child", "origin")]:
            joint.remove(child)
    return ET.tostring(root, encoding="unicode")


def source_urdf(robot: RobotSpec) -> str:
    """The robot's model as URDF text."""
    if robot.model_path.suffix.lower() == ".urdf":
        return lock_urdf_joints(robot.model_path.read_text(), dict(robot.locked_rad), robot.model_path)
    from footfall.robot.mjcf_to_urdf import mjcf_to_urdf
    from footfall.robot.model_spec import model_spec

    return mjcf_to_urdf(model_spec(robot), robot.model_path)


def fold_rotor_inertia(urdf: str, armature_kgm2: dict[str, float]) -> str:
    """`urdf` with armature_kgm2[joint] added to each named joint's child link as a thin disk about
    the joint axis (a n n^T + a/2 (1 - n n^T), in the link's inertial frame)."""
    root = ET.fromstring(urdf)
    links = {link.get("name"): link for link in root.iter("link")}
    for joint in root.iter("joint"):
        a = armature_kgm2.get(joint.get("name"), 0.0)
        if a == 0.0:
            continue
        axis = joint.find("axis")
        n = _floats(None if axis is None else axis.get("xyz"), "1 0 0")
        inertial = links[joint.find("child").get("link")].find("inertial")
        origin = inertial.find("origin")
        n = rpy_to_matrix(_floats(None if origin is None else origin.get("rpy"), "0 0 0")).T @ (n / np.linalg.norm(n))
        disk = a * np.outer(n, n) + a / 2 * (np.eye(3) - np.outer(n, n))
        element = inertial.find("inertia")
        for key, r, c in _INERTIA_KEYS:
            element.set(key, f"{float(element.get(key)) + disk[r, c]:.9g}")
    return ET.tostring(root, encoding="unicode")


def pybullet_urdf(robot: RobotSpec) -> str:
    """What PyBullet loads for `robot`: its model with the description's rotor inertias folded in."""
    return fold_rotor_inertia(source_urdf(robot), dict(zip(robot.joint_names, robot.armature_kgm2)))
