"""Gap-aware footsteps: move a planned footstep off a gap onto the nearest solid ground in reach.

Wraps either planner. When a foot becomes the swing foot the controller passes a height map
(footfall.terrain.heightmap) in the PlannerInput. The planned footstep is kept if the whole foot
(heel to toe, plus a margin for the edge) stands on ground no lower than gap_depth_m below the
stance foot. Otherwise it slides along the heading, at the same lateral position, to the nearest
such place within l_max of the stance foot; if there is none, the robot steps in place beside its
stance foot. Lateral positions are the inner planner's, so the feet still never cross.
(The LIPM baseline's own rule smooths the map and searches in 2-D; one rule for both planners
keeps the comparison about the planners.)
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from footfall.robot import constants as C

from footfall.geometry import from_heading_frame, to_heading_frame

from .base import PlannerInput, StepPlanner


@dataclass(frozen=True)
class GapAwareConfig:
    gap_depth_m: float = 0.05  # ground this far below the stance foot counts as a hole
    toe_m: float = C.TOE_Y_M  # the foot reaches this far ahead of its sole point
    heel_m: float = -C.HEEL_Y_M  # and this far behind it
    edge_margin_m: float = 0.02  # clearance kept from a gap's edge
    l_max_m: float = 0.30  # reach: the paper's maximum step length
    search_step_m: float = 0.01


class GapAwarePlanner(StepPlanner):
    def __init__(self, inner: StepPlanner, cfg: GapAwareConfig | None = None):
        self.inner, self.cfg = inner, cfg or GapAwareConfig()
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
        foot = torch.arange(-(cfg.heel_m + cfg.edge_margin_m), cfg.toe_m + cfg.edge_margin_m + 1e-9, res / 2)
        reach = torch.arange(-cfg.l_max_m, cfg.l_max_m + 1e-9, cfg.search_step_m)
        # candidates (M, 1 + R): the planned x, then stance x + each offset in reach
        cand_x = torch.cat([target_h[:, :1], stance_h[:, :1] + reach], 1)
        px = cand_x[..., None] + foot  # (M, 1 + R, F) points along each candidate footprint
        py = target_h[:, 1, None, None].expand_as(px)
        world = from_heading_frame(torch.stack([px, py], -1).reshape(-1, 2), yaw.repeat_interleave(px[0].numel()))
        z = inp.height_map.lookup(world.reshape(m, -1, 2)).reshape(px.shape)
        floor = inp.stance_foot_pos[:, 2, None, None] - cfg.gap_depth_m
        solid = (z >= floor).all(-1)  # NaN (unseen) compares False: not solid
        if solid[:, 0].all():
            return target
        distance = (cand_x[:, 1:] - target_h[:, :1]).abs()
        distance = torch.where(solid[:, 1:], distance, torch.full_like(distance, float("inf")))
        best = distance.argmin(1)
        found = torch.isfinite(distance.gather(1, best[:, None]))[:, 0]
        moved_x = torch.where(found, cand_x[:, 1:].gather(1, best[:, None])[:, 0], stance_h[:, 0])
        new_x = torch.where(solid[:, 0], target_h[:, 0], moved_x)
        moved = from_heading_frame(torch.stack([new_x, target_h[:, 1]], -1), yaw)
        return torch.cat([moved, target[:, 2:]], -1)
