"""Both simulator backends keep the `SimBackend` contract (sim/base.py): one suite, run on each.
Then the parity the sim-to-sim study rests on: the same PD law in both, and the training task's
observation equal to the evaluation loop's for the same state."""

import importlib.util
import math

import pytest
import torch

from footfall.controller.controller import ControllerConfig, FootstepController
from footfall.controller.loop import ControlLoop
from footfall.planners import LSConfig, make_planner
from footfall.robot.spec import load_robot

BRUCE = load_robot("bruce")
from footfall.sim.base import SimBackend
from footfall.sim.mujoco_batch import MujocoBatch
from footfall.sim.physics import PhysicsConfig
from footfall.sim.pybullet_backend import PyBulletSim

HOME = torch.tensor([0.0, 0.0, BRUCE.nominal_base_height_m])
UPRIGHT = torch.tensor([1.0, 0.0, 0.0, 0.0])
POSE = torch.tensor(BRUCE.nominal_pose_rad)


def _make(name: str, n: int = 3):
    if name == "mujoco":
        return MujocoBatch(BRUCE, n, 0.02, PhysicsConfig(), num_threads=1)
    if name == "warp":
        from footfall.sim.warp_batch import WarpBatch

        return WarpBatch(BRUCE, n, 0.02, PhysicsConfig(), device="cpu")
    return PyBulletSim(BRUCE, n, 0.02)


# MuJoCo Warp (the `gpu` extra) on Warp's CPU device, where it is installed
WARP = pytest.param("warp", marks=pytest.mark.skipif(importlib.util.find_spec("mujoco_warp") is None,
                                                     reason="mujoco-warp is not installed (pip install footfall[gpu])"))


@pytest.fixture(params=["mujoco", "pybullet", WARP])
def sim(request):
    backend = _make(request.param)
    yield backend
    backend.close()


def _place(sim, ids, base=HOME, lin_vel=None):
    m = len(ids)
    sim.set_state(ids, base.repeat(m, 1), UPRIGHT.repeat(m, 1), POSE.repeat(m, 1),
                  base_lin_vel=None if lin_vel is None else lin_vel.repeat(m, 1))


def test_it_is_a_backend_with_the_documented_shapes(sim):
    assert isinstance(sim, SimBackend)
    assert sim.model_fault(0) is None  # every randomised field of a healthy model is finite
    assert sim.control_dt_s == pytest.approx(0.02)
    s = sim.state()
    n = sim.num_envs
    shapes = {"base_pos": (n, 3), "base_quat": (n, 4), "base_lin_vel": (n, 3), "base_ang_vel": (n, 3),
              "joint_pos": (n, 10), "joint_vel": (n, 10), "joint_torque": (n, 10), "foot_pos": (n, 2, 3),
              "foot_yaw": (n, 2), "foot_force_z": (n, 2), "com_pos": (n, 3), "knee_height": (n, 2)}
    for field, shape in shapes.items():
        value = getattr(s, field)
        assert tuple(value.shape) == shape and value.dtype == torch.float32, field
    failed = sim.step(POSE.repeat(n, 1))
    assert failed.shape == (n,) and failed.dtype == torch.bool and not failed.any()


def test_set_state_places_the_robot_and_home_puts_it_back(sim):
    ids = torch.tensor([1])
    _place(sim, ids, torch.tensor([0.3, -0.2, 0.6]), lin_vel=torch.tensor([0.5, 0.0, 0.0]))
    s = sim.state()
    torch.testing.assert_close(s.base_pos[1], torch.tensor([0.3, -0.2, 0.6]), atol=1e-5, rtol=0)
    torch.testing.assert_close(s.base_lin_vel[1], torch.tensor([0.5, 0.0, 0.0]), atol=1e-5, rtol=0)
    torch.testing.assert_close(s.joint_pos[1], POSE, atol=1e-5, rtol=0)
    sim.reset_to_home(ids)
    s = sim.state()
    torch.testing.assert_close(s.base_pos[1], HOME, atol=1e-3, rtol=0)
    assert float(s.base_lin_vel[1].abs().max()) < 1e-6


def test_a_non_finite_world_is_reported_and_reset_home_the_others_untouched(sim):
    _place(sim, torch.arange(3))
    _place(sim, torch.tensor([2]), lin_vel=torch.tensor([math.nan, 0.0, 0.0]))
    failed = sim.step(POSE.repeat(3, 1))
    assert failed.tolist() == [False, False, True]
    s = sim.state()
    assert torch.isfinite(s.base_pos).all() and torch.isfinite(s.base_lin_vel).all()
    torch.testing.assert_close(s.base_pos[2], HOME, atol=1e-3, rtol=0)


def test_inactive_worlds_are_not_stepped(sim):
    _place(sim, torch.arange(3), torch.tensor([0.0, 0.0, 1.0]))  # in the air: it falls if stepped
    sim.step(POSE.repeat(3, 1), active=torch.tensor([True, False, True]))
    z = sim.state().base_pos[:, 2]
    assert float(z[1]) == pytest.approx(1.0, abs=1e-6) and float(z[0]) < 1.0 and float(z[2]) < 1.0


def test_a_velocity_push_and_a_force_pulse_move_the_robot_as_newton_says(sim):
    _place(sim, torch.arange(3), torch.tensor([0.0, 0.0, 1.0]))  # free flight: no ground forces
    com0 = sim.state().com_pos.clone()
    sim.add_base_velocity(torch.tensor([0]), torch.tensor([[0.4, 0.0]]))
    force = torch.zeros(3, 3)
    force[1, 1] = 10.0 * BRUCE.total_mass_kg  # 10 m/s^2 on the whole robot, for one control period
    sim.set_base_force(force)
    sim.step(POSE.repeat(3, 1))
    sim.set_base_force(torch.zeros(3, 3))
    s = sim.state()
    assert float(s.base_lin_vel[0, 0]) == pytest.approx(0.4, abs=0.03)
    # The CoM follows F = m a whatever the legs do: 1/2 a t^2 sideways, times (1 + 1/n) for n
    # semi-implicit Euler steps (both engines integrate velocity first).
    expected = 0.5 * 10.0 * 0.02 ** 2 * (1 + 1 / sim.substeps)
    assert float(s.com_pos[1, 1] - com0[1, 1]) == pytest.approx(expected, rel=0.03)
    assert float((s.com_pos[2, :2] - com0[2, :2]).abs().max()) < 1e-4


def test_zero_motor_strength_means_no_torque(sim):
    _place(sim, torch.arange(3))
    ones = torch.ones(1, 10)
    sim.set_actuator_scales(torch.tensor([0]), ones, ones, torch.zeros(1, 10))
    sim.step(POSE.repeat(3, 1) + 0.2)
    tau = sim.state().joint_torque
    assert float(tau[0].abs().max()) < 1e-6 and float(tau[1].abs().max()) > 1.0


def test_flat_ground_is_at_zero_height(sim):
    h = sim.ground_heights(torch.tensor([[[0.5, 0.2], [-1.0, 3.0]]]).repeat(3, 1, 1))
    torch.testing.assert_close(h, torch.zeros(3, 2), atol=1e-4, rtol=0)


def test_the_reported_torque_is_the_clipped_pd_law_at_the_reported_state(sim):
    """The same law in both backends, joint by joint (order, signs, gains, clipping): torques
    of 40 N m/rad x error - 1 N m s/rad x speed, clipped at the BEAR limit, some joints saturated."""
    n = sim.num_envs
    sim.set_state(torch.arange(n), HOME.repeat(n, 1) + torch.tensor([0.0, 0.0, 0.5]), UPRIGHT.repeat(n, 1),
                  POSE.repeat(n, 1), joint_vel=torch.linspace(-2, 2, 10).repeat(n, 1))
    q_des = POSE + torch.tensor([0.05, -0.1, 0.2, -0.3, 0.5, 3.0, -3.0, 0.02, 0.0, -0.05])  # 3 rad: saturated
    sim.step(q_des.repeat(n, 1))
    s = sim.state()
    law = (40.0 * (q_des - s.joint_pos) - 1.0 * s.joint_vel).clamp(-BRUCE.torque_limit_nm[0], BRUCE.torque_limit_nm[0])
    torch.testing.assert_close(s.joint_torque, law, atol=1e-3, rtol=1e-4)
    assert (s.joint_torque.abs() == BRUCE.torque_limit_nm[0]).any()


def test_free_flight_joint_motion_agrees_between_backends():
    """Same state, same set-points, no contact: only the PD law and the robot's own inertia act
    (the same rotor inertia in both), so one control period moves the joints alike."""
    moved = {}
    for name in ("mujoco", "pybullet"):
        sim = _make(name, 1)
        _place(sim, torch.tensor([0]), torch.tensor([0.0, 0.0, 1.0]))
        sim.step((POSE + torch.linspace(-0.1, 0.1, 10))[None])
        moved[name] = sim.state().joint_pos[0] - POSE
        sim.close()
    dq_m, dq_p = moved["mujoco"], moved["pybullet"]
    assert float((dq_m - dq_p).abs().max()) <= 0.1 * float(dq_m.abs().max())


def test_the_loop_refuses_a_backend_at_another_control_period():
    sim = MujocoBatch(BRUCE, 1, 0.03, PhysicsConfig(timestep_s=0.01), num_threads=1)
    planner = make_planner("ls", LSConfig().for_robot(BRUCE))
    ctrl = FootstepController(BRUCE, 1, planner, ControllerConfig(control_dt_s=0.02))
    with pytest.raises(ValueError, match="control period"):
        ControlLoop(sim, ctrl)


def test_the_training_observation_is_the_evaluation_loops_for_the_same_state_and_actions():
    """WalkingEnv's critic observation against a bare ControlLoop (what every rollout runs)
    started from the same state and command and given the same actions."""
    from footfall.task.config import Randomization, TaskConfig
    from footfall.task.env import WalkingEnv

    still = Randomization(friction=(1.0, 1.0), added_base_mass_kg=(0.0, 0.0), kp_scale=(1.0, 1.0),
                          kd_scale=(1.0, 1.0), motor_strength=(1.0, 1.0), push_velocity_mps=0.0,
                          observation_noise=False)
    cfg = TaskConfig(num_envs=2, num_threads=1, randomization=still, start_at_command=False).for_robot(BRUCE)  # at rest
    env = WalkingEnv(cfg)
    s = env.sim.state()
    sim = MujocoBatch(BRUCE, 2, cfg.controller.control_dt_s, cfg.physics_for(BRUCE), num_threads=1)
    sim.set_state(torch.arange(2), s.base_pos.clone(), s.base_quat.clone(), s.joint_pos.clone())
    ctrl = FootstepController(BRUCE, 2, make_planner("ls", cfg.planners["ls"]), cfg.controller)
    ctrl.set_command(torch.arange(2), env.ctrl.cmd_vel.clone(), env.ctrl.step_duration_s.clone())
    ctrl.reset(torch.arange(2), sim.state())
    loop = ControlLoop(sim, ctrl, cfg.terminations)
    gen = torch.Generator().manual_seed(0)
    for _ in range(15):
        torch.testing.assert_close(env.get_observations()["critic"], loop.observe(), atol=1e-4, rtol=1e-4)
        a = 0.5 * torch.randn(2, 10, generator=gen)
        env.step(a)
        loop.step(a)


def test_a_mujoco_error_in_one_simulation_resets_that_one_only():
    """mjbatch raises after stepping the others and leaves the failing simulation where it was;
    that, not the error's text, says which one failed."""
    sim = MujocoBatch(BRUCE, 3, 0.02, PhysicsConfig(), num_threads=1)
    real = sim.batch

    class FailsOnOne:
        def __getattr__(self, name):
            return getattr(real, name)

        def step(self, ids, nstep):
            ids = ids.copy()
            ids[1] = False
            real.step(ids=ids, nstep=nstep)
            raise RuntimeError("MuJoCo error in a simulation (the text does not matter)")

    sim.batch = FailsOnOne()
    _place(sim, torch.arange(3), torch.tensor([0.0, 0.0, 1.0]))
    failed = sim.step(POSE.repeat(3, 1))
    assert failed.tolist() == [False, True, False]
    z = sim.state().base_pos[:, 2]
    assert float(z[1]) == pytest.approx(float(HOME[2]), abs=1e-3) and float(z[0]) < 1.0  # home; the others fell
