"""The policy's observation, defined once: layout, size, noise and metadata all come from `TERMS`.

Adapted from the LIPM baseline (Lee et al. 2024) to BRUCE, plus the paper's step-duration
command. Frames: world for base velocity and the velocity command (as the baseline), base frame
for angular velocity, gravity, feet and step targets.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from footfall.controller.controller import FootstepController
from footfall.geometry import quat_rotate_inverse, wrap_angle, yaw_of
from footfall.geometry import from_heading_frame
from footfall.sim.state import LEFT, RIGHT, RobotState


@dataclass(frozen=True)
class ObsTerm:
    name: str
    dim: int
    noise: float  # half-width of the uniform training noise, in the term's units


TERMS: tuple[ObsTerm, ...] = (
    ObsTerm("base_height", 1, 0.05),
    ObsTerm("base_lin_vel_world", 3, 0.05),
    ObsTerm("base_heading", 1, 0.01),
    ObsTerm("base_ang_vel", 3, 0.05),
    ObsTerm("projected_gravity", 3, 0.05),
    ObsTerm("right_foot", 4, 0.01),
    ObsTerm("left_foot", 4, 0.01),
    ObsTerm("right_step_target", 4, 0.05),
    ObsTerm("left_step_target", 4, 0.05),
    ObsTerm("velocity_command", 3, 0.1),
    ObsTerm("step_duration_command", 1, 0.0),
    ObsTerm("phase_sin_cos", 2, 0.0),
    ObsTerm("joint_pos", 10, 0.05),
    ObsTerm("joint_vel", 10, 0.5),
)
OBS_DIM = sum(t.dim for t in TERMS)
LAYOUT_ID = "footfall-obs-v1:" + ",".join(f"{t.name}:{t.dim}" for t in TERMS)


def noise_scale(device: str | torch.device = "cpu") -> Tensor:
    """(OBS_DIM,) uniform noise half-widths in layout order."""
    return torch.cat([torch.full((t.dim,), t.noise, device=device) for t in TERMS])


def projected_gravity(base_quat: Tensor) -> Tensor:
    g = torch.zeros_like(base_quat[:, 1:])
    g[:, 2] = -1.0
    return quat_rotate_inverse(base_quat, g)


def _in_base(state: RobotState, points: Tensor) -> Tensor:
    return quat_rotate_inverse(state.base_quat, points - state.base_pos)


def observation_terms(state: RobotState, ctrl: FootstepController) -> dict[str, Tensor]:
    """Each term of TERMS by name, (N, dim)."""
    yaw = yaw_of(state.base_quat)
    feet = [torch.cat([_in_base(state, state.foot_pos[:, f]), wrap_angle(state.foot_yaw[:, f] - yaw)[:, None]], -1)
            for f in (RIGHT, LEFT)]
    targets = []
    for f in (RIGHT, LEFT):
        on_ground = torch.cat([ctrl.targets[:, f, :2], torch.zeros_like(yaw)[:, None]], -1)
        targets.append(torch.cat([_in_base(state, on_ground), wrap_angle(ctrl.targets[:, f, 2] - yaw)[:, None]], -1))
    cmd_world = from_heading_frame(ctrl.cmd_vel, ctrl.heading)
    two_pi_phase = 2 * torch.pi * ctrl.phase
    parts = {
        "base_height": state.base_pos[:, 2:3],
        "base_lin_vel_world": state.base_lin_vel,
        "base_heading": yaw[:, None],
        "base_ang_vel": state.base_ang_vel,
        "projected_gravity": projected_gravity(state.base_quat),
        "right_foot": feet[RIGHT],
        "left_foot": feet[LEFT],
        "right_step_target": targets[RIGHT],
        "left_step_target": targets[LEFT],
        "velocity_command": torch.cat([cmd_world, torch.zeros_like(yaw)[:, None]], -1),
        "step_duration_command": ctrl.step_duration_s[:, None],
        "phase_sin_cos": torch.stack([torch.sin(two_pi_phase), torch.cos(two_pi_phase)], -1),
        "joint_pos": state.joint_pos,
        "joint_vel": state.joint_vel,
    }
    return parts


def observe(state: RobotState, ctrl: FootstepController) -> Tensor:
    """(N, OBS_DIM) noise-free observation, in the order of TERMS."""
    parts = observation_terms(state, ctrl)
    return torch.cat([parts[t.name] for t in TERMS], -1)
