"""Reward terms: the LIPM baseline's formulas (Lee et al. 2024) with the paper's Table 1 weights.

Every term has one signature, `(r: RewardInputs) -> Tensor (N,)`, and is logged under its name.
The task multiplies each by its weight and the policy period (the termination penalty excepted).
Helpers as the baseline: sigma = 0.25, negsqrd_exp(x, a) = exp(-(x/a)^2 / sigma).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import torch
from torch import Tensor

from footfall.controller.controller import FootstepController
from footfall.controller.observations import projected_gravity
from footfall.geometry import wrap_angle, yaw_of
from footfall.geometry import from_heading_frame
from footfall.robot.spec import RobotSpec
from footfall.sim.state import LEFT, RIGHT, RobotState
from footfall.task.config import RewardParams

SIGMA = 0.25


@dataclass
class RewardInputs:
    state: RobotState
    ctrl: FootstepController
    actions: Tensor  # (N, J) a_t
    prev_actions: Tensor  # (N, J) a_{t-1}
    prev_prev_actions: Tensor  # (N, J) a_{t-2}
    dt_s: float  # policy period
    action_scale_rad: float  # rad per action unit
    params: RewardParams = field(default_factory=RewardParams)


def _negsqrd_exp(x: Tensor, a: float = 1.0) -> Tensor:
    return torch.exp(-((x / a) ** 2) / SIGMA)


def _neg_exp(x: Tensor, a: float = 1.0) -> Tensor:
    return torch.exp(-(x / a) / SIGMA)


@functools.lru_cache(maxsize=8)
def _joint_range(robot: RobotSpec) -> tuple[Tensor, Tensor]:
    """(middle, half-width) of each joint's range, rad."""
    lower = torch.tensor([j.limit_rad[0] for j in robot.joints])
    upper = torch.tensor([j.limit_rad[1] for j in robot.joints])
    return (lower + upper) / 2, (upper - lower) / 2


@functools.lru_cache(maxsize=8)
def _lateral_joints(robot: RobotSpec) -> list[int]:
    """The joints whose angle changes sign in the mirror image: hip yaw and roll (and ankle roll)."""
    return [k for k, sign in enumerate(robot.mirror_sign) if sign < 0]


def joint_torques(r: RewardInputs) -> Tensor:
    return -(r.state.joint_torque ** 2).sum(-1)


def joint_torque_limits(r: RewardInputs) -> Tensor:
    soft = torch.tensor([r.params.torque_soft_limit * t for t in r.ctrl.robot.torque_limit_nm],
                        device=r.state.joint_torque.device)
    return -torch.clamp(r.state.joint_torque.abs() - soft, min=0.0).sum(-1)


def joint_velocity(r: RewardInputs) -> Tensor:
    return -(r.state.joint_vel ** 2).sum(-1)


def joint_limits(r: RewardInputs) -> Tensor:
    q = r.state.joint_pos
    mid, half = (x.to(q.device) for x in _joint_range(r.ctrl.robot))
    return -torch.clamp((q - mid).abs() - r.params.joint_soft_limit * half, min=0.0).sum(-1)


# Smoothness is measured on the joint set-point offsets in rad (action x action scale), the action
# as the robot sees it, so that the paper's weights do not depend on our action scale. It divides by
# `params.smoothness_period_s` squared, not by our policy period: the baseline's code divides by
# (dt * decimation)^2 with its dt already the policy period, (0.1 s)^2.
def action_smoothness_1(r: RewardInputs) -> Tensor:
    d = r.action_scale_rad * (r.actions - r.prev_actions)
    return -(d ** 2).sum(-1) / r.params.smoothness_period_s ** 2


def action_smoothness_2(r: RewardInputs) -> Tensor:
    d = r.action_scale_rad * (r.actions - 2 * r.prev_actions + r.prev_prev_actions)
    return -(d ** 2).sum(-1) / r.params.smoothness_period_s ** 2


def base_roll_pitch_velocity(r: RewardInputs) -> Tensor:
    return -(r.state.base_ang_vel[:, :2] ** 2).sum(-1)


def base_height(r: RewardInputs) -> Tensor:
    return _negsqrd_exp(r.params.base_height_target_m - r.state.base_pos[:, 2])


def base_tilting(r: RewardInputs) -> Tensor:
    g_xy = torch.linalg.norm(projected_gravity(r.state.base_quat)[:, :2], dim=-1)
    return _negsqrd_exp(g_xy, r.params.tilt_scale)


def base_heading(r: RewardInputs) -> Tensor:
    # We command a heading (zero yaw rate) instead of facing the velocity direction as the baseline.
    err = wrap_angle(r.ctrl.heading - yaw_of(r.state.base_quat)).abs()
    return _neg_exp(err, r.params.heading_error_scale_rad)


def velocity_tracking(r: RewardInputs) -> Tensor:
    cmd = from_heading_frame(r.ctrl.cmd_vel, r.ctrl.heading)
    err = cmd - r.state.base_lin_vel[:, :2]
    return _negsqrd_exp(err / (r.params.velocity_error_scale_mps + cmd.abs())).sum(-1)


def hip_joint_regularization(r: RewardInputs) -> Tensor:
    return _negsqrd_exp(r.state.joint_pos[:, _lateral_joints(r.ctrl.robot)]).mean(-1)


def contact_schedule(r: RewardInputs) -> Tensor:
    """+ for the scheduled foot on the ground, scaled by how close the stance foot is to its target."""
    contact = r.state.foot_contact.float()
    s = torch.sin(2 * math.pi * r.ctrl.phase)
    smooth_square = s / torch.sqrt(s ** 2 + r.params.contact_phase_smoothing ** 2)  # > 0 in right stance
    distance = r.ctrl.stance_target_distance(r.state)
    if r.params.footstep_yaw_m_per_rad > 0:  # off by default: the baseline's distance alone
        distance = distance + r.params.footstep_yaw_m_per_rad * r.ctrl.stance_target_yaw_error(r.state)
    near = r.params.contact_peak * _neg_exp(distance, r.params.footstep_error_scale_m)
    return (contact[:, RIGHT] - contact[:, LEFT]) * smooth_square * near


TERMS = {
    "joint_torques": joint_torques,
    "joint_torque_limits": joint_torque_limits,
    "joint_velocity": joint_velocity,
    "joint_limits": joint_limits,
    "action_smoothness_1": action_smoothness_1,
    "action_smoothness_2": action_smoothness_2,
    "base_roll_pitch_velocity": base_roll_pitch_velocity,
    "base_height": base_height,
    "base_tilting": base_tilting,
    "base_heading": base_heading,
    "velocity_tracking": velocity_tracking,
    "hip_joint_regularization": hip_joint_regularization,
    "contact_schedule": contact_schedule,
}
