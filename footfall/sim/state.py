"""The record every simulator backend fills, and the only thing the controller reads."""

from __future__ import annotations

from dataclasses import dataclass

from torch import Tensor

RIGHT, LEFT = 0, 1  # foot index in (N, 2, ...) tensors


@dataclass
class RobotState:
    """Batched robot state; world frame unless noted, SI units. Shapes use N = number of robots.

    Feet are indexed [right, left]; a foot's position is its sole point under the ankle axis.
    """

    base_pos: Tensor  # (N, 3)
    base_quat: Tensor  # (N, 4) w, x, y, z
    base_lin_vel: Tensor  # (N, 3) world frame
    base_ang_vel: Tensor  # (N, 3) base frame
    joint_pos: Tensor  # (N, J) rad, J joints in the robot description's order
    joint_vel: Tensor  # (N, J) rad/s
    joint_torque: Tensor  # (N, J) N m, as applied (after clipping)
    foot_pos: Tensor  # (N, 2, 3)
    foot_yaw: Tensor  # (N, 2) rad
    foot_force_z: Tensor  # (N, 2) N, normal contact force on each foot
    com_pos: Tensor  # (N, 3) whole-robot centre of mass
    knee_height: Tensor  # (N, 2) m, height of the knee joints (fall detection)

    @property
    def foot_contact(self) -> Tensor:
        """(N, 2) bool: the foot carries load."""
        return self.foot_force_z > 1.0
