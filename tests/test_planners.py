"""Tests of the LS and LIPM footstep planners (float64, small batches, CPU)."""

from __future__ import annotations

import math

import pytest
import torch

from footfall.geometry import from_heading_frame, to_heading_frame
from footfall.planners import (
    PLANNERS,
    LIPMPlanner,
    LinearStepPlanner,
    LSConfig,
    PlannerInput,
    make_planner,
)
from footfall.planners.lipm import (
    capture_point_end_of_step,
    lipm_state_at,
    lipm_step_offsets,
    push_out_min_distance,
)
from footfall.planners.ls import ls_step_offsets, raibert_offset
from footfall.planners.stability import Walker
from footfall.robot.spec import load_robot

from conftest import bruce_lipm, bruce_ls

F64 = torch.float64
E = math.e
OMEGA_4_COM_Z = 9.81 / 16  # com_z = 0.613125 m gives omega = 4 1/s

BRUCE = load_robot("bruce")
WALKER = Walker.of(BRUCE)


def t(*values) -> torch.Tensor:
    """float64 tensor: t(1.0, 2.0) -> (2,); t([1, 2], [3, 4]) -> (2, 2); one list: as written."""
    one_list = len(values) == 1 and isinstance(values[0], list)
    return torch.tensor(values[0] if one_list else values, dtype=F64)


def make_input(n: int, **fields) -> PlannerInput:
    """PlannerInput of n envs: zeros, CoM at 0.5 m height, left swing, T = 0.25 s, unless given."""
    z2, z3 = torch.zeros(n, 2, dtype=F64), torch.zeros(n, 3, dtype=F64)
    com = z3.clone()
    com[:, 2] = 0.5
    base = dict(
        com_pos=com,
        base_lin_vel=z3.clone(),
        stance_foot_pos=z3.clone(),
        swing_is_left=torch.ones(n, dtype=torch.bool),
        cmd_vel=z2.clone(),
        heading=torch.zeros(n, dtype=F64),
        step_duration_s=torch.full((n,), 0.25, dtype=F64),
        step_vel=z2.clone(),
        prev_step_vel=z2.clone(),
    )
    base.update(fields)
    return PlannerInput(**base)


def lateral_in_heading(target_xy, stance_xy, heading):
    """y of target - stance in the heading frame, written out independently of the package."""
    d = target_xy - stance_xy
    return -torch.sin(heading) * d[:, 0] + torch.cos(heading) * d[:, 1]


# ---------------------------------------------------------------- interface


def test_registry_and_errors():
    assert tuple(PLANNERS) == ("ls", "lipm")
    assert isinstance(make_planner("ls", bruce_ls()), LinearStepPlanner)
    assert isinstance(make_planner("lipm", bruce_lipm(step_width_m=0.2)), LIPMPlanner)
    assert make_planner("ls", bruce_ls()).name == "ls" and make_planner("lipm", bruce_lipm()).name == "lipm"
    with pytest.raises(ValueError, match=r"unknown planner 'raibert'; choose from ls, lipm"):
        make_planner("raibert", bruce_ls())
    with pytest.raises(TypeError):
        make_planner("ls", bruce_lipm())
    with pytest.raises(ValueError, match=r"LSConfig\.\w+ is the robot's: fill it with for_robot\(robot\) first"):
        make_planner("ls", LSConfig())  # never BRUCE's geometry by accident


def test_heading_frame_round_trip():
    yaw = t(0.0, math.pi / 2, -2.0)
    v = t([1.0, 0.0], [1.0, 0.0], [0.3, -0.7])
    world = from_heading_frame(v, yaw)
    torch.testing.assert_close(world[1], t(0.0, 1.0))  # heading +90 deg: forward is world +y
    torch.testing.assert_close(to_heading_frame(world, yaw), v)


@pytest.mark.parametrize("name", PLANNERS)
def test_output_shape_and_heading(name):
    cmd = torch.full((5, 2), 0.3, dtype=F64)
    inp = make_input(5, heading=t(0.0, 0.5, -1.0, 3.0, 2.0), cmd_vel=cmd)
    out = make_planner(name, PLANNERS[name].config_class().for_robot(BRUCE)).plan(inp)
    assert out.shape == (5, 3) and out.dtype == F64
    torch.testing.assert_close(out[:, 2], inp.heading)  # target heading = commanded heading


# ---------------------------------------------------------------- LS: (c) literal formula


def test_x_step_literal_cases():
    cfg = bruce_ls()  # l_max = 0.30
    vx = t(0.8, 1.2, 2.0, -0.8, -1.2, -2.0)
    cmd = torch.stack([vx, torch.zeros_like(vx)], -1)
    x_step, _ = ls_step_offsets(cmd, torch.full((6,), 0.25, dtype=F64), cfg)
    # 0.8*0.25 = 0.2 inside; 1.2*0.25 = 0.3 at the bound; 2*0.25 = 0.5 -> 0.3; mirrored backwards
    torch.testing.assert_close(x_step, t(0.2, 0.3, 0.3, -0.2, -0.3, -0.3))


def test_lateral_steps_lead_out_and_trail_in_never_nearer_than_w_min():
    """Leading foot: w_nominal + v_y T out; trailing foot: w_nominal - v_y T, floored at w_min (the
    paper's trailing case)."""
    cfg = bruce_ls()  # w_nominal 0.14, w_min 0.04
    vy = t(0.2, 0.2, -0.2, -0.2, 0.0, 0.0, 0.45)
    left = torch.tensor([True, False, False, True, True, False, False])
    n = len(vy)
    cmd = torch.stack([torch.zeros_like(vy), vy], -1)
    _, y_step = ls_step_offsets(cmd, torch.full((n,), 0.25, dtype=F64), cfg)
    torch.testing.assert_close(y_step, vy * 0.25)
    inp = make_input(n, swing_is_left=left, cmd_vel=cmd, stance_foot_pos=torch.zeros(n, 3, dtype=F64))
    gap = (left.to(F64) * 2 - 1) * LinearStepPlanner(bruce_ls(regulator=False)).plan(inp)[:, 1]
    # leading 0.19, trailing 0.09, in place 0.14; v_y T = 0.1125 > 0.1 would close to 0.0275: floored
    torch.testing.assert_close(gap, t(0.19, 0.09, 0.19, 0.09, 0.14, 0.14, 0.04))


def test_raibert_offset_literal_formula_and_cap():
    cfg = bruce_ls()
    v_a, v_prev, v_d = t([[0.5, 0.1]]), t([[0.4, 0.2]]), t([[0.4, 0.0]])
    # 0.3 (0.1, 0.1) + 0.1 (0.1, -0.1) = (0.04, 0.02)
    torch.testing.assert_close(raibert_offset(v_a, v_prev, v_d, cfg), t([[0.04, 0.02]]))
    # cap min(0.3, 0.75 T): inactive at T = 0.4; at T = 0.2 Kp -> 0.15: 0.15 (0.1, 0.1) + (0.01, -0.01)
    torch.testing.assert_close(raibert_offset(v_a, v_prev, v_d, cfg, t(0.4)), t([[0.04, 0.02]]))
    torch.testing.assert_close(raibert_offset(v_a, v_prev, v_d, cfg, t(0.2)), t([[0.025, 0.005]]))
    uncapped = bruce_ls(kp_max_steps=math.inf)
    delta = raibert_offset(v_a, v_prev, v_d, uncapped, t(0.2))
    torch.testing.assert_close(delta, t([[0.04, 0.02]]))


def test_ls_target_hand_computed_with_heading():
    # heading 90 deg, v^d = (0.4, 0.2), T = 0.25, no velocity error.
    # Heading frame, from the stance foot: x = x_step = 0.1; y = s 0.14 + v_y T:
    # left: 0.14 + 0.05 = 0.19; right: -0.14 + 0.05 = -0.09.
    # Rotated by 90 deg: left (0.1, 0.19) -> world (-0.19, 0.1); right (0.1, -0.09) -> (0.09, 0.1)
    cmd = t([0.4, 0.2], [0.4, 0.2])
    yaw = t(math.pi / 2, math.pi / 2)
    v_world = from_heading_frame(cmd, yaw)
    inp = make_input(2, com_pos=t([[1.0, 2.0, 0.5]] * 2), stance_foot_pos=t([[1.0, 2.0, 0.0]] * 2),
                     swing_is_left=torch.tensor([True, False]), cmd_vel=cmd, heading=yaw,
                     step_vel=v_world, prev_step_vel=v_world)
    target = LinearStepPlanner(bruce_ls()).plan(inp)
    torch.testing.assert_close(target[:, :2], t([1.0 - 0.19, 2.1], [1.09, 2.1]))


def test_footholds_are_measured_from_the_stance_foot_not_the_com():
    """Moving the CoM over the feet (forward, back, sideways) does not move the foothold."""
    cmd = t([0.5, 0.0], [0.5, 0.0], [0.5, 0.0])
    stance = t([[0.3, -0.07, 0.0]] * 3)
    com = t([[0.25, 0.0, 0.36], [0.40, 0.0, 0.36], [0.3, 0.05, 0.36]])
    inp = make_input(3, com_pos=com, stance_foot_pos=stance, cmd_vel=cmd, step_vel=cmd, prev_step_vel=cmd)
    target = LinearStepPlanner(bruce_ls()).plan(inp)
    torch.testing.assert_close(target[:, :2], t([0.425, 0.07], [0.425, 0.07], [0.425, 0.07]))


# ---------------------------------------------------------------- LS: (d) regulator direction


def regulated_target_h(cfg, step_vel_h, prev_step_vel_h, heading, swing_left=True):
    """Heading-frame target of a swing with v^d = (0.4, 0), T = 0.4 s, the stance foot far away."""
    n = step_vel_h.shape[0]
    yaw = torch.full((n,), heading, dtype=F64)
    side = 1.0 if swing_left else -1.0
    stance = torch.zeros(n, 3, dtype=F64)
    stance[:, :2] = from_heading_frame(t([0.0, -0.3 * side]).expand(n, 2), yaw)
    inp = make_input(
        n,
        stance_foot_pos=stance,
        swing_is_left=torch.full((n,), swing_left),
        cmd_vel=t([0.4, 0.0]).expand(n, 2),
        heading=yaw,
        step_duration_s=torch.full((n,), 0.4, dtype=F64),  # Kp cap 0.75 T = 0.3 s: the paper's gain
        step_vel=from_heading_frame(step_vel_h, yaw),
        prev_step_vel=from_heading_frame(prev_step_vel_h, yaw),
    )
    return to_heading_frame(LinearStepPlanner(cfg).plan(inp)[:, :2], yaw)


@pytest.mark.parametrize("heading", [0.0, 0.7, -2.5])
@pytest.mark.parametrize("swing_left", [True, False])
def test_regulator_corrects_velocity_error(heading, swing_left):
    v_a = t([0.4, 0.0], [0.5, 0.0], [0.3, 0.0], [0.4, 0.1], [0.4, -0.1], [0.4, 0.0], [3.0, -3.0])
    v_prev = v_a.clone()
    v_prev[5] = t(0.3, 0.0)  # accelerating: v^a_k - v^a_{k-1} = +0.1 forward
    tgt = regulated_target_h(bruce_ls(), v_a, v_prev, heading, swing_left)
    shift = tgt - tgt[0]  # against the same swing without any velocity error
    expected = t([0, 0], [0.03, 0], [-0.03, 0], [0, 0.03], [0, -0.03], [0.01, 0], [0.08, -0.08])
    # too fast -> foot ahead of the neutral point (decelerates), too slow -> behind; the same
    # laterally; the Kd term leans forward when accelerating; |Delta| <= max_offset_m
    torch.testing.assert_close(shift, expected.to(F64))
    off = regulated_target_h(bruce_ls(regulator=False), v_a, v_prev, heading, swing_left)
    torch.testing.assert_close(off, tgt[:1].expand_as(off))  # regulator off: Delta = 0


# ---------------------------------------------------------------- LS: (a) average advance


@pytest.mark.parametrize("regulator", [True, False])
def test_footholds_advance_at_commanded_velocity(regulator):
    # lateral commands up to |v_y| T_d = w_nominal - w_min = 0.1 m, the edge of the trained range
    cmd = t([0.5, 0.0], [-0.3, 0.0], [0.0, 0.3], [0.0, -0.25], [0.4, 0.2], [0.6, -0.1])
    yaw = t(0.0, 0.0, 0.0, 1.0, -0.6, 2.5)
    step = t(0.25, 0.3, 0.25, 0.4, 0.2, 0.35)
    n = cmd.shape[0]
    v_world = from_heading_frame(cmd, yaw)
    planner = LinearStepPlanner(bruce_ls(regulator=regulator))
    stance = torch.zeros(n, 3, dtype=F64)
    stance[:, :2] = from_heading_frame(t([0.0, -0.07]).expand(n, 2), yaw)
    com0 = torch.tensor([0.0, 0.0, 0.5], dtype=F64).expand(n, 3)
    targets, left = [], torch.ones(n, dtype=torch.bool)
    for k in range(8):  # the CoM moves exactly at v^d; the previous target becomes the stance
        com = com0.clone()
        com[:, :2] += v_world * k * step.unsqueeze(-1)
        inp = make_input(n, com_pos=com, stance_foot_pos=stance, swing_is_left=left, cmd_vel=cmd,
                         heading=yaw, step_duration_s=step, step_vel=v_world, prev_step_vel=v_world)
        target = planner.plan(inp)
        targets.append(target[:, :2])
        stance = torch.cat([target[:, :2], torch.zeros(n, 1, dtype=F64)], -1)
        left = ~left
    tg = torch.stack(targets)  # (steps, N, 2)
    same_foot_vel = (tg[2:] - tg[:-2]) / (2 * step.unsqueeze(-1))
    torch.testing.assert_close(same_foot_vel.mean(0), v_world)
    torch.testing.assert_close(same_foot_vel, v_world.expand_as(same_foot_vel))


# ---------------------------------------------------------------- LS: (b) feet never cross


@pytest.mark.parametrize(
    "cfg",
    [bruce_ls(), bruce_ls(regulator=False), bruce_ls(kp_max_steps=math.inf)],
    ids=["default", "no_regulator", "uncapped"],
)
def test_feet_never_cross(cfg):
    g = torch.Generator().manual_seed(0)
    n = 4096

    def u(lo, hi, *shape):
        return lo + (hi - lo) * torch.rand(*shape, generator=g, dtype=F64)

    stance = torch.cat([u(-2, 2, n, 2), torch.zeros(n, 1, dtype=F64)], -1)
    com = stance.clone()
    com[:, :2] += u(-0.6, 0.6, n, 2)  # adversarial: CoM far to either side of the stance foot
    com[:, 2] = 0.5
    yaw = u(-math.pi, math.pi, n)
    yaw[: n // 4] = 0.0
    inp = make_input(
        n,
        com_pos=com,
        stance_foot_pos=stance,
        swing_is_left=torch.rand(n, generator=g) < 0.5,
        cmd_vel=u(-2, 2, n, 2),  # big lateral commands, both signs
        heading=yaw,
        step_duration_s=u(0.2, 0.4, n),
        step_vel=u(-3, 3, n, 2),  # large regulator errors
        prev_step_vel=u(-3, 3, n, 2),
    )
    target = LinearStepPlanner(cfg).plan(inp)
    side = inp.swing_is_left.to(F64) * 2 - 1
    gap = side * lateral_in_heading(target[:, :2], stance[:, :2], yaw)
    assert (gap >= cfg.w_min_m - 1e-6).all()
    assert torch.isfinite(target).all()


# ---------------------------------------------------------------- LS: (e) the stalling trap


def target_tracking_walk(plan, step_s, v_cmd_x=0.5, steps=60, com_velocity=False, com_lag_m=0.0,
                         undershoot_m=0.0):
    """Kinematic walker that lands exactly on its targets, started from stepping in place.

    The CoM at each touchdown is the midpoint of the feet, less com_lag_m in x; each footstep lands
    undershoot_m short of its target in x. Forward step velocity: (new foothold -
    previous foothold) / T, or with com_velocity the CoM's displacement over the step / T.
    Lateral step velocity: always the CoM's (the foothold difference would be the stance width).
    Returns the (steps, N, 2) step velocities.
    """
    n = step_s.shape[0]
    stance = t([0.0, -0.07]).expand(n, 2).clone()  # right foot just landed
    swing = t([0.0, 0.07]).expand(n, 2).clone()
    vel = prev_vel = torch.zeros(n, 2, dtype=F64)
    left, history = torch.ones(n, dtype=torch.bool), []
    for _ in range(steps):
        com = (stance + swing) / 2 - t([com_lag_m, 0.0])
        inp = make_input(
            n,
            com_pos=torch.cat([com, torch.full((n, 1), 0.5, dtype=F64)], -1),
            base_lin_vel=torch.cat([vel, torch.zeros(n, 1, dtype=F64)], -1),
            stance_foot_pos=torch.cat([stance, torch.zeros(n, 1, dtype=F64)], -1),
            swing_is_left=left,
            cmd_vel=t([v_cmd_x, 0.0]).expand(n, 2),
            step_duration_s=step_s,
            step_vel=vel,
            prev_step_vel=prev_vel,
        )
        new = plan(inp)[:, :2] - t([undershoot_m, 0.0])
        com_vel = ((stance + new) / 2 - t([com_lag_m, 0.0]) - com) / step_s.unsqueeze(-1)
        foot_vel_x = (new[:, 0] - stance[:, 0]) / step_s
        prev_vel = vel
        vel = torch.stack([com_vel[:, 0] if com_velocity else foot_vel_x, com_vel[:, 1]], -1)
        swing, stance, left = stance, new, ~left
        history.append(vel)
    return torch.stack(history)


STEP_DURATIONS = t(0.2, 0.25, 0.3, 0.4)


@pytest.mark.parametrize("com_velocity", [False, True], ids=["foothold_velocity", "com_velocity"])
def test_regulated_walker_reaches_command_from_stepping_in_place(com_velocity):
    vel = target_tracking_walk(LinearStepPlanner(bruce_ls()).plan, STEP_DURATIONS, com_velocity=com_velocity)
    last = vel[-5:]  # (5, N, 2)
    assert ((last[..., 0] - 0.5).abs() < 0.02).all(), last[..., 0]
    assert (last[..., 1].abs() < 0.02).all(), last[..., 1]


@pytest.mark.parametrize("com_lag_m", [-0.03, 0.03])
def test_walker_speed_does_not_depend_on_where_the_com_sits_over_the_feet(com_lag_m):
    """A CoM behind (or ahead of) the feet's midpoint shifted the equilibrium speed by about
    -8 x the lag in the neutral-point reading; measured from the stance foot it does not."""
    vel = target_tracking_walk(LinearStepPlanner(bruce_ls()).plan, STEP_DURATIONS, com_lag_m=com_lag_m)
    assert ((vel[-5:, :, 0] - 0.5).abs() < 0.02).all(), vel[-1, :, 0]


def test_regulator_amplifies_a_footstep_undershoot():
    """Landing 1 cm short of every target: v = v_d - delta / (T - Kp) with the (capped) regulator,
    v_d - delta / T without it. This is why the regulator slows a target-tracking policy."""
    step = t(0.25)
    kp = 0.75 * 0.25
    with_reg = target_tracking_walk(LinearStepPlanner(bruce_ls()).plan, step, undershoot_m=0.01)[-1, 0, 0]
    without = target_tracking_walk(LinearStepPlanner(bruce_ls(regulator=False)).plan, step,
                                   undershoot_m=0.01)[-1, 0, 0]
    assert float(with_reg) == pytest.approx(0.5 - 0.01 / (0.25 - kp), abs=1e-3)  # 0.34 m/s
    assert float(without) == pytest.approx(0.5 - 0.01 / 0.25, abs=1e-3)  # 0.46 m/s


def test_paper_gains_uncapped_fall_into_the_stalling_trap_at_short_steps():
    """Documents the Kp cap: with Kp = 0.3 s at T = 0.2 s the speed error grows step by step."""
    plan = LinearStepPlanner(bruce_ls(kp_max_steps=math.inf)).plan
    vel = target_tracking_walk(plan, t(0.2))
    final = vel[-1, 0, 0]
    assert not (torch.isfinite(final) and (final - 0.5).abs() < 0.1), final


# ---------------------------------------------------------------- LIPM


def test_lipm_closed_form_matches_rk4():
    omega = t(3.5, 4.0, 4.5, 5.0)
    step = t(0.2, 0.27, 0.33, 0.4)
    x0 = t([0.05, -0.07], [-0.1, 0.02], [0.0, 0.07], [0.12, -0.03])
    v0 = t([0.3, 0.1], [0.5, -0.2], [-0.4, 0.0], [0.0, 0.25])
    x_cf, v_cf = lipm_state_at(x0, v0, omega, step)

    n_sub = 1000
    h = (step / n_sub).unsqueeze(-1)
    w2 = (omega**2).unsqueeze(-1)
    x, v = x0.clone(), v0.clone()
    for _ in range(n_sub):  # RK4 on (x, v)' = (v, omega^2 x)
        k1x, k1v = v, w2 * x
        k2x, k2v = v + h / 2 * k1v, w2 * (x + h / 2 * k1x)
        k3x, k3v = v + h / 2 * k2v, w2 * (x + h / 2 * k2x)
        k4x, k4v = v + h * k3v, w2 * (x + h * k3x)
        x = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    torch.testing.assert_close(x_cf, x, rtol=1e-6, atol=1e-9)
    torch.testing.assert_close(v_cf, v, rtol=1e-6, atol=1e-9)


def test_capture_point_hand_computed():
    # omega T = 1: xi = p + (x0 + v0 / omega) e = (1, -0.5) + (0.1 + 0.05, -0.04 + 0.02) e
    com, com_vel, stance = t([[1.1, -0.54]]), t([[0.2, 0.08]]), t([[1.0, -0.5]])
    xi = capture_point_end_of_step(com, com_vel, stance, t(4.0), t(0.25))
    torch.testing.assert_close(xi, t([[1.0 + 0.40774227426885673, -0.5 - 0.054365636569180906]]))


def test_lipm_offsets_hand_computed():
    # L = |(0.4, 0.3)| * 0.25 = 0.125, omega T = 1: b_x = 0.125 / (e - 1) = 0.072747,
    # b_y = 0.14 / (e + 1) = 0.037652
    b_x, b_y = lipm_step_offsets(t(0.5 * 0.25), 0.14, t(4.0), t(0.25))
    torch.testing.assert_close(b_x, t(0.0727470883586658))
    torch.testing.assert_close(b_y, t(0.03765179899179932))


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, -1.2])
def test_lipm_offset_sign_per_swing_foot(heading):
    n = 2
    yaw = torch.full((n,), heading, dtype=F64)
    cmd = t([0.4, 0.0], [0.4, 0.0])
    com = torch.tensor([[0.1, 0.0, OMEGA_4_COM_Z]] * n, dtype=F64)
    vel = torch.zeros(n, 3, dtype=F64)
    vel[:, :2] = from_heading_frame(cmd, yaw)
    inp = make_input(n, com_pos=com, base_lin_vel=vel, swing_is_left=torch.tensor([True, False]),
                     cmd_vel=cmd, heading=yaw)
    target = LIPMPlanner(bruce_lipm()).plan(inp)
    origin = torch.zeros(n, 2, dtype=F64)
    xi = capture_point_end_of_step(com[:, :2], vel[:, :2], origin, t(4.0, 4.0), inp.step_duration_s)
    offset_h = to_heading_frame(target[:, :2] - xi, yaw)  # theta = heading here (v_y = 0)
    b_x, b_y = 0.1 / (E - 1), 0.14 / (E + 1)
    torch.testing.assert_close(offset_h, t([-b_x, b_y], [-b_x, -b_y]))  # left: +b_y, right: -b_y


def test_lipm_offset_follows_velocity_direction_but_not_heading():
    # sideways command to the left, heading 90 deg: theta = 180 deg, offset R(theta) [-b_x, b_y]
    cmd, yaw = t([[0.0, 0.4]]), t(math.pi / 2)
    com = torch.tensor([[0.0, 0.0, OMEGA_4_COM_Z]], dtype=F64)
    inp = make_input(1, com_pos=com, cmd_vel=cmd, heading=yaw, stance_foot_pos=t([[0.5, 0.5, 0.0]]))
    target = LIPMPlanner(bruce_lipm()).plan(inp)
    at_rest = torch.zeros(1, 2, dtype=F64)
    xi = capture_point_end_of_step(com[:, :2], at_rest, t([[0.5, 0.5]]), t(4.0), t(0.25))
    b_x, b_y = 0.1 / (E - 1), 0.14 / (E + 1)
    torch.testing.assert_close(target[0, :2] - xi[0], t(b_x, -b_y))
    torch.testing.assert_close(target[0, 2], yaw[0])


def test_min_distance_rule():
    stance = torch.zeros(3, 2, dtype=F64)
    target = t([0.03, 0.04], [0.1, 0.0], [0.0, 0.0])
    fallback = t([0.0, 1.0], [0.0, 1.0], [0.0, -1.0])
    out = push_out_min_distance(target, stance, fallback, 0.09)
    # 0.05 m away along (0.6, 0.8) -> 0.09 m along it; 0.1 m away: kept; coincident: fallback
    torch.testing.assert_close(out, t([0.054, 0.072], [0.1, 0.0], [0.0, -0.09]))


def test_min_distance_rule_in_planner_pushes_to_swing_side():
    # W = 0, CoM above the stance foot at rest, zero command: the target coincides with the stance
    # foot, so it goes 0.09 m to the swing side (heading 90 deg: left is world -x)
    inp = make_input(2, com_pos=t([[1.0, 2.0, 0.5]] * 2), stance_foot_pos=t([[1.0, 2.0, 0.0]] * 2),
                     swing_is_left=torch.tensor([True, False]), heading=t(math.pi / 2, math.pi / 2))
    target = LIPMPlanner(bruce_lipm(step_width_m=0.0)).plan(inp)
    torch.testing.assert_close(target[:, :2], t([1.0 - 0.09, 2.0], [1.0 + 0.09, 2.0]))


def test_stationary_symmetric_stance():
    # CoM at rest above the midpoint of feet at y = +-0.07, zero command, omega T = 1:
    # xi_y = p_y + 0.07 s e, target_y = xi_y + s 0.14 / (e + 1): separation 0.07 (e - 1) + 0.07
    # + 0.037652 = 0.227932 m, to the swing side (above 0.09, so no push)
    com = torch.tensor([[0.0, 0.0, OMEGA_4_COM_Z]] * 2, dtype=F64)
    stance = t([[0.0, -0.07, 0.0], [0.0, 0.07, 0.0]])
    left = torch.tensor([True, False])
    inp = make_input(2, com_pos=com, stance_foot_pos=stance, swing_is_left=left)
    target = LIPMPlanner(bruce_lipm()).plan(inp)
    y = 0.15793152698393248
    torch.testing.assert_close(target[:, :2], t([0.0, y], [0.0, -y]))
    torch.testing.assert_close((target[:, 1] - stance[:, 1]).abs(), t(0.2279315269839325).expand(2))


@pytest.mark.parametrize("heading", [0.0, 1.0])
def test_lipm_width_along_heading_keeps_each_foot_on_its_own_side_walking_backwards(heading):
    """Walking backwards (v = -0.4 m/s) with a left swing: b_x points against the velocity, so
    forward in the heading frame. The width offset b_y is to the robot's left when it is taken
    across the heading, and to its right (the feet would cross) with the baseline's rotation."""
    yaw = t(heading)
    cmd = t([[-0.4, 0.0]])
    com = torch.tensor([[0.0, 0.0, OMEGA_4_COM_Z]], dtype=F64)
    inp = make_input(1, com_pos=com, cmd_vel=cmd, heading=yaw, swing_is_left=torch.tensor([True]),
                     stance_foot_pos=t([[0.0, -0.5, 0.0]]))  # far away: the min-distance rule stays out
    at_rest = torch.zeros(1, 2, dtype=F64)
    xi = capture_point_end_of_step(com[:, :2], at_rest, t([[0.0, -0.5]]), t(4.0), t(0.25))
    b_x, b_y = 0.1 / (E - 1), 0.14 / (E + 1)
    across_heading = LIPMPlanner(bruce_lipm(width_along_heading=True)).plan(inp)
    literal = LIPMPlanner(bruce_lipm()).plan(inp)
    torch.testing.assert_close(to_heading_frame(across_heading[:, :2] - xi, yaw), t([[b_x, b_y]]))
    torch.testing.assert_close(to_heading_frame(literal[:, :2] - xi, yaw), t([[b_x, -b_y]]))


def test_a_pendulum_whose_footsteps_ignore_its_com_runs_away_by_e_to_the_omega_t_per_step():
    """LIPM physics: with footsteps fixed relative to the stance foot (LS, no regulator) a speed
    error grows as the pendulum's unstable eigenvalue e^(w T_d), w = sqrt(g / h)."""
    from footfall.planners.stability import COM_HEIGHT_M, GRAVITY_MPS2, step_contraction, walk

    t = torch.tensor([0.2, 0.3, 0.4])
    vx = walk(make_planner("ls", bruce_ls(regulator=False)), "lipm", t, 0.5, WALKER, steps=30, vx_error_mps=1e-6)
    expected = torch.exp(math.sqrt(GRAVITY_MPS2 / COM_HEIGHT_M) * t.double())
    torch.testing.assert_close(step_contraction(vx), expected, rtol=1e-3, atol=0)


def test_on_a_walker_that_lands_on_its_targets_the_stance_regulator_converges_to_the_command():
    """Kinematic walker: the stance-referenced regulator feeds a speed error back through the step
    length, slowly but convergently with the capped Kp; without it the first step already walks at
    the command. The hip-referenced reading has no step length of its own and runs away."""
    from footfall.planners.stability import step_contraction, walk

    t = torch.tensor([0.25, 0.4])
    plain = walk(make_planner("ls", bruce_ls(regulator=False)), "kinematic", t, 0.5, WALKER, steps=40)
    torch.testing.assert_close(plain[:, 1:], torch.full_like(plain[:, 1:], 0.5))
    regulated = walk(make_planner("ls", bruce_ls(regulator=True)), "kinematic", t, 0.5, WALKER, steps=60)
    assert (regulated[:, 0] - 0.5 > 0.01).all() and torch.allclose(regulated[:, -1], torch.tensor(0.5, dtype=F64), atol=1e-3)
    hip = walk(make_planner("ls", bruce_ls(regulator=True, regulator_reading="hip")), "kinematic", t, 0.5, WALKER,
               steps=40)
    assert (hip[:, -1] > 2.0).all() and (step_contraction(hip) > 0.99).all()


def test_the_hip_reading_is_raiberts_placement_from_the_hip_predicted_at_touchdown():
    """(hip + v T_d) + 0.5 T_d v + sqrt(h / g) (v - v^d), the baseline's _calculate_raibert_heuristic
    with the hip moved to touchdown; rotated with the heading like every LS target."""
    yaw = torch.tensor([0.0, math.pi / 2], dtype=F64)
    v_h = torch.tensor([0.4, 0.05], dtype=F64)  # heading frame
    v_world = torch.stack([from_heading_frame(v_h[None], y[None])[0] for y in yaw])
    hip_h = torch.tensor([0.01, 0.08], dtype=F64)
    hip_world = torch.stack([from_heading_frame(hip_h[None], y[None])[0] for y in yaw])
    inp = make_input(2, heading=yaw, base_lin_vel=torch.cat([v_world, torch.zeros(2, 1, dtype=F64)], -1),
                     cmd_vel=torch.tensor([[0.5, 0.0]] * 2, dtype=F64),
                     swing_hip_pos=torch.cat([hip_world, torch.full((2, 1), 0.45, dtype=F64)], -1))
    cfg = bruce_ls(regulator=True, regulator_reading="hip", w_min_m=0.0)
    target = LinearStepPlanner(cfg).plan(inp)
    k = math.sqrt(0.5 / 9.81)  # CoM 0.5 m above the stance foot
    expected_h = hip_h + 1.5 * 0.25 * v_h + k * (v_h - torch.tensor([0.5, 0.0], dtype=F64))
    for i in range(2):
        torch.testing.assert_close(to_heading_frame(target[i:i + 1, :2], yaw[i:i + 1])[0], expected_h)


def test_the_controller_gives_the_planner_the_swing_hip_where_the_urdf_puts_it():
    """Hip yaw joint origin (0.029216, +-0.075856, -0.039765) in the base frame, rotated with the base."""
    assert BRUCE.hip_m == ((0.029216, -0.075855745, -0.039765), (0.029216, 0.075855745, -0.039765))  # the URDF's
    from footfall.controller.controller import ControllerConfig, FootstepController
    from footfall.sim.state import RobotState

    seen = {}

    class Spy(LinearStepPlanner):
        def plan(self, inp):
            seen["hip"], seen["left"] = inp.swing_hip_pos.clone(), inp.swing_is_left.clone()
            return super().plan(inp)

    ctrl = FootstepController(BRUCE, 1, Spy(bruce_ls()), ControllerConfig())
    z = torch.zeros
    quat = torch.tensor([[math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)]])  # yaw 90 degrees
    state = RobotState(base_pos=torch.tensor([[1.0, 2.0, 0.4]]), base_quat=quat, base_lin_vel=z(1, 3),
                       base_ang_vel=z(1, 3), joint_pos=z(1, 10), joint_vel=z(1, 10), joint_torque=z(1, 10),
                       foot_pos=z(1, 2, 3), foot_yaw=z(1, 2), foot_force_z=z(1, 2), com_pos=z(1, 3),
                       knee_height=z(1, 2))
    ctrl.reset(torch.arange(1), state)
    x, y, zz = BRUCE.hip_m[1 if bool(seen["left"][0]) else 0]
    torch.testing.assert_close(seen["hip"][0], torch.tensor([1.0 - y, 2.0 + x, 0.4 + zz]))
