"""Turning, a yaw-rate command for LS: each footstep's heading advances omega T_d and the step is
taken in that heading's frame; the controller integrates the heading command the heading reward
tracks; the policy observes the yaw rate; without turning trained nothing of this draws or changes."""

from __future__ import annotations

import math

import pytest
import torch

from footfall.controller.controller import CommandRanges, ControllerConfig, FootstepController
from footfall.controller.observations import observation_terms
from footfall.errors import ConfigError
from footfall.planners import LinearStepPlanner
from footfall.robot.spec import load_robot
from footfall.task.config import TaskConfig

from conftest import bruce_ls
from test_planners import F64, lateral_in_heading, make_input

BRUCE = load_robot("bruce")


def test_the_footstep_heading_advances_omega_td_and_the_step_is_taken_in_that_frame():
    cfg = bruce_ls(regulator=False, hold_position=False)
    omega, t_d, heading = 1.2, 0.3, 0.4
    inp = make_input(1, cmd_vel=torch.tensor([[0.2, 0.0]], dtype=F64), heading=torch.tensor([heading], dtype=F64),
                     step_duration_s=torch.tensor([t_d], dtype=F64), yaw_rate=torch.tensor([omega], dtype=F64))
    target = LinearStepPlanner(cfg).plan(inp)[0]
    h = heading + omega * t_d
    assert float(target[2]) == pytest.approx(h)
    # stance at the origin: x_step = v_x T_d ahead and w_nominal to the left, both along the new heading
    ahead, left = 0.2 * t_d, cfg.w_nominal_m
    assert float(target[0]) == pytest.approx(ahead * math.cos(h) - left * math.sin(h))
    assert float(target[1]) == pytest.approx(ahead * math.sin(h) + left * math.cos(h))


def test_without_a_yaw_rate_the_target_is_bit_for_bit_the_one_without_turning():
    cfg = bruce_ls()
    fields = dict(cmd_vel=torch.tensor([[0.43, -0.11]], dtype=F64), heading=torch.tensor([0.7], dtype=F64),
                  step_vel=torch.tensor([[0.3, 0.05]], dtype=F64), stance_foot_pos=torch.tensor([[0.1, -0.2, 0.0]],
                                                                                              dtype=F64))
    plain = LinearStepPlanner(cfg).plan(make_input(1, **fields))
    zero = LinearStepPlanner(cfg).plan(make_input(1, yaw_rate=torch.zeros(1, dtype=F64), **fields))
    assert torch.equal(plain, zero)


def _walk_in_place(omega: float, steps: int, t_d: float = 0.25):
    """A robot whose feet land exactly on their LS targets, turning in place: the footholds."""
    cfg = bruce_ls(regulator=False, hold_position=False)
    planner = LinearStepPlanner(cfg)
    w = cfg.w_nominal_m
    feet = {True: torch.tensor([0.0, w / 2, 0.0], dtype=F64), False: torch.tensor([0.0, -w / 2, 0.0], dtype=F64)}
    heading, left_swing, footholds = 0.0, True, []
    for _ in range(steps):
        inp = make_input(1, swing_is_left=torch.tensor([left_swing]), heading=torch.tensor([heading], dtype=F64),
                         stance_foot_pos=feet[not left_swing][None], yaw_rate=torch.tensor([omega], dtype=F64),
                         step_duration_s=torch.tensor([t_d], dtype=F64))
        target = planner.plan(inp)[0]
        footholds.append((left_swing, target.clone(), feet[not left_swing].clone()))
        feet[left_swing] = torch.tensor([float(target[0]), float(target[1]), 0.0], dtype=F64)
        heading += omega * t_d
        left_swing = not left_swing
    return cfg, footholds, heading


def test_turning_in_place_turns_the_feet_by_omega_td_a_step_and_keeps_them_apart_and_near():
    omega, steps, t_d = 1.0, 12, 0.25  # 3 rad in 3 s
    cfg, footholds, heading = _walk_in_place(omega, steps, t_d)
    assert heading == pytest.approx(omega * steps * t_d)
    for k, (left, target, stance) in enumerate(footholds):
        assert float(target[2]) == pytest.approx(omega * (k + 1) * t_d)
        side = 1.0 if left else -1.0
        # the swing foot is w_nominal to its own side of the stance foot across the new heading
        lateral = float(lateral_in_heading(target[None, :2], stance[None, :2], target[2:3])[0])
        assert side * lateral == pytest.approx(cfg.w_nominal_m) and side * lateral >= cfg.w_min_m
        assert float(torch.linalg.norm(target[:2])) < cfg.w_nominal_m  # it turns near where it stood


def test_the_controller_integrates_the_heading_command_and_the_policy_observes_the_yaw_rate():
    ctrl = FootstepController(BRUCE, 2, LinearStepPlanner(bruce_ls()), ControllerConfig())
    ctrl.set_command(torch.arange(2), torch.zeros(2, 2), torch.full((2,), 0.25), yaw_rate=torch.tensor([0.5, -1.0]))

    class State:  # what advance and the observation read
        n = 2
        base_pos = torch.tensor([[0.0, 0.0, 0.45]] * n)
        base_quat = torch.tensor([[1.0, 0.0, 0.0, 0.0]] * n)
        base_lin_vel = torch.zeros(n, 3)
        base_ang_vel = torch.zeros(n, 3)
        com_pos = torch.tensor([[0.0, 0.0, 0.4]] * n)
        foot_pos = torch.tensor([[[0.0, -0.07, 0.0], [0.0, 0.07, 0.0]]] * n)
        foot_yaw = torch.zeros(n, 2)
        joint_pos = torch.zeros(n, BRUCE.num_joints)
        joint_vel = torch.zeros(n, BRUCE.num_joints)

    for _ in range(25):  # half a second
        ctrl.advance(State)
    assert ctrl.heading.tolist() == pytest.approx([0.25, -0.5], abs=1e-6)
    assert observation_terms(State, ctrl)["velocity_command"][:, 2].tolist() == [0.5, -1.0]


def test_lipm_plans_no_turns():
    turning = ControllerConfig(ranges=CommandRanges(yaw_rate_radps=(-1.0, 1.0)))
    with pytest.raises(ConfigError, match="LIPM plans no turns"):
        TaskConfig(planner="lipm", controller=turning).validate()
    TaskConfig(planner="ls", controller=turning).validate()


def test_training_with_turning_draws_yaw_rates_in_the_range_and_restarts_facing_x():
    from footfall.task.env import WalkingEnv

    turning = ControllerConfig(ranges=CommandRanges(yaw_rate_radps=(-1.0, 1.0)))
    env = WalkingEnv(TaskConfig(planner="ls", controller=turning, num_envs=64, num_threads=1, seed=3))
    rates = env.ctrl.yaw_rate
    assert rates.abs().max() <= 1.0 and (rates == 0).any() and (rates != 0).sum() > 32
    env.ctrl.heading[:] = 2.0
    env._reset(torch.arange(4))
    assert env.ctrl.heading[:4].tolist() == [0.0] * 4 and env.ctrl.heading[4:].eq(2.0).all()
    plain = WalkingEnv(TaskConfig(planner="ls", num_envs=64, num_threads=1, seed=3))
    assert plain.ctrl.yaw_rate.eq(0).all()


def test_a_yaw_rate_for_a_policy_trained_without_turning_is_one_line_exit_2(capsys):
    from footfall.cli import main

    assert main(["play", "--policy", "ls", "--yaw-rate", "0.5", "--seconds", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("footfall play: error: yaw rate = 0.5 is outside the trained range [0, 0] "
                   "(it was trained without turning)")



def test_a_command_drawn_at_a_touchdown_plans_the_swing_that_starts_for_it(monkeypatch):
    """--step-command-resample-prob: footsteps that change step by step (the footstep-plan policy's
    training), each planned for the command the robot observes during that swing."""
    from footfall.task.env import WalkingEnv

    turning = ControllerConfig(ranges=CommandRanges(yaw_rate_radps=(-1.0, 1.0)))
    env = WalkingEnv(TaskConfig(planner="ls", controller=turning, num_envs=16, num_threads=1, seed=5,
                                step_command_resample_prob=1.0, start_at_command=False))
    ctrl, planned, changed = env.ctrl, {}, 0
    plan = ctrl.planner.plan

    def recording(inp):
        for row, i in enumerate(inp.env_ids.tolist()):
            planned[i] = (inp.cmd_vel[row].clone(), inp.yaw_rate[row].clone())
        return plan(inp)
    monkeypatch.setattr(ctrl.planner, "plan", recording)
    touched = 0
    for _ in range(20):  # at least one touchdown each (T_d <= 0.4 s)
        before, planned = ctrl.cmd_vel.clone(), {}
        _, _, done, _ = env.step(torch.zeros(16, BRUCE.num_joints))
        for i, (cmd, yaw_rate) in planned.items():
            if done[i]:
                continue  # a reset plans for its own new command
            touched += 1
            assert torch.equal(cmd, ctrl.cmd_vel[i]) and torch.equal(yaw_rate, ctrl.yaw_rate[i])
            changed += not torch.equal(ctrl.cmd_vel[i], before[i])  # drawn anew (a zero command may repeat)
    assert touched >= 16 and changed >= 0.8 * touched


def test_without_resampling_at_touchdowns_nothing_is_drawn_there(monkeypatch):
    from footfall.task.env import WalkingEnv

    env = WalkingEnv(TaskConfig(planner="ls", num_envs=8, num_threads=1, seed=5))
    monkeypatch.setattr(env, "_resample_at_touchdown", lambda *_: pytest.fail("drew at a touchdown"))
    for _ in range(20):
        env.step(torch.zeros(8, BRUCE.num_joints))
    assert int(env.ctrl.steps_taken.sum()) >= 8


def test_a_policy_trained_to_turn_loads_with_its_yaw_rate_range(tmp_path):
    """The checkpoint records the trained range; the loaded policy checks commands against it."""
    from footfall.controller.policy import load_policy
    from footfall.evaluation.rollout import check_commands
    from footfall.training.ppo_config import PPOConfig
    from footfall.training.train import CHECKPOINT, Trainer

    turning = ControllerConfig(ranges=CommandRanges(yaw_rate_radps=(-1.5, 1.5)))
    Trainer(TaskConfig(planner="ls", controller=turning, num_envs=4, num_threads=1),
            PPOConfig(num_steps_per_env=4, num_mini_batches=1, num_learning_epochs=1), tmp_path).learn(1, log=print)
    policy = load_policy(tmp_path / CHECKPOINT)
    assert policy.controller_config().ranges.yaw_rate_radps == (-1.5, 1.5)
    check_commands(policy, torch.zeros(1, 2), torch.tensor([0.25]), torch.tensor([1.2]))
    with pytest.raises(Exception, match="outside the trained range"):
        check_commands(policy, torch.zeros(1, 2), torch.tensor([0.25]), torch.tensor([1.6]))


def test_a_heading_jump_turns_the_heading_command_within_j_at_the_draws_at_touchdowns_only():
    """--heading-jump-rad: the robot is told to face a heading it does not face, and the swing that
    starts is planned in that heading's frame."""
    from footfall.task.env import WalkingEnv

    turning = ControllerConfig(ranges=CommandRanges(yaw_rate_radps=(-1.0, 1.0)))
    env = WalkingEnv(TaskConfig(planner="ls", controller=turning, num_envs=16, num_threads=1, seed=5,
                                step_command_resample_prob=1.0, heading_jump_rad=0.4, start_at_command=False))
    ctrl, jumps = env.ctrl, []
    for _ in range(20):
        before, rate = ctrl.heading.clone(), ctrl.yaw_rate.clone()
        _, _, done, _ = env.step(torch.zeros(16, BRUCE.num_joints))
        # what the heading does besides integrating the yaw rate it had
        step = torch.remainder(ctrl.heading - before - rate * ctrl.cfg.control_dt_s + math.pi, 2 * math.pi) - math.pi
        jumps += step[~done].abs().tolist()
    jumped = [j for j in jumps if j > 1e-5]
    assert jumped and max(jumped) <= 0.4 + 1.1 * ctrl.cfg.control_dt_s  # and the new yaw rate's first period
    assert len(jumped) >= 16


def test_a_heading_jump_needs_turning_and_draws_at_touchdowns():
    turning = ControllerConfig(ranges=CommandRanges(yaw_rate_radps=(-1.0, 1.0)))
    with pytest.raises(ConfigError, match="--heading-jump-rad"):
        TaskConfig(planner="ls", controller=turning, heading_jump_rad=0.3).validate()
    with pytest.raises(ConfigError, match="--heading-jump-rad"):
        TaskConfig(planner="ls", step_command_resample_prob=0.3, heading_jump_rad=0.3).validate()
    TaskConfig(planner="ls", controller=turning, step_command_resample_prob=0.3, heading_jump_rad=0.3).validate()


def test_a_fine_tune_onto_turning_starts_the_yaw_rate_input_at_the_new_commands_spread():
    """A parent never commanded a yaw rate: its normaliser's std there is the noise's (0.1 / sqrt(3));
    the fine-tune's starts at a uniform draw's over the new range, and nothing else changes."""
    from footfall.controller.observations import obs_dim, terms
    from footfall.training.fine_tune import fit_normaliser_to_new_commands
    from footfall.training.train import policy_meta
    from footfall.training.ppo_config import PPOConfig

    n = obs_dim(BRUCE.num_joints)
    stats = {"obs_normalizer._mean": torch.zeros(1, n), "obs_normalizer._var": torch.full((1, n), 0.0033),
             "obs_normalizer._std": torch.full((1, n), 0.0577)}
    parent = {"meta": policy_meta(TaskConfig(planner="ls"), PPOConfig()),
              "actor_state_dict": {k: v.clone() for k, v in stats.items()},
              "critic_state_dict": {k: v.clone() for k, v in stats.items()}}
    turning = TaskConfig(planner="ls", controller=ControllerConfig(ranges=CommandRanges(yaw_rate_radps=(-1.5, 1.5))))
    assert fit_normaliser_to_new_commands(parent, turning) == ["yaw_rate_radps"]
    names = [t.name for t in terms(BRUCE.num_joints) for _ in range(t.dim)]
    yaw = [i for i, name in enumerate(names) if name == "velocity_command"][2]
    for key in ("actor_state_dict", "critic_state_dict"):
        std = parent[key]["obs_normalizer._std"][0]
        assert std[yaw].item() == pytest.approx(3.0 / math.sqrt(12))
        assert parent[key]["obs_normalizer._var"][0, yaw].item() == pytest.approx(0.75)
        assert torch.equal(torch.cat([std[:yaw], std[yaw + 1:]]), torch.full((n - 1,), 0.0577))
    # a run that does not turn: untouched
    assert fit_normaliser_to_new_commands(parent, TaskConfig(planner="ls")) == []


def test_a_random_start_heading_starts_the_base_and_the_heading_command_facing_one_way():
    from footfall.geometry import yaw_of
    from footfall.task.env import WalkingEnv

    turning = ControllerConfig(ranges=CommandRanges(yaw_rate_radps=(-1.0, 1.0)))
    env = WalkingEnv(TaskConfig(planner="ls", controller=turning, num_envs=64, num_threads=1, seed=3,
                                random_start_heading=True))
    base = yaw_of(env.sim.state().base_quat)
    assert torch.allclose(env.ctrl.heading, base, atol=1e-5)
    assert base.min() < -2.5 and base.max() > 2.5  # every way round, not only x
    with pytest.raises(ConfigError, match="--random-start-heading"):
        TaskConfig(planner="ls", random_start_heading=True).validate()
