"""Reward terms on hand-made states: the baseline's formulas, their signs and their optima."""

import dataclasses
import math

import pytest
import torch

from footfall.controller.controller import FootstepController
from footfall.planners import make_planner
from footfall.robot.spec import load_robot

from conftest import bruce_ls

BRUCE = load_robot("bruce")
from footfall.sim.mujoco_batch import MujocoBatch
from footfall.task import rewards as R
from footfall.task.config import RewardParams, RewardWeights


@pytest.fixture
def standing():
    sim = MujocoBatch(BRUCE, 2, num_threads=1)
    for _ in range(25):
        sim.step(torch.tensor(BRUCE.nominal_pose_rad).repeat(2, 1))
    state = sim.state()
    # detach from the simulator's live buffers so tests can edit freely
    return type(state)(**{k: v.clone() for k, v in vars(state).items()})


def _inputs(state, ctrl=None, actions=None, prev=None, prev2=None):
    ctrl = ctrl or FootstepController(BRUCE, 2, make_planner("ls", bruce_ls()))
    z = torch.zeros(2, 10)
    return R.RewardInputs(state, ctrl, z if actions is None else actions, z if prev is None else prev,
                          z if prev2 is None else prev2, 0.02, 0.25,
                          RewardParams(velocity_error_scale_mps=1.0, footstep_error_scale_m=1.0).for_robot(BRUCE))


def test_every_table_1_term_has_a_weight_and_a_function():
    names = set(R.TERMS)
    weights = {f.name for f in dataclasses.fields(RewardWeights)} - {"termination"}
    assert names == weights
    w = RewardWeights()
    assert (w.contact_schedule, w.velocity_tracking, w.base_height, w.base_heading) == (9, 4, 3, 3)


def test_velocity_tracking_is_two_when_exact_and_falls_with_error(standing):
    s = standing
    ctrl = FootstepController(BRUCE, 2, make_planner("ls", bruce_ls()))
    s.base_lin_vel[:] = 0.0
    s.base_lin_vel[:, 0] = torch.tensor([0.5, 0.0])
    ctrl.cmd_vel[:] = torch.tensor([0.5, 0.0])
    r = R.velocity_tracking(_inputs(s, ctrl))
    assert float(r[0]) == pytest.approx(2.0)
    # error 0.5 at a 0.5 command: exp(-(0.5 / 1.5)^2 / 0.25) + 1 for the exact y axis
    assert float(r[1]) == pytest.approx(math.exp(-(0.5 / 1.5) ** 2 / 0.25) + 1.0, rel=1e-5)


def test_velocity_error_scale_sharpens_the_penalty_on_a_slow_drift(standing):
    s = standing
    ctrl = FootstepController(BRUCE, 2, make_planner("ls", bruce_ls()))
    s.base_lin_vel[:] = 0.0
    s.base_lin_vel[:, 0] = 0.07  # the drift of a robot told to step in place
    ctrl.cmd_vel[:] = 0.0
    baseline = float(R.velocity_tracking(_inputs(s, ctrl))[0]) - 1.0  # the exact y axis gives 1
    inp = _inputs(s, ctrl)
    inp.params = dataclasses.replace(inp.params, velocity_error_scale_mps=0.3)
    sharp = float(R.velocity_tracking(inp)[0]) - 1.0
    assert baseline == pytest.approx(math.exp(-0.07 ** 2 / 0.25), rel=1e-5)  # 0.98: barely felt
    assert sharp == pytest.approx(math.exp(-(0.07 / 0.3) ** 2 / 0.25), rel=1e-5)  # 0.80


def test_base_height_and_tilt_and_heading_are_one_at_their_optimum(standing):
    s = standing
    s.base_pos[:, 2] = 0.40
    s.base_quat[:] = torch.tensor([1.0, 0, 0, 0])
    inp = _inputs(s)
    assert torch.allclose(R.base_height(inp), torch.ones(2))
    assert torch.allclose(R.base_tilting(inp), torch.ones(2))
    assert torch.allclose(R.base_heading(inp), torch.ones(2))
    yaw = math.pi / 4  # heading error pi/4: exp(-(0.5) / 0.25)
    s.base_quat[:] = torch.tensor([math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
    assert float(R.base_heading(_inputs(s))[0]) == pytest.approx(math.exp(-2.0), rel=1e-5)


def test_joint_limit_penalty_is_zero_inside_the_soft_range_and_linear_outside(standing):
    s = standing
    assert torch.all(R.joint_limits(_inputs(s)) == 0)
    knee = BRUCE.joint_names.index("knee_pitch_r")
    lo, hi = -2.50, 0.25
    soft_hi = (lo + hi) / 2 + 0.9 * (hi - lo) / 2
    s.joint_pos[0, knee] = soft_hi + 0.1
    assert float(R.joint_limits(_inputs(s))[0]) == pytest.approx(-0.1, abs=1e-5)


def test_torque_limit_penalty_starts_at_80_percent(standing):
    s = standing
    s.joint_torque[:] = 0.0
    s.joint_torque[0, 0] = 0.8 * BRUCE.torque_limit_nm[0] + 1.0
    s.joint_torque[1, 0] = 0.8 * BRUCE.torque_limit_nm[0] - 1.0
    r = R.joint_torque_limits(_inputs(s))
    assert r.tolist() == pytest.approx([-1.0, 0.0], abs=1e-5)


def test_action_smoothness_divides_set_point_differences_by_the_baselines_period(standing):
    a = torch.zeros(2, 10)
    a[0, 0] = 1.0  # one action unit = 0.25 rad jump between two policy steps
    r1 = R.action_smoothness_1(_inputs(standing, actions=a))
    # the baseline's code: / (dt * decimation)^2 with dt already its policy period, (0.1 s)^2,
    # whatever our own policy period (0.02 s here)
    assert float(r1[0]) == pytest.approx(-(0.25 ** 2) / 0.1 ** 2)
    r2 = R.action_smoothness_2(_inputs(standing, actions=a, prev=a, prev2=a))  # constant: no second difference
    assert float(r2[0]) == 0.0


def test_contact_schedule_rewards_the_scheduled_stance_foot(standing):
    s = standing
    ctrl = FootstepController(BRUCE, 2, make_planner("ls", bruce_ls()))
    ctrl.targets[:, :, :2] = s.foot_pos[:, :, :2]  # stance foot on its target: distance ~ 0
    ctrl.phase[:] = torch.tensor([0.25, 0.75])  # right stance, then left stance
    s.foot_force_z[:] = torch.tensor([[30.0, 0.0], [30.0, 0.0]])  # only the right foot loaded
    r = R.contact_schedule(_inputs(s, ctrl))
    assert float(r[0]) > 2.9 and float(r[1]) < -2.9  # +-3 exp(-d / 0.25) with d ~ 0
    ctrl.targets[0, 0, 0] += 0.25  # right stance foot 0.25 m from its target: exp(-1)
    r_far = R.contact_schedule(_inputs(s, ctrl))
    assert float(r_far[0]) == pytest.approx(float(r[0]) * math.exp(-1.0), rel=0.02)


def test_footstep_error_scale_sizes_the_contact_schedule_kernel(standing):
    s = standing
    ctrl = FootstepController(BRUCE, 2, make_planner("ls", bruce_ls()))
    ctrl.targets[:, :, :2] = s.foot_pos[:, :, :2]
    ctrl.phase[:] = 0.25  # right stance
    s.foot_force_z[:] = torch.tensor([[30.0, 0.0], [30.0, 0.0]])
    ctrl.targets[1, 0, 0] += 0.10  # a 10 cm miss
    inp = _inputs(s, ctrl)
    r = R.contact_schedule(inp)
    assert float(r[1] / r[0]) == pytest.approx(math.exp(-0.1 / 0.25), rel=0.02)  # baseline: 0.67 of the reward
    inp.params = dataclasses.replace(inp.params, footstep_error_scale_m=0.25)  # BRUCE-sized: the same miss keeps exp(-1.6) = 0.20
    r = R.contact_schedule(inp)
    assert float(r[1] / r[0]) == pytest.approx(math.exp(-0.1 / 0.25 / 0.25), rel=0.03)


def test_hip_regularization_is_one_at_zero_hip_yaw_and_roll(standing):
    s = standing
    s.joint_pos[:] = 0.0
    assert torch.allclose(R.hip_joint_regularization(_inputs(s)), torch.ones(2))
    # only the four hip yaw and roll joints enter, each a quarter of the mean
    for j, name in enumerate(BRUCE.joint_names):
        s.joint_pos[:] = 0.0
        s.joint_pos[0, j] = 0.5
        r = float(R.hip_joint_regularization(_inputs(s))[0])
        if "hip_yaw" in name or "hip_roll" in name:
            assert r == pytest.approx(0.75 + 0.25 * math.exp(-0.25 / 0.25)), name
        else:
            assert r == pytest.approx(1.0), name
