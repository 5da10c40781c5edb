"""Position hold at a zero velocity command: beyond the paper, an option of both planners.

Neither planner closes a position loop. LS measures each footstep from the stance foot, so a
policy that lands b short of its targets walks b / T_d off a zero command (2.8 mm a step is
0.2 m in 18 s); LIPM's targets follow the CoM, so a slow creep of the CoM is planned for, not
corrected. With the hold on, the first footstep planned at a zero command fixes an anchor, the
midpoint of the stance foot and that footstep, and each later footstep is moved so that the
midpoint of the feet returns to the anchor, so a constant landing bias leaves a constant offset
instead of a drift. The correction is bounded per step (`max_correction_m`): a push moves the robot, and it
walks back to its anchor in small steps rather than one long one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from torch import Tensor

from footfall.validation import FRACTION, NON_NEGATIVE


@dataclass
class PositionHold:
    """The position-hold fields of a planner config (LSConfig and LIPMConfig derive from it)."""

    hold_position: bool = True
    """Hold the position at a zero command (beyond the paper; false: the paper's open loop)."""
    hold_gain: float = 0.5
    """g: the share of the feet's midpoint error that one step takes back (LS: 2 g of it)."""
    hold_max_correction_m: float = 0.02
    """Bound on the correction of one footstep, m (7x the per-step bias that fails the walking bar)."""

    HOLD_DOMAINS: ClassVar = {"hold_gain": (FRACTION,), "hold_max_correction_m": (NON_NEGATIVE,)}


def hold_correction(target_xy: Tensor, stance_xy: Tensor, anchor_xy: Tensor | None, gain: float,
                    max_correction_m: float) -> Tensor:
    """Targets (N, 2) moved by clip(2 g (anchor - (stance + target) / 2), max_correction_m) (norm);
    unchanged where the anchor (N, 2) is NaN (a moving command) or when there is none.

    The correction moves the foot toward the anchor, for LIPM too: a trained policy tracks its
    footsteps and its body follows its feet. (Moved the other way, as a point-foot pendulum would
    need, the shipped LIPM policy crept 0.057 m/s instead of 0.036 m/s without the hold.)"""
    if anchor_xy is None:
        return target_xy
    correction = 2.0 * gain * (anchor_xy - 0.5 * (stance_xy + target_xy))
    norm = correction.norm(dim=-1, keepdim=True)
    correction = correction * torch.clamp(max_correction_m / norm.clamp_min(1e-12), max=1.0)
    return torch.where(torch.isnan(anchor_xy), target_xy, target_xy + torch.nan_to_num(correction))


def update_anchor(anchor_xy: Tensor, cmd_vel: Tensor, stance_xy: Tensor, target_xy: Tensor) -> Tensor:
    """The anchors (N, 2) after a footstep was planned: kept at a zero command, set to the feet's
    midpoint at the first zero-command footstep, NaN while the command moves."""
    zero = (cmd_vel == 0).all(dim=-1, keepdim=True)
    first = torch.where(torch.isnan(anchor_xy), 0.5 * (stance_xy + target_xy), anchor_xy)
    return torch.where(zero, first, torch.full_like(anchor_xy, float("nan")))
