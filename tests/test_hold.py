"""The position hold at a zero command (planners/hold.py): a walker that lands with a constant bias
drifts without it and holds its place with it; moving commands are untouched."""

from __future__ import annotations

import pytest
import torch

from footfall.planners import LIPMConfig, LIPMPlanner, LSConfig, make_planner
from footfall.planners.hold import PositionHold, hold_correction, update_anchor
from footfall.planners.lipm import lipm_state_at

from conftest import bruce_lipm, bruce_ls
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
    open_loop = biased_walk(bruce_ls(hold_position=False))
    held = biased_walk(bruce_ls())
    # 4 mm a step, 80 steps: more than the walking bar's 0.2 m
    assert float(open_loop[-1, 0] - open_loop[0, 0]) == pytest.approx(79 * float(BIAS_M[0]), abs=1e-9)
    assert (held - held[0]).norm(dim=-1).max() < 0.005  # within the bias of where it began
    assert (held[-40:] - held[-1]).norm(dim=-1).max() < 1e-9  # and settled


def test_lipm_moves_its_pushed_out_footstep_by_the_same_correction():
    anchor = t([[0.03, 0.0]])
    inp = make_input(1, stance_foot_pos=t([[0.0, -0.07, 0.0]]), com_pos=t([[0.0, -0.02, 0.43]]))
    free = LIPMPlanner(bruce_lipm(hold_position=False)).plan(inp)[:, :2]
    inp.hold_anchor = anchor
    held = LIPMPlanner(bruce_lipm()).plan(inp)[:, :2]
    expected = hold_correction(free, inp.stance_foot_pos[:, :2], anchor, bruce_lipm(), inp.heading)
    torch.testing.assert_close(held, expected)
    assert float((held - free).norm()) <= 0.05 + 1e-9 and held[0, 0] > free[0, 0]  # 5 cm at most, toward it


def lipm_walk(cfg: LIPMConfig, bias_y_m: float, steps: int = 60) -> torch.Tensor:
    """A point-foot LIPM walker stepping in place: its CoM follows x'' = omega^2 x about the stance
    foot for T_d = 0.25 s, planned from its state at touchdown, and it lands bias_y_m to the left of
    each target. (steps,) lateral CoM positions at touchdown, m."""
    planner, t_d, z = LIPMPlanner(cfg), 0.25, 0.43
    omega = torch.tensor([(9.81 / z) ** 0.5], dtype=F64)
    stance, com, vel = t([[0.0, -0.07]]), t([[0.0, 0.0]]), t([[0.0, 0.0]])
    left, anchor, cmd, ys = True, torch.full((1, 2), float("nan"), dtype=F64), t([[0.0, 0.0]]), []
    for _ in range(steps):
        inp = make_input(1, com_pos=torch.cat([com, t([[z]])], -1), base_lin_vel=torch.cat([vel, t([[0.0]])], -1),
                         stance_foot_pos=torch.cat([stance, t([[0.0]])], -1), swing_is_left=torch.tensor([left]),
                         cmd_vel=cmd, hold_anchor=anchor)
        target = planner.plan(inp)[:, :2]
        anchor = update_anchor(anchor, cmd, stance, target)
        x, vel = lipm_state_at(com - stance, vel, omega, torch.tensor([t_d], dtype=F64))
        com, stance, left = stance + x, target + t([[0.0, bias_y_m]]), not left
        ys.append(float(com[0, 1]))
    return torch.tensor(ys)


def test_lipm_across_the_heading_holds_with_the_pendulum_sign_and_drifts_with_the_feet_sign():
    """Across the heading a capture point amplifies the CoM's offset by exp(omega T) each step: the
    hold must step beyond the offset (hold_lateral_gain < 0), and moving the foot toward the anchor,
    as along the heading, drives it away."""
    bias = 0.003  # 3 mm to the left at every touchdown
    open_loop = lipm_walk(bruce_lipm(hold_position=False), bias)
    held = lipm_walk(bruce_lipm(), bias)
    same_sign = lipm_walk(bruce_lipm(hold_lateral_gain=0.5), bias)
    assert abs(float(open_loop[-1])) > 0.2  # the walking bar's drift limit, in 15 s
    assert float((held[-20:] - held[-1]).abs().max()) < 1e-3  # settled: an offset (5 cm here), not a drift
    assert abs(float(held[-1])) < 0.1
    assert abs(float(same_sign[-1])) > abs(float(open_loop[-1]))


def test_the_hold_leaves_a_moving_command_alone():
    for cmd in ((0.5, 0.0), (0.0, 0.2)):
        assert torch.equal(biased_walk(bruce_ls(hold_position=False), 20, cmd), biased_walk(bruce_ls(), 20, cmd))


def test_the_correction_is_two_g_times_the_midpoint_error_bounded_per_step():
    stance, target = t([[0.0, -0.07]]), t([[0.0, 0.07]])
    anchor = t([[0.005, 0.0]])  # the feet's midpoint is 5 mm behind the anchor
    hold, heading = PositionHold(hold_gain=0.5, hold_max_correction_m=0.02), t([0.0])
    moved = hold_correction(target, stance, anchor, hold, heading)
    assert torch.allclose(moved, t([[0.005, 0.07]]))  # deadbeat at g = 0.5
    far = hold_correction(target, stance, t([[0.3, 0.0]]), hold, heading)
    assert torch.allclose(far, t([[0.02, 0.07]]))  # a push away: 2 cm back per step, not 30
    none = hold_correction(target, stance, t([[float("nan"), float("nan")]]), hold, heading)
    assert torch.equal(none, target)


def test_the_lateral_gain_acts_across_the_heading():
    """Facing +y (heading pi/2), the error along the heading is in y and the lateral one in x."""
    stance, target = t([[0.07, 0.0]]), t([[-0.07, 0.0]])
    anchor = t([[0.004, 0.002]])  # 4 mm across (to the robot's right), 2 mm ahead
    hold = PositionHold(hold_gain=0.5, hold_lateral_gain=-0.25, hold_max_correction_m=0.05)
    moved = hold_correction(target, stance, anchor, hold, t([torch.pi / 2]))
    assert torch.allclose(moved - target, t([[-0.25 * 2 * 0.004, 0.5 * 2 * 0.002]]))


def test_the_anchor_is_set_at_the_first_zero_command_step_kept_then_dropped_when_moving():
    nan = float("nan")
    stance, target = t([[0.1, -0.07]]), t([[0.1, 0.07]])
    first = update_anchor(t([[nan, nan]]), t([[0.0, 0.0]]), stance, target)
    assert torch.allclose(first, t([[0.1, 0.0]]))
    kept = update_anchor(first, t([[0.0, 0.0]]), stance + 1.0, target + 1.0)
    assert torch.equal(kept, first)
    assert update_anchor(first, t([[0.3, 0.0]]), stance, target).isnan().all()
