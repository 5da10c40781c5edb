"""The training task as rsl_rl sees it: shapes, logging, resets, and robustness to blow-ups."""

import numpy as np
import pytest
import torch

from footfall.controller.observations import obs_dim
from footfall.planners import PLANNERS
from footfall.task import rewards as R
from footfall.task.config import TaskConfig
from footfall.task.env import WalkingEnv
from footfall.robot.spec import load_robot

BRUCE = load_robot("bruce")


@pytest.mark.parametrize("planner", PLANNERS)
def test_env_steps_with_vecenv_shapes_and_per_term_logs(planner):
    env = WalkingEnv(TaskConfig(planner=planner, num_envs=8, num_threads=1))
    obs = env.get_observations()
    assert obs["policy"].shape == obs["critic"].shape == (8, obs_dim(BRUCE.num_joints))
    for _ in range(30):
        obs, reward, done, extras = env.step(0.3 * torch.randn(8, 10))
    assert reward.shape == done.shape == (8,) and torch.isfinite(reward).all()
    assert torch.isfinite(obs["policy"]).all()
    assert {f"rew/{name}" for name in R.TERMS} <= set(extras["log"])
    assert extras["time_outs"].dtype == torch.bool
    # actor noise is on, critic copy is clean: they differ, but only by the noise bound
    diff = (obs["policy"] - obs["critic"]).abs()
    assert diff.max() > 0 and diff.max() <= 0.5 + 1e-6


@pytest.mark.parametrize("array, dof", [("_qpos64", 2), ("_qvel64", 0)])
def test_a_non_finite_simulation_is_reset_counted_and_training_goes_on(array, dof):
    """MuJoCo resets a bad state itself (to a finite qpos0) and reports it in its warning counts;
    DOF 0 is where it usually reports, and the warning's DOF index is then 0 as well."""
    env = WalkingEnv(TaskConfig(num_envs=4, num_threads=1))
    env.step(torch.zeros(4, 10))
    getattr(env.sim, array)[2, dof] = np.nan  # blow up robot 2's state
    obs, reward, done, extras = env.step(torch.zeros(4, 10))
    assert float(extras["log"]["metrics/nonfinite_resets"]) == 1.0
    assert bool(done[2]) and not bool(extras["time_outs"][2])
    assert float(reward[2]) == 0.0
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(reward).all()
    assert float(env.sim.state().base_pos[2, 2]) == pytest.approx(0.42, abs=0.01)  # back at home
    env.step(torch.zeros(4, 10))  # and it keeps stepping


def test_a_world_whose_model_keeps_failing_is_taken_out_and_every_world_failing_ends_the_run():
    """A NaN friction makes a world fail at every step after each reset: counted as non-finite
    resets it would go on forever, in silence."""
    from footfall.errors import RunError

    env = WalkingEnv(TaskConfig(num_envs=4, num_threads=1, episode_length_s=0.2))  # every episode short
    env.sim._friction[2, :, 0] = np.nan
    env.sim.batch.set_const()
    steps = [env.step(0.3 * torch.randn(4, 10)) for _ in range(25)]
    reports = [s[3]["retired"] for s in steps if "retired" in s[3]]
    assert reports == [{2: "its model's geom_friction is not finite"}]  # once
    assert env.retired.tolist() == [False, False, True, False]
    after = steps[5:]
    assert sum(float(s[3]["log"]["metrics/nonfinite_resets"]) for s in after) == 0  # no longer reset
    assert not any(bool(s[2][2]) for s in after) and all(float(s[1][2]) == 0.0 for s in after)
    assert any(bool(s[2][0]) for s in after)  # the others still end their episodes and are reset
    assert all(torch.isfinite(s[0]["policy"]).all() for s in steps)

    env = WalkingEnv(TaskConfig(num_envs=2, num_threads=1))
    env.sim._friction[:, :, 0] = np.nan
    env.sim.batch.set_const()
    with pytest.raises(RunError, match="every world's simulation fails again right after its reset"):
        for _ in range(10):
            env.step(torch.zeros(2, 10))


def test_episodes_time_out_at_the_configured_length():
    env = WalkingEnv(TaskConfig(num_envs=2, num_threads=1, episode_length_s=0.2))  # 10 control periods
    steps = [env.step(torch.zeros(2, 10)) for _ in range(20)]
    timed_out = [bool(s[3]["time_outs"].all()) for s in steps]
    fell = [bool((s[2] & ~s[3]["time_outs"]).any()) for s in steps]
    assert not any(fell)
    assert [i for i, t in enumerate(timed_out) if t] == [9, 19]  # the 10th step, then 10 after the reset


def test_commands_are_sampled_inside_the_trained_ranges():
    env = WalkingEnv(TaskConfig(num_envs=256, num_threads=1))
    r = env.cfg.controller.ranges
    v, t = env.ctrl.cmd_vel, env.ctrl.step_duration_s
    assert (v[:, 0] >= r.vx_mps[0]).all() and (v[:, 0] <= r.vx_mps[1]).all()
    assert (v[:, 1] >= r.vy_mps[0]).all() and (v[:, 1] <= r.vy_mps[1]).all()
    assert (t >= 0.2).all() and (t <= 0.4).all() and t.std() > 0.03
    assert 0.02 < float((v.abs().sum(-1) == 0).float().mean()) < 0.25  # some step-in-place commands


def test_command_curriculum_starts_small_and_widens_only_after_good_tracking():
    from footfall.task.config import CommandCurriculum

    cfg = TaskConfig(num_envs=64, num_threads=1, zero_command_prob=0.0,
                     command_curriculum=CommandCurriculum(enabled=True, start_scale=0.3, step=0.1, promote_at=0.7))
    env = WalkingEnv(cfg)
    lo, hi = env.cfg.controller.ranges.vx_mps  # BRUCE's, filled in for its robot
    assert float(env.ctrl.cmd_vel[:, 0].min()) >= 0.3 * lo - 1e-6 and float(env.ctrl.cmd_vel[:, 0].max()) <= 0.3 * hi + 1e-6
    assert float(env.ctrl.cmd_vel[:, 0].max()) > 0.15 * hi  # the shrunk range is sampled, not a constant
    finished = torch.zeros(64, dtype=torch.bool)
    finished[:4] = True
    env.episode_length_buf[:] = 100
    env._episode_velocity_reward[:] = 2.0 * 100 * 0.6  # 60 % of the maximum: not yet
    env._update_command_scale(finished)
    assert env.command_scale == pytest.approx(0.3)
    env._episode_velocity_reward[:] = 2.0 * 100 * 0.8
    env._update_command_scale(finished)
    assert env.command_scale == pytest.approx(0.4)
    for _ in range(10):
        env._update_command_scale(finished)
    assert env.command_scale == 1.0


def test_random_episode_starts_spread_the_first_resets():
    env = WalkingEnv(TaskConfig(num_envs=64, num_threads=1, random_episode_start=True))
    starts = env.episode_length_buf
    assert starts.min() >= 0 and starts.max() < env.max_episode_length
    assert len(starts.unique()) > 32


@pytest.mark.parametrize("start_at_command", [False, True])
def test_episodes_start_at_rest_or_moving_at_the_command(start_at_command):
    """--start-at-command: the whole robot starts at its commanded velocity (world frame), legs
    included; by default it starts at rest."""
    from footfall.geometry import from_heading_frame

    env = WalkingEnv(TaskConfig(num_envs=6, num_threads=1, start_at_command=start_at_command, zero_command_prob=0.0))
    s = env.sim.state()
    expected = from_heading_frame(env.ctrl.cmd_vel, env.ctrl.heading) if start_at_command else torch.zeros(6, 2)
    torch.testing.assert_close(s.base_lin_vel[:, :2], expected, atol=1e-5, rtol=0)
    assert float(s.joint_vel.abs().max()) < 1e-6  # the legs move with the base, not about it
    if start_at_command:
        assert float(expected.norm(dim=-1).min()) > 0.0


def test_the_push_curriculum_raises_a_robots_pushes_as_it_survives_them():
    """Levels from --randomization.push-velocity-mps to the test's 1.5 m/s: up after a time-out,
    down after a fall, and each robot pushed within its own level's U[-v_k, v_k]."""
    from footfall.task.config import PushCurriculum, Randomization

    cfg = TaskConfig(num_envs=4, num_threads=1, randomization=Randomization(push_velocity_mps=0.5),
                     push_curriculum=PushCurriculum(levels=3, max_velocity_mps=1.5))
    env = WalkingEnv(cfg)
    assert env._push_velocity_mps.tolist() == pytest.approx([0.5, 1.0, 1.5])
    ids = torch.arange(4)
    survived = torch.tensor([True, True, False, False])
    fell = torch.tensor([False, False, True, False])
    env._update_push_levels(ids, fell, survived)
    assert env.push_level.tolist() == [1, 1, 0, 0]
    for _ in range(3):
        env._update_push_levels(ids, fell, survived)
    assert env.push_level.tolist() == [2, 2, 0, 0]  # capped at the top level, floored at 0

    kicks = []
    env.sim.add_base_velocity = lambda which, dv: kicks.append((which.clone(), dv.clone()))
    env.push_level[:] = torch.tensor([0, 1, 2, 2])
    dv = torch.zeros(4, 2)
    for _ in range(200):
        env.episode_length_buf[:] = env._push_every
        env._push()
        which, kick = kicks[-1]
        dv = torch.maximum(dv, kick.abs())
    bound = torch.tensor([0.5, 1.0, 1.5, 1.5])
    assert (dv <= bound[:, None] + 1e-6).all() and (dv > 0.9 * bound[:, None]).all()
