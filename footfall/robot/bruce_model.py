"""BRUCE's model tables: kinematic tree, inertias and joint limits, the source of
`footfall/robots/bruce/bruce.urdf` (written by `footfall/robot/urdf.py`). What the task needs
beyond the model (gains, sole, nominal pose, mirror map) is in `footfall/robots/bruce/robot.toml`.

Numbers are read from Westwood Robotics' published model (v0.0.3 URDF, v0.0.5 controller
macros) and the BRUCE data sheet; the model file itself is our own.

Frames follow the Westwood URDF: every joint turns about its local z axis, legs hang straight
down at zero angles; in the base frame hip yaw is +z, hip roll +x, hip pitch / knee / ankle -y.
The arms are welded at their nominal pose (the paper's policy drives the legs only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


HALF_PI = math.pi / 2


@dataclass(frozen=True)
class Inertial:
    mass_kg: float
    com_m: tuple[float, float, float]
    # ixx, ixy, ixz, iyy, iyz, izz about the CoM in the link frame, kg m^2
    inertia: tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class JointSpec:
    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    limit_rad: tuple[float, float] | None  # None: welded (arms)


# Link inertials (v0.0.3 URDF).
INERTIALS: dict[str, Inertial] = {
    "base_link": Inertial(1.31688922, (0.02259605, -0.00011305, 0.06140054),
                          (0.0133543, -3.36e-6, 0.00182725, 0.01023631, -1.163e-5, 0.005471)),
    "hip_yaw_link_r": Inertial(0.63756264, (2.71e-6, -0.00024824, 0.00522427),
                               (0.00048541, 1.12e-6, 1.74e-6, 0.00161689, -7.02e-6, 0.00152129)),
    "hip_roll_link_r": Inertial(0.05, (-1.51e-7, 0.0, 6.88e-6), (1e-5, 0, 0, 1e-5, 0, 1e-5)),
    "hip_pitch_link_r": Inertial(0.72848988, (0.14071429, -0.0086817, 0.00167429),
                                 (0.00050614, -0.00065644, 0.00019343, 0.01792426, 1.68e-6, 0.01819732)),
    "knee_pitch_link_r": Inertial(0.09566544, (0.07293079, 0.01746447, 0.00216432),
                                  (0.00010962, 5.276e-5, 1.568e-5, 0.00101941, -6.68e-6, 0.00108317)),
    "ankle_pitch_link_r": Inertial(0.02762647, (0.0120775, 0.0019746, 0.00029511),
                                   (2.043e-5, 2.87e-6, -3e-8, 6.2e-6, -2.4e-7, 2.588e-5)),
    "hip_yaw_link_l": Inertial(0.63738621, (0.0, -0.00020849, 0.00528032),
                               (0.0004852, 0.0, -1.6e-7, 0.0016181, -7.5e-6, 0.00152105)),
    "hip_roll_link_l": Inertial(0.05, (-1.51e-7, 0.0, 6.88e-6), (1e-5, 0, 0, 1e-5, 0, 1e-5)),
    "hip_pitch_link_l": Inertial(0.72062828, (0.1424467, -0.00832054, 0.00049317),
                                 (0.00048935, -0.00066556, -0.0001932, 0.01792901, 3.2e-7, 0.01819268)),
    "knee_pitch_link_l": Inertial(0.09526543, (0.07309957, 0.01781024, -0.00219767),
                                  (0.00010799, 5.259e-5, -1.742e-5, 0.00101705, 6.07e-6, 0.0010792)),
    "ankle_pitch_link_l": Inertial(0.02748291, (0.01233982, 0.00253004, -0.00030441),
                                   (2.042e-5, 2.91e-6, 3e-8, 6.27e-6, 2.4e-7, 2.602e-5)),
    "shoulder_pitch_link_r": Inertial(0.04931686, (0.0, -0.00038323, -0.01413682),
                                      (2.507e-5, 0, 0, 2.403e-5, 1.8e-7, 8.32e-6)),
    "shoulder_roll_link_r": Inertial(0.024, (0.05709386, -0.00419463, 0.00093738),
                                     (7.75e-6, -6.9e-6, 2.62e-6, 0.00012556, -1.1e-7, 0.00012619)),
    "elbow_pitch_link_r": Inertial(0.05244037, (0.02178843, 0.0, 0.0003604),
                                   (7.53e-6, 0, 1.8e-7, 7.261e-5, 0, 7.103e-5)),
    "shoulder_pitch_link_l": Inertial(0.04931686, (0.0, 0.00038323, -0.01413682),
                                      (2.507e-5, 0, 0, 2.403e-5, -1.8e-7, 8.32e-6)),
    "shoulder_roll_link_l": Inertial(0.03136525, (0.05709387, 0.00419463, 0.00094155),
                                     (1.013e-5, 9.02e-6, 3.42e-6, 0.00016409, 1.5e-7, 0.00016491)),
    "elbow_pitch_link_l": Inertial(0.05244037, (0.02178843, 0.0, 0.0003604),
                                   (7.53e-6, 0, 1.8e-7, 7.261e-5, 0, 7.103e-5)),
}
HIP_YAW = (-HALF_PI, HALF_PI)
HIP_ROLL = (-math.pi / 4, math.pi / 4)
HIP_PITCH = (-0.40, 2.50)
KNEE = (-2.50, 0.25)
ANKLE = (-1.50, 1.50)


def _leg(side: str, y: float, roll_rpy: tuple[float, float, float]) -> list[JointSpec]:
    s = side
    return [
        JointSpec(f"hip_yaw_{s}", "base_link", f"hip_yaw_link_{s}", (HIP_OFFSET_M[s][0], y, HIP_OFFSET_M[s][2]),
                  (0.0, 0.0, -HALF_PI), HIP_YAW),
        JointSpec(f"hip_roll_{s}", f"hip_yaw_link_{s}", f"hip_roll_link_{s}", (0, 0, 0), roll_rpy, HIP_ROLL),
        JointSpec(f"hip_pitch_{s}", f"hip_roll_link_{s}", f"hip_pitch_link_{s}", (0, 0, 0),
                  (HALF_PI, 0.0, 0.0), HIP_PITCH),
        JointSpec(f"knee_pitch_{s}", f"hip_pitch_link_{s}", f"knee_pitch_link_{s}", (0.204949408, 0, 0),
                  (0, 0, 0), KNEE),
        JointSpec(f"ankle_pitch_{s}", f"knee_pitch_link_{s}", f"ankle_pitch_link_{s}", (0.199880614, 0, 0),
                  (0, 0, 0), ANKLE),
    ]


def _arm(side: str, y: float, pitch_rpy, roll_rpy, elbow_xyz, elbow_rpy) -> list[JointSpec]:
    s = side
    return [
        JointSpec(f"shoulder_pitch_{s}", "base_link", f"shoulder_pitch_link_{s}", (0.029216, y, 0.152985),
                  pitch_rpy, None),
        JointSpec(f"shoulder_roll_{s}", f"shoulder_pitch_link_{s}", f"shoulder_roll_link_{s}", (0, 0, 0),
                  roll_rpy, None),
        JointSpec(f"elbow_pitch_{s}", f"shoulder_roll_link_{s}", f"elbow_pitch_link_{s}", elbow_xyz,
                  elbow_rpy, None),
    ]


HIP_OFFSET_M = {"r": (0.029216, -0.075855745, -0.039765), "l": (0.029216, 0.075855745, -0.039765)}
"""Hip centres (the hip yaw joint origins; roll and pitch axes meet there) in the base frame."""

JOINTS: list[JointSpec] = (
    _leg("r", -0.075855745, (-HALF_PI, HALF_PI, 0.0))
    + _leg("l", 0.075855745, (HALF_PI, HALF_PI, math.pi))
    + _arm("r", -0.12375, (HALF_PI, -HALF_PI, 0.0), (HALF_PI, -HALF_PI, 0.0), (0.1146, -0.005, 0.005),
           (HALF_PI, 0.0, 0.0))
    + _arm("l", 0.12375, (-HALF_PI, HALF_PI, 0.0), (HALF_PI, -HALF_PI, 0.0), (0.1146, 0.005, 0.005),
           (-HALF_PI, 0.0, 0.0))
)

# Arms welded at the nominal pose (shoulder pitch, shoulder roll, elbow).
ARM_POSE_RAD = {
    "shoulder_pitch_r": -0.7, "shoulder_roll_r": 1.3, "elbow_pitch_r": 2.0,
    "shoulder_pitch_l": 0.7, "shoulder_roll_l": -1.3, "elbow_pitch_l": -2.0,
}

JOINT_DAMPING_NMS = 0.002  # Gazebo's joint damping
