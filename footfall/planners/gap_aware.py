"""Gap-aware footsteps: move a planned footstep off a gap, onto solid ground in reach.

Wraps either planner. When a foot becomes the swing foot the controller passes a height map
(footfall.terrain.heightmap) in the PlannerInput. A footstep is solid if the whole foot (heel to
toe, plus a margin at each end for the edge) stands on ground no lower than gap_depth_m below the
stance foot. A planned footstep that is solid is kept. Otherwise it slides along the heading, at
the same lateral position, in the direction of travel:
  1. across the gap, if a normal step (at most l_max_m from the stance foot) gets there;
  2. else up to the gap: the last solid place before it, the toe at the edge (the approach step,
     which leaves the next step the whole gap to span), if that still makes `min_progress_m`;
  3. else across with the full reach (`reach_m`): the crossing step from the edge;
  4. else the solid place nearest the stance foot, back from the edge if the stance foot overhangs
     it, or beside the stance foot if there is none (stepping in place rather than into a gap).
Lateral positions are the inner planner's, so the feet still never cross.

What a step spans, in BRUCE's numbers (another robot's are its description's: `for_robot`): steps
are measured ankle to ankle, the foot reaches toe_m ahead of the ankle and heel_m behind (8.5 cm),
so a step of length l leaves l - 0.085 m between the stance toe and the swing heel. The paper's
"gaps up to the 30 cm maximum step" reads its step as that span: reach_m = 0.30 + 0.085 = 0.385 m,
which is also BRUCE's straight-leg stride in double support at its nominal hip height
(2 sqrt(0.405^2 - 0.356^2) = 0.385 m). The widest gap one crossing step spans is
reach_m - 0.085 - 2 edge_margin_m: 0.26 m at the default 2 cm margins (a 2 cm map places an edge
to within a cell, so a smaller margin lets a toe or heel hang over it).
(The LIPM baseline's own rule smooths the map and searches in 2-D; one rule for both planners
keeps the comparison about the planners.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from torch import Tensor

from footfall.robot.scaling import LENGTH, FromRobot, described, require_resolved, scaled
from footfall.validation import NON_NEGATIVE, POSITIVE

from footfall.geometry import from_heading_frame, to_heading_frame

from .base import PlannerInput, StepPlanner


@dataclass(frozen=True)
class GapAwareConfig(FromRobot):
    gap_depth_m: float | None = scaled(0.05, LENGTH)  # ground this far below the stance foot counts as a hole
    # The robot description's foot and steps (BRUCE: toe 0.05 m, heel 0.035 m, l_max 0.30 m, reach 0.385 m).
    toe_m: float | None = described("sole.toe_m")  # the foot reaches this far ahead of its sole point
    heel_m: float | None = described("sole.heel_m")  # and this far behind it
    edge_margin_m: float = 0.02  # clearance kept from a gap's edge at each end of the foot: the map's resolution
    l_max_m: float | None = described("steps.l_max_m")  # a normal step: the longest step, ankle to ankle
    reach_m: float | None = described("steps.reach_m")  # the crossing step: the span the foot clears (module docstring)
    min_progress_m: float | None = scaled(0.03, LENGTH)  # an approach step shorter than this is not worth taking
    search_step_m: float = 0.01  # as fine as the map

    DOMAINS: ClassVar = {"gap_depth_m": (POSITIVE,), "toe_m": (NON_NEGATIVE,), "heel_m": (NON_NEGATIVE,),
                         "edge_margin_m": (NON_NEGATIVE,), "l_max_m": (POSITIVE,), "reach_m": (POSITIVE,),
                         "min_progress_m": (NON_NEGATIVE,), "search_step_m": (POSITIVE,)}


class GapAwarePlanner(StepPlanner):
    def __init__(self, inner: StepPlanner, cfg: GapAwareConfig):
        require_resolved(cfg)
        self.inner, self.cfg = inner, cfg
        self.name = inner.name
        self.reading = inner.reading

    def plan(self, inp: PlannerInput) -> Tensor:
        target = self.inner.plan(inp)
        if inp.height_map is None:
            return target
        cfg, yaw = self.cfg, inp.heading
        m = target.shape[0]
        stance_h = to_heading_frame(inp.stance_foot_pos[:, :2], yaw)
        target_h = to_heading_frame(target[:, :2], yaw)
        res = inp.height_map.cfg.resolution_m
        foot = torch.arange(-(cfg.heel_m + cfg.edge_margin_m), cfg.toe_m + cfg.edge_margin_m + 1e-9, res / 2,
                            device=target.device)
        # candidates along the direction of travel, u m from the stance foot: (M, R)
        ahead = torch.where(target_h[:, 0] >= stance_h[:, 0], 1.0, -1.0)
        u = torch.arange(-cfg.l_max_m, cfg.reach_m + 1e-9, cfg.search_step_m, device=target.device).expand(m, -1)
        u_planned = (target_h[:, :1] - stance_h[:, :1]).abs()
        cand_x = torch.cat([target_h[:, :1], stance_h[:, :1] + ahead[:, None] * u], 1)  # the planned x first
        px = cand_x[..., None] + foot  # (M, 1 + R, F) points along each candidate footprint
        py = target_h[:, 1, None, None].expand_as(px)
        world = from_heading_frame(torch.stack([px, py], -1).reshape(-1, 2), yaw.repeat_interleave(px[0].numel()))
        z = inp.height_map.lookup(world.reshape(m, -1, 2)).reshape(px.shape)
        floor = inp.stance_foot_pos[:, 2, None, None] - cfg.gap_depth_m
        solid = (z >= floor).all(-1)  # NaN (unseen) compares False: not solid
        if solid[:, 0].all():
            return target
        inf = torch.full_like(u, float("inf"))
        beyond = torch.where(solid[:, 1:] & (u >= u_planned), u, inf).min(1).values  # first solid past the plan
        before = torch.where(solid[:, 1:] & (u <= u_planned) & (u >= cfg.min_progress_m), u, -inf).max(1).values
        # nearest solid place to the stance foot, back from an edge it overhangs if need be
        near = torch.where(solid[:, 1:] & (u.abs() <= cfg.l_max_m), u.abs(), inf)
        nearest = torch.where(torch.isfinite(near.min(1).values), u.gather(1, near.argmin(1, keepdim=True))[:, 0],
                              torch.zeros_like(beyond))
        chosen = torch.where(beyond <= cfg.l_max_m, beyond,
                             torch.where(torch.isfinite(before), before,
                                         torch.where(torch.isfinite(beyond), beyond, nearest)))
        new_x = torch.where(solid[:, 0], target_h[:, 0], stance_h[:, 0] + ahead * chosen)
        moved = from_heading_frame(torch.stack([new_x, target_h[:, 1]], -1), yaw)
        return torch.cat([moved, target[:, 2:]], -1)
