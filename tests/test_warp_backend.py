"""MuJoCo Warp (the `gpu` extra) on Warp's CPU device: the same physics as the C backend, the
shipped policies walk in it, and a policy trained in it is an ordinary checkpoint. The contract
suite of tests/test_backends.py runs on it too. Skipped where mujoco-warp is not installed."""

import pytest
import torch

pytest.importorskip("mujoco_warp")

from footfall.cli import main  # noqa: E402
from footfall.controller.policy import load_policy  # noqa: E402
from footfall.evaluation.rollout import make_sim, rollout  # noqa: E402
from footfall.policies import resolve  # noqa: E402
from footfall.robot.spec import load_robot  # noqa: E402

BRUCE = load_robot("bruce")
from footfall.sim.mujoco_batch import MujocoBatch  # noqa: E402
from footfall.sim.warp_batch import WarpBatch  # noqa: E402
from footfall.task.config import TaskConfig  # noqa: E402


def test_one_control_period_agrees_with_the_c_backend_from_the_same_state_and_set_points():
    """Randomised friction, base mass and PD gains, a moving robot on the ground, random set-points:
    after one control period (two 10 ms steps) the two engines agree to float32 round-off
    (tolerances: 1e-4 m, 1e-3 rad; measured 1e-6 m and 1e-5 rad)."""
    n, gen = 4, torch.Generator().manual_seed(0)
    ids = torch.arange(n)
    physics = TaskConfig().physics_for(BRUCE)  # training's gains and armature
    sims = MujocoBatch(BRUCE, n, 0.02, physics, num_threads=1), WarpBatch(BRUCE, n, 0.02, physics, device="cpu")
    friction, mass = 0.5 + torch.rand(n, generator=gen), torch.rand(n, generator=gen)
    kp, kd = 0.9 + 0.2 * torch.rand(n, 10, generator=gen), 0.9 + 0.2 * torch.rand(n, 10, generator=gen)
    strength = (0.9 + 0.2 * torch.rand(n, 1, generator=gen)).expand(n, 10)
    joints = torch.tensor(BRUCE.nominal_pose_rad) + 0.05 * torch.randn(n, 10, generator=gen)
    targets = torch.tensor(BRUCE.nominal_pose_rad) + 0.1 * torch.randn(n, 10, generator=gen)
    for sim in sims:
        sim.set_friction_and_mass(friction, mass)
        sim.set_actuator_scales(ids, kp, kd, strength)
        sim.set_state(ids, torch.tensor([0.0, 0.0, BRUCE.nominal_base_height_m]).repeat(n, 1),
                      torch.tensor([1.0, 0.0, 0.0, 0.0]).repeat(n, 1), joints, torch.tensor([[0.3, 0.0, 0.0]] * n))
        sim.step(targets)
    c, w = sims[0].state(), sims[1].state()
    assert float(c.foot_force_z.sum(-1).min()) > 10.0  # on the ground: contacts are part of the test
    for field, atol in (("base_pos", 1e-4), ("base_quat", 1e-4), ("joint_pos", 1e-3), ("foot_pos", 1e-4),
                        ("com_pos", 1e-4), ("base_lin_vel", 1e-2)):
        torch.testing.assert_close(getattr(w, field), getattr(c, field), atol=atol, rtol=0, msg=field)


@pytest.mark.parametrize("name", ["ls", "lipm"])
def test_the_shipped_policies_walk_five_seconds_in_it(name):
    policy = load_policy(resolve(name))
    n = 3
    sim = WarpBatch(BRUCE, n, policy.control_dt_s, policy.physics_config(), device="cpu")
    vel = torch.tensor([[0.5, 0.0], [0.2, 0.1], [0.0, 0.0]])
    log = rollout(policy, sim, vel, torch.full((n,), 0.25), seconds=4.0, settle_s=1.0)
    assert not log.fell.any()
    assert float(log.final_xy[0, 0] - log.start_xy[0, 0]) > 1.0  # 0.5 m/s for 4 s, not standing


def test_two_training_iterations_and_their_checkpoint_evaluates_in_pybullet(tmp_path):
    run = tmp_path / "run"
    assert main(["train", "--backend", "warp", "--num-envs", "8", "--iterations", "2", "--check-every", "0",
                 "--ppo.num-steps-per-env", "8", "--run-dir", str(run)]) == 0
    policy = load_policy(run / "checkpoint.pt")
    assert policy.meta["iterations"] == 2 and policy.meta["task"]["backend"] == "warp"
    log = rollout(policy, make_sim("pybullet", 2, policy), torch.tensor([[0.3, 0.0], [0.0, 0.0]]),
                  torch.full((2,), 0.3), seconds=1.0, settle_s=0.2)
    assert log.final_xy.shape == (2, 2) and len(log.step_velocity) == 2


def test_terrain_height_fields_and_height_map_rays_are_the_c_backends():
    """Rough blocks and a gap: the rays see the same ground, and a robot dropped on the blocks
    stands on them in both engines."""
    from footfall.terrain import gaps, rough

    physics = TaskConfig().physics_for(BRUCE)
    for terrain in (rough(0.03, seed=3), gaps((0.2,), first_x_m=0.3)):
        c, w = MujocoBatch(BRUCE, 2, 0.02, physics, 1, terrain), WarpBatch(BRUCE, 2, 0.02, physics, 0, terrain)
        xy = torch.stack(torch.meshgrid(torch.linspace(-0.4, 0.9, 14), torch.linspace(-0.3, 0.3, 5),
                                        indexing="ij"), -1).reshape(1, -1, 2).repeat(2, 1, 1)
        torch.testing.assert_close(w.ground_heights(xy), c.ground_heights(xy), atol=1e-4, rtol=0)
        for sim in (c, w):
            for _ in range(25):
                sim.step(torch.tensor(BRUCE.nominal_pose_rad).repeat(2, 1))
        torch.testing.assert_close(w.state().base_pos, c.state().base_pos, atol=5e-3, rtol=0)
