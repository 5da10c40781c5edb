"""Position hold at a zero velocity command: beyond the paper, an option of both planners.

Neither planner closes a position loop. LS measures each footstep from the stance foot, so a
policy that lands b short of its targets walks b / T_d off a zero command (2.8 mm a step is
0.2 m in 18 s); LIPM's targets follow the CoM, so a slow creep of the CoM is planned for, not
corrected. With the hold on, the first footstep planned at a zero command fixes an anchor, the
midpoint of the stance foot and that footstep, and each later footstep is moved so that the
midpoint of the feet returns to the anchor, so a constant landing bias leaves a constant offset
instead of a drift. The correction is bounded per step (`max_correction_m`): a push moves the robot, and it
walks back to its anchor in small steps rather than one long one.

Along the heading the foot moves toward the anchor and the body follows it: BRUCE's long foot lets a
trained policy carry its CoM over where it lands. Across the heading its foot is narrow and it moves
as a pendulum over it, so a capture-point planner (LIPM), whose targets follow the CoM, needs the
other sign there: stepping beyond the CoM's offset from the anchor sends it back (`hold_lateral_gain`
< 0). With the same sign on both axes the LIPM policy shipped before (trained without a hold) held
its place along the heading and drifted 0.6 m sideways in 20 s; with -0.125 across it held within
2 cm at every step duration.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from torch import Tensor

from footfall.geometry import from_heading_frame
from footfall.robot.scaling import LENGTH, FromRobot, scaled
from footfall.validation import FRACTION, NON_NEGATIVE, within


@dataclass
class PositionHold(FromRobot):
    """The position-hold fields of a planner config (LSConfig and LIPMConfig derive from it); a
    planner config fills in its robot's values with `for_robot` (robot/scaling.py)."""

    hold_position: bool = True
    """Hold the position at a zero command (beyond the paper; false: the paper's open loop)."""
    hold_gain: float = 0.5
    """g: the share of the feet's midpoint error along the heading that one step takes back (2 g of it)."""
    hold_lateral_gain: float = 0.5
    """The same across the heading; < 0 steps away from the anchor, as a pendulum needs (LIPM)."""
    hold_max_correction_m: float | None = scaled(0.02, LENGTH)
    """Bound on the correction of one footstep, m (7x the per-step bias that fails the walking bar)."""

    HOLD_DOMAINS: ClassVar = {"hold_gain": (FRACTION,), "hold_lateral_gain": (within(-1, 1),),
                              "hold_max_correction_m": (NON_NEGATIVE,)}


def hold_correction(target_xy: Tensor, stance_xy: Tensor, anchor_xy: Tensor | None, hold: PositionHold,
                    heading: Tensor) -> Tensor:
    """Targets (N, 2) moved by 2 (g e_along, g_lateral e_across), e the anchor (N, 2) less the
    midpoint of the stance foot and the target in the heading frame (heading (N,) rad), its norm
    clipped at hold.hold_max_correction_m; unchanged where the anchor is NaN (a moving command) or
    when there is none."""
    if anchor_xy is None:
        return target_xy
    error = 2.0 * (anchor_xy - 0.5 * (stance_xy + target_xy))
    across = from_heading_frame(torch.stack([torch.zeros_like(heading), torch.ones_like(heading)], -1), heading)
    # the gain along the heading on all of it, the difference on its part across (exactly 0 for LS)
    correction = (hold.hold_gain * error
                  + (hold.hold_lateral_gain - hold.hold_gain) * (error * across).sum(-1, keepdim=True) * across)
    norm = correction.norm(dim=-1, keepdim=True)
    correction = correction * torch.clamp(hold.hold_max_correction_m / norm.clamp_min(1e-12), max=1.0)
    return torch.where(torch.isnan(anchor_xy), target_xy, target_xy + torch.nan_to_num(correction))


def update_anchor(anchor_xy: Tensor, cmd_vel: Tensor, stance_xy: Tensor, target_xy: Tensor) -> Tensor:
    """The anchors (N, 2) after a footstep was planned: kept at a zero command, set to the feet's
    midpoint at the first zero-command footstep, NaN while the command moves."""
    zero = (cmd_vel == 0).all(dim=-1, keepdim=True)
    first = torch.where(torch.isnan(anchor_xy), 0.5 * (stance_xy + target_xy), anchor_xy)
    return torch.where(zero, first, torch.full_like(anchor_xy, float("nan")))
