"""The position hold at a zero command (planners/hold.py): a walker that lands with a constant bias
drifts without it and holds its place with it; moving commands are untouched."""

from __future__ import annotations

import pytest
import torch

from footfall.planners import LIPMConfig, LIPMPlanner, LSConfig, make_planner
from footfall.planners.hold import hold_correction, update_anchor

from test_planners import F64, make_input, t

BIAS_M = t(-0.004, 0.002)  # each touchdown 4 mm short of its target and 2 mm to the left


def biased_walk(cfg: LSConfig, steps: int = 80, cmd=(0.0, 0.0)) -> torch.Tensor:
    """A walker that goes where its feet go (its CoM midway between them, stability.py's kinematic
    model) and lands BIAS_M off each LS target, planned as the controller does (the anchor kept
    per hold.update_anchor). (steps, 2) midpoints of the feet."""
    planner = make_planner("ls", cfg)
    stance, swing = t([0.0, -0.07]), t([0.0, 0.07])
    left, anchor, mids = True, torch.full((1, 2), float("nan"), dtype=F64), []
    cmd_vel = t([list(cmd)])
    for _ in range(steps):
        inp = make_input(1, com_pos=torch.cat([(stance + swing) / 2, t(0.43)]).unsqueeze(0),
                         stance_foot_pos=torch.cat([stance, t(0.0)]).unsqueeze(0),
                         swing_is_left=torch.tensor([left]), cmd_vel=cmd_vel, hold_anchor=anchor)
        target = planner.plan(inp)[:, :2]
        anchor = update_anchor(anchor, cmd_vel, inp.stance_foot_pos[:, :2], target)
        swing, stance, left = stance, target[0] + BIAS_M, not left
        mids.append((stance + swing) / 2)
    return torch.stack(mids)


def test_a_landing_bias_drifts_without_the_hold_and_stays_put_with_it():
    open_loop = biased_walk(LSConfig(hold_position=False))
    held = biased_walk(LSConfig())
    # 4 mm a step, 80 steps: more than the walking bar's 0.2 m
    assert float(open_loop[-1, 0] - open_loop[0, 0]) == pytest.approx(79 * float(BIAS_M[0]), abs=1e-9)
    assert (held - held[0]).norm(dim=-1).max() < 0.005  # within the bias of where it began
    assert (held[-40:] - held[-1]).norm(dim=-1).max() < 1e-9  # and settled


def test_lipm_moves_its_pushed_out_footstep_by_the_same_correction():
    anchor = t([[0.03, 0.0]])
    inp = make_input(1, stance_foot_pos=t([[0.0, -0.07, 0.0]]), com_pos=t([[0.0, -0.02, 0.43]]))
    free = LIPMPlanner(LIPMConfig(hold_position=False)).plan(inp)[:, :2]
    inp.hold_anchor = anchor
    held = LIPMPlanner(LIPMConfig()).plan(inp)[:, :2]
    expected = hold_correction(free, inp.stance_foot_pos[:, :2], anchor, 0.5, 0.02)
    torch.testing.assert_close(held, expected)
    assert float((held - free).norm()) == pytest.approx(0.02) and held[0, 0] > free[0, 0]  # 2 cm at most, toward it


def test_the_hold_leaves_a_moving_command_alone():
    for cmd in ((0.5, 0.0), (0.0, 0.2)):
        assert torch.equal(biased_walk(LSConfig(hold_position=False), 20, cmd), biased_walk(LSConfig(), 20, cmd))


def test_the_correction_is_two_g_times_the_midpoint_error_bounded_per_step():
    stance, target = t([[0.0, -0.07]]), t([[0.0, 0.07]])
    anchor = t([[0.005, 0.0]])  # the feet's midpoint is 5 mm behind the anchor
    moved = hold_correction(target, stance, anchor, gain=0.5, max_correction_m=0.02)
    assert torch.allclose(moved, t([[0.005, 0.07]]))  # deadbeat at g = 0.5
    far = hold_correction(target, stance, t([[0.3, 0.0]]), gain=0.5, max_correction_m=0.02)
    assert torch.allclose(far, t([[0.02, 0.07]]))  # a push away: 2 cm back per step, not 30
    none = hold_correction(target, stance, t([[float("nan"), float("nan")]]), 0.5, 0.02)
    assert torch.equal(none, target)


def test_the_anchor_is_set_at_the_first_zero_command_step_kept_then_dropped_when_moving():
    nan = float("nan")
    stance, target = t([[0.1, -0.07]]), t([[0.1, 0.07]])
    first = update_anchor(t([[nan, nan]]), t([[0.0, 0.0]]), stance, target)
    assert torch.allclose(first, t([[0.1, 0.0]]))
    kept = update_anchor(first, t([[0.0, 0.0]]), stance + 1.0, target + 1.0)
    assert torch.equal(kept, first)
    assert update_anchor(first, t([[0.3, 0.0]]), stance, target).isnan().all()
