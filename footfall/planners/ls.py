"""LS planner: the paper's linear step rule plus a Raibert-like velocity regulator.

Paper (heading frame): x_step = clip(v_x T_d, +-l_max); y_step = v_y T_d when the swing foot leads
the lateral motion, else -sign(v_y) w_min; Delta = Kp (v^a_k - v^d) + Kd (v^a_k - v^a_{k-1}).

Our reading. Footholds are measured from the neutral point, the CoM's predicted position at
touchdown, not from the stance foot:

    c_td   = com_xy + R(heading) v^d T_d
    target = c_td + R(heading) [x_step / 2 + Delta_x,  s w_nominal / 2 + y_step + Delta_y]

with s = +1 for a left swing, -1 for a right one. Why:
- stance-referenced targets (stance + v^d T + Kp (v^a - v^d)) make a policy that lands on its
  targets walk at v_{k+1} = v^d + (Kp / T)(v_k - v^d): unstable for T < Kp, it stalls in place;
- c_td uses the command, not the measured velocity, so a slow gait does not plan short steps;
- x_step / 2: the CoM sits midway between consecutive footholds, which are then x_step apart;
- w_nominal: with v_y = 0 the paper's y_step is 0 for both feet, so it is an offset on top of a
  nominal lateral foothold.
Delta is clipped to +-max_offset_m per axis (0 with regulator=False). Last, the target is kept at
least w_min_m to the swing side of the stance foot (heading frame), so the feet never cross.

Kp cap (our addition). In a walker that lands on its targets, the neutral point feeds a speed
error back with gain -1/2 (the CoM lags the stance foot by half the last step) and Raibert's term
with +Kp/T_d: a constant error e becomes (Kp/T_d - 1/2) e, stable only for Kp < 1.5 T_d. With
Kp = 0.3 s that fails at T_d = 0.2 s, where any error with |Kp e| < max_offset_m persists (from
rest, a 0.5 m/s command settles at 0.70 or 0.28 m/s, as v^a comes from footholds or the CoM).
Kp is therefore capped at kp_max_steps * T_d (the foot moves no further than the error carries
the CoM in one step): loop gain <= 1/2, and the paper's gains hold unchanged for T_d >= 0.3 s.
kp_max_steps = math.inf gives the literal gains.

Known property: l_max bounds x_step, i.e. the foot's lead over the predicted CoM (l_max / 2), not
the CoM advance v^d T_d, so commands beyond l_max / T_d still give steps of v^d T_d.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from .base import PlannerInput, StepPlanner, from_heading_frame, swing_side, to_heading_frame


@dataclass
class LSConfig:
    l_max_m: float = 0.30  # maximum step length (paper)
    w_nominal_m: float = 0.14  # nominal lateral foot separation: BRUCE's feet at +-0.07 m
    w_min_m: float = 0.04  # minimum step width; paper leaves it open, BRUCE uses 0.04-0.25 m
    kp: tuple[float, float] = (0.3, 0.3)  # s, per heading-frame axis (paper)
    kd: tuple[float, float] = (0.1, 0.1)  # s (paper)
    regulator: bool = True  # add the Raibert-like offset Delta
    max_offset_m: float = 0.08  # bound on |Delta| per axis
    kp_max_steps: float = 1.0  # Kp used = min(Kp, kp_max_steps * T_d); see module docstring


def ls_step_offsets(
    cmd_vel: Tensor, step_duration_s: Tensor, swing_is_left: Tensor, cfg: LSConfig
) -> tuple[Tensor, Tensor]:
    """The paper's (x_step, y_step), each (N,), m, heading frame. cmd_vel (N, 2) m/s, T_d (N,) s."""
    vx, vy = cmd_vel[:, 0], cmd_vel[:, 1]
    x_step = torch.clamp(vx * step_duration_s, -cfg.l_max_m, cfg.l_max_m)
    # the swing foot leads the lateral motion: it takes the lateral step; v_y = 0 leads for both
    leads = ((vy >= 0) & swing_is_left) | ((vy <= 0) & ~swing_is_left)
    y_step = torch.where(leads, vy * step_duration_s, -torch.sign(vy) * cfg.w_min_m)
    return x_step, y_step


def raibert_offset(
    step_vel_h: Tensor,
    prev_step_vel_h: Tensor,
    cmd_vel: Tensor,
    cfg: LSConfig,
    step_duration_s: Tensor | None = None,
) -> Tensor:
    """Delta = Kp (v^a_k - v^d) + Kd (v^a_k - v^a_{k-1}), (N, 2) m, clipped to +-max_offset_m.

    All velocities (N, 2) m/s in the heading frame. Positive when too fast: the foot lands ahead
    of the neutral point, which decelerates the body (Raibert). With step_duration_s (N,) s, Kp
    is capped at kp_max_steps * T_d; without it the paper's gains are used as they are.
    """
    kp = step_vel_h.new_tensor(cfg.kp).expand_as(step_vel_h)
    kd = step_vel_h.new_tensor(cfg.kd)
    if step_duration_s is not None:
        kp = torch.minimum(kp, cfg.kp_max_steps * step_duration_s.unsqueeze(-1))
    delta = kp * (step_vel_h - cmd_vel) + kd * (step_vel_h - prev_step_vel_h)
    return torch.clamp(delta, -cfg.max_offset_m, cfg.max_offset_m)


def keep_feet_apart(
    target_xy: Tensor, stance_xy: Tensor, side: Tensor, heading: Tensor, w_min_m: float
) -> Tensor:
    """Move targets (N, 2) so that side * (target_y - stance_y) >= w_min_m in the heading frame.

    side (N,) is +1 for a left swing, -1 for a right one; only the lateral component changes.
    """
    rel = to_heading_frame(target_xy - stance_xy, heading)
    lateral = side * torch.clamp(side * rel[:, 1], min=w_min_m)
    rel = torch.stack([rel[:, 0], lateral], -1)
    return stance_xy + from_heading_frame(rel, heading)


class LinearStepPlanner(StepPlanner):
    """The paper's LS planner in the neutral-point reading above."""

    name = "ls"

    def __init__(self, cfg: LSConfig | None = None):
        self.cfg = cfg or LSConfig()

    def plan(self, inp: PlannerInput) -> Tensor:
        cfg, yaw, t_d = self.cfg, inp.heading, inp.step_duration_s
        side = swing_side(inp.swing_is_left, inp.com_pos)
        x_step, y_step = ls_step_offsets(inp.cmd_vel, t_d, inp.swing_is_left, cfg)
        if cfg.regulator:
            v_h = to_heading_frame(inp.step_vel, yaw)
            v_prev_h = to_heading_frame(inp.prev_step_vel, yaw)
            delta = raibert_offset(v_h, v_prev_h, inp.cmd_vel, cfg, t_d)
        else:
            delta = torch.zeros_like(inp.cmd_vel)
        c_td = inp.com_pos[:, :2] + from_heading_frame(inp.cmd_vel * t_d.unsqueeze(-1), yaw)
        offset_h = torch.stack(
            [x_step / 2 + delta[:, 0], side * cfg.w_nominal_m / 2 + y_step + delta[:, 1]], -1
        )
        target = c_td + from_heading_frame(offset_h, yaw)
        target = keep_feet_apart(target, inp.stance_foot_pos[:, :2], side, yaw, cfg.w_min_m)
        return torch.cat([target, yaw.unsqueeze(-1)], -1)
