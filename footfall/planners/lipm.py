"""LIPM baseline planner: the end-of-step capture point plus a periodic-gait offset.

The CoM follows x'' = omega^2 x about the stance foot, omega = sqrt(g / com_z) from the measured
CoM height. The swing target is the capture point at the end of the step, xi_end = p_stance +
x(T) + v(T) / omega, moved by the offset that makes the gait periodic with step length
L = |v_cmd| T and width W:

    b_x = L / (exp(omega T) - 1),   b_y = W / (exp(omega T) + 1)
    offset = R(theta) [-b_x, s b_y],   s = +1 left swing, -1 right swing

The baseline's commands are world-frame with the yaw following the velocity direction. Ours are in
the heading frame, so theta = heading + atan2(v_y, v_x) orients the offset, but the target heading
stays the commanded heading: we do not turn toward the velocity direction.
At a zero command the target is moved toward the position held (planners/hold.py, beyond the
paper). One safety rule: a target closer than min_foot_distance_m to the stance foot is pushed out to that
distance along the line from the stance foot (along the swing side if the two coincide).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from torch import Tensor

from footfall.geometry import from_heading_frame
from footfall.robot.scaling import LENGTH, described, require_resolved, scaled
from footfall.validation import POSITIVE

from .base import PlannerInput, StepPlanner, swing_side
from .hold import PositionHold, hold_correction


@dataclass
class LIPMConfig(PositionHold):
    gravity: float = 9.81  # m/s^2
    step_width_m: float | None = described("steps.nominal_width_m")  # W; MIT Humanoid 0.3 m, BRUCE's feet at +-0.07 m
    min_foot_distance_m: float | None = scaled(0.09, LENGTH)  # BRUCE's: the MIT Humanoid's 0.2 m x its width ratio
    min_com_height_m: float | None = scaled(0.05, LENGTH)  # floor on com_z so omega stays finite
    width_along_heading: bool = False
    """Where the step-width offset b_y points. False, the baseline's formula as written: rotated with
    b_x by theta, i.e. across the commanded velocity. The baseline's robot turns to face its
    velocity, so that is across its heading; ours keeps its heading, so walking backwards puts a
    left foot's width offset on its right, and walking sideways puts it along x. True: across the
    heading, on the swing foot's own side, with b_x along the velocity."""

    hold_lateral_gain: float | None = described("lipm_hold_lateral_gain")
    """The robot's: BRUCE's CoM swings over a narrow foot across the heading, so its hold steps
    beyond the anchor (-0.125; hold.py)."""
    hold_max_correction_m: float | None = scaled(0.05, LENGTH)
    """A capture point moves 3.5x its CoM's offset at T_d = 0.25 s: a 2 cm bound left 0.15 m of drift.
    Trained with 10 cm, LIPM is no steadier: its drifting checkpoints follow half of any correction
    (docs/notes/2026-12-18-lipm-stepping-in-place.md)."""

    DOMAINS: ClassVar = {"*": (POSITIVE,), **PositionHold.HOLD_DOMAINS}


def lipm_state_at(x0: Tensor, v0: Tensor, omega: Tensor, t: Tensor) -> tuple[Tensor, Tensor]:
    """Closed-form LIPM state after t: x0, v0 (N, D) m, m/s relative to the stance foot; omega
    (N,) 1/s; t (N,) s. Returns (x, v), each (N, D)."""
    w, wt = omega.unsqueeze(-1), (omega * t).unsqueeze(-1)
    ch, sh = torch.cosh(wt), torch.sinh(wt)
    return x0 * ch + v0 / w * sh, x0 * w * sh + v0 * ch


def capture_point_end_of_step(
    com_xy: Tensor, com_vel_xy: Tensor, stance_xy: Tensor, omega: Tensor, step_duration_s: Tensor
) -> Tensor:
    """(N, 2) capture point xi = p + x(T) + v(T) / omega at the end of the step, world, m."""
    x, v = lipm_state_at(com_xy - stance_xy, com_vel_xy, omega, step_duration_s)
    return stance_xy + x + v / omega.unsqueeze(-1)


def lipm_step_offsets(
    step_length_m: Tensor, step_width_m: float, omega: Tensor, step_duration_s: Tensor
) -> tuple[Tensor, Tensor]:
    """(b_x, b_y), each (N,) m: periodic-gait offsets of the target from the capture point."""
    growth = torch.exp(omega * step_duration_s)
    return step_length_m / (growth - 1), step_width_m / (growth + 1)


def push_out_min_distance(
    target_xy: Tensor, stance_xy: Tensor, fallback_dir: Tensor, min_distance_m: float
) -> Tensor:
    """Targets (N, 2) closer than min_distance_m to the stance foot, moved out to that distance
    along the stance-to-target line; fallback_dir (N, 2) (unit) where the two coincide."""
    rel = target_xy - stance_xy
    dist = rel.norm(dim=-1, keepdim=True)
    direction = torch.where(dist > 1e-9, rel / dist.clamp_min(1e-9), fallback_dir)
    pushed = stance_xy + direction * min_distance_m
    return torch.where(dist < min_distance_m, pushed, target_xy)


class LIPMPlanner(StepPlanner):
    """Capture-point footstep planner of the LIPM baseline, scaled to the robot."""

    name = "lipm"
    reading = "end-of-step capture point + periodic-gait offsets (Lee et al. 2024)"

    def __init__(self, cfg: LIPMConfig):
        require_resolved(cfg)
        self.cfg = cfg

    def plan(self, inp: PlannerInput) -> Tensor:
        cfg, yaw, t_d = self.cfg, inp.heading, inp.step_duration_s
        omega = torch.sqrt(cfg.gravity / inp.com_pos[:, 2].clamp_min(cfg.min_com_height_m))
        stance_xy = inp.stance_foot_pos[:, :2]
        xi_end = capture_point_end_of_step(
            inp.com_pos[:, :2], inp.base_lin_vel[:, :2], stance_xy, omega, t_d
        )
        b_x, b_y = lipm_step_offsets(inp.cmd_vel.norm(dim=-1) * t_d, cfg.step_width_m, omega, t_d)
        side = swing_side(inp.swing_is_left, inp.com_pos)
        theta = yaw + torch.atan2(inp.cmd_vel[:, 1], inp.cmd_vel[:, 0])  # atan2(0, 0) = 0
        zero = torch.zeros_like(b_x)
        if cfg.width_along_heading:
            offset = (from_heading_frame(torch.stack([-b_x, zero], -1), theta)
                      + from_heading_frame(torch.stack([zero, side * b_y], -1), yaw))
        else:
            offset = from_heading_frame(torch.stack([-b_x, side * b_y], -1), theta)
        target = xi_end + offset
        lateral = from_heading_frame(torch.stack([torch.zeros_like(side), side], -1), yaw)
        target = push_out_min_distance(target, stance_xy, lateral, cfg.min_foot_distance_m)
        if cfg.hold_position:  # measured on the footstep as pushed out: it sets where the feet stand
            target = hold_correction(target, stance_xy, inp.hold_anchor, cfg, yaw)
            target = push_out_min_distance(target, stance_xy, lateral, cfg.min_foot_distance_m)
        return torch.cat([target, yaw.unsqueeze(-1)], -1)

