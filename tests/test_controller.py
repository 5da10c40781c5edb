"""Gait clock, footstep bookkeeping and the observation layout."""

import math

import numpy as np
import pytest
import torch

from footfall.controller.controller import FootstepController
from footfall.controller.observations import obs_dim, terms, noise_scale, observation_terms, observe
from footfall.planners import make_planner
from footfall.robot.spec import load_robot

from conftest import bruce_lipm, bruce_ls

BRUCE = load_robot("bruce")
from footfall.sim.mujoco_batch import MujocoBatch
from footfall.sim.state import LEFT, RIGHT


@pytest.fixture(scope="module")
def home_state():
    return MujocoBatch(BRUCE, 3, num_threads=1).state()


def test_step_switches_follow_the_commanded_step_duration(home_state):
    ctrl = FootstepController(BRUCE, 3, make_planner("ls", bruce_ls()))
    ids = torch.arange(3)
    ctrl.set_command(ids, torch.zeros(3, 2), torch.tensor([0.2, 0.3, 0.4]))
    ctrl.reset(ids, home_state)
    assert ctrl.swing_is_left.all()  # phase 0: right stance, left swing
    touchdowns = torch.zeros(3)
    first = torch.full((3,), -1.0)
    for k in range(120):  # 2.4 s
        ev = ctrl.advance(home_state)
        first[(first < 0) & ev.touchdown] = (k + 1) * ctrl.cfg.control_dt_s
        touchdowns += ev.touchdown.float()
    np.testing.assert_allclose(touchdowns.numpy(), [12, 8, 6], atol=1)  # 2.4 s / T_d
    np.testing.assert_allclose(first.numpy(), [0.2, 0.3, 0.4], atol=0.021)


def test_touchdown_alternates_feet_and_replans_only_the_new_swing_foot(home_state):
    ctrl = FootstepController(BRUCE, 3, make_planner("ls", bruce_ls()))
    ids = torch.arange(3)
    ctrl.set_command(ids, torch.tensor([[0.5, 0.0]] * 3), torch.full((3,), 0.2))
    ctrl.reset(ids, home_state)
    right_before = ctrl.targets[:, RIGHT].clone()
    left_target = ctrl.targets[:, LEFT].clone()
    # left target planned ahead of the CoM; right keeps its current foot position
    assert (left_target[:, 0] > home_state.com_pos[:, 0]).all()
    torch.testing.assert_close(right_before[:, :2], home_state.foot_pos[:, RIGHT, :2])
    for _ in range(10):
        ev = ctrl.advance(home_state)
    assert ev.touchdown.all() and (ev.touchdown_foot == LEFT).all()
    # the foot never moved, so its error is the distance to the target it was given
    expected = torch.linalg.norm(home_state.foot_pos[:, LEFT, :2] - left_target[:, :2], dim=-1)
    torch.testing.assert_close(ev.touchdown_error_m, expected)
    torch.testing.assert_close(ctrl.targets[:, LEFT], left_target)  # stance keeps its target
    assert not torch.allclose(ctrl.targets[:, RIGHT], right_before)
    assert (~ctrl.swing_is_left).all()


def test_joint_targets_are_nominal_plus_scaled_actions():
    ctrl = FootstepController(BRUCE, 2, make_planner("ls", bruce_ls()))
    a = torch.tensor([[0.0] * 10, [2.0] * 10])
    q = ctrl.joint_targets(a)
    torch.testing.assert_close(q[0], torch.tensor(BRUCE.nominal_pose_rad))
    torch.testing.assert_close(q[1], torch.tensor(BRUCE.nominal_pose_rad) + 0.25 * 2.0)


def test_observation_layout_is_defined_once_and_each_term_has_its_dimension(home_state):
    ctrl = FootstepController(BRUCE, 3, make_planner("lipm", bruce_lipm()))
    ctrl.reset(torch.arange(3), home_state)
    values = observation_terms(home_state, ctrl)
    assert list(values) == [t.name for t in terms(BRUCE.num_joints)]
    for t in terms(BRUCE.num_joints):
        assert values[t.name].shape == (3, t.dim), t.name
    obs = observe(home_state, ctrl)
    assert obs.shape == (3, obs_dim(BRUCE.num_joints)) == (3, 53)
    assert noise_scale(BRUCE.num_joints).shape == (obs_dim(BRUCE.num_joints),)


def test_base_frame_observations_do_not_change_when_the_robot_is_turned_and_moved():
    """The same stance placed elsewhere and turned 90 degrees about z (MuJoCo computes the feet):
    feet, step targets and gravity in the base frame and the headings relative to the base are
    the same; only the base heading differs, by the turn."""
    sim = MujocoBatch(BRUCE, 2, num_threads=1)
    yaw = math.pi / 2
    base = torch.tensor([[0.0, 0.0, BRUCE.nominal_base_height_m], [1.5, -0.7, BRUCE.nominal_base_height_m]])
    quat = torch.tensor([[1.0, 0.0, 0.0, 0.0], [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]])
    sim.set_state(torch.arange(2), base, quat, torch.tensor(BRUCE.nominal_pose_rad).repeat(2, 1))
    ctrl = FootstepController(BRUCE, 2, make_planner("ls", bruce_ls()))
    ctrl.set_command(torch.arange(2), torch.tensor([[0.3, 0.1]] * 2), torch.full((2,), 0.3), torch.tensor([0.0, yaw]))
    ctrl.reset(torch.arange(2), sim.state())
    t = observation_terms(sim.state(), ctrl)
    for name in ("right_foot", "left_foot", "right_step_target", "left_step_target", "projected_gravity",
                 "velocity_command"):
        if name == "velocity_command":  # world frame: the command turns with the heading
            torch.testing.assert_close(t[name][1], torch.tensor([-0.1, 0.3, 0.0]), atol=1e-5, rtol=0)
            continue
        torch.testing.assert_close(t[name][1], t[name][0], atol=1e-4, rtol=0, msg=name)
    assert float(t["base_heading"][1] - t["base_heading"][0]) == pytest.approx(yaw, abs=1e-5)
    assert abs(float(t["left_step_target"][0, 1])) > 0.05  # the swing target is off the base's axis


def test_observation_values_at_the_nominal_stance(home_state):
    ctrl = FootstepController(BRUCE, 3, make_planner("ls", bruce_ls()))
    ids = torch.arange(3)
    ctrl.set_command(ids, torch.tensor([[0.3, -0.1]] * 3), torch.full((3,), 0.35))
    ctrl.reset(ids, home_state)
    t = observation_terms(home_state, ctrl)
    torch.testing.assert_close(t["projected_gravity"][0], torch.tensor([0.0, 0.0, -1.0]), atol=1e-5, rtol=0)
    torch.testing.assert_close(t["right_foot"][0], torch.tensor([0.04, -0.07, -0.42, 0.0]), atol=1e-3, rtol=0)
    torch.testing.assert_close(t["left_foot"][0], torch.tensor([0.04, 0.07, -0.42, 0.0]), atol=1e-3, rtol=0)
    # the stance (right) target is its own foot, on the ground
    torch.testing.assert_close(t["right_step_target"][0], torch.tensor([0.04, -0.07, -0.42, 0.0]), atol=1e-3, rtol=0)
    torch.testing.assert_close(t["velocity_command"][0], torch.tensor([0.3, -0.1, 0.0]))
    assert float(t["step_duration_command"][0]) == pytest.approx(0.35)
    torch.testing.assert_close(t["phase_sin_cos"][0], torch.tensor([0.0, 1.0]))
    torch.testing.assert_close(t["joint_pos"][0], torch.tensor(BRUCE.nominal_pose_rad), atol=1e-5, rtol=0)
    assert float(t["base_height"][0]) == pytest.approx(BRUCE.nominal_base_height_m, abs=1e-4)
    assert math.isclose(float(t["base_heading"][0]), 0.0, abs_tol=1e-6)
