"""The policies shipped inside the package walk, in the training simulator and sim-to-sim."""

import math

import numpy as np
import pytest
import torch

from footfall.controller.observations import layout_id
from footfall.controller.policy import load_policy, training_cost
from footfall.evaluation.rollout import make_sim, rollout
from footfall.evaluation.walking_bar import run_check, walking_bar
from footfall.planners import PLANNERS
from footfall.policies import BRUCE_POLICIES, ROBOT_PAIRS, SHIPPED, resolve
from footfall.robot.spec import load_robot
from footfall.task.config import TaskConfig
from footfall.training.ppo_config import PPOConfig
from footfall.training.train import _config_changes, policy_meta

from conftest import needs_robot

BRUCE = load_robot("bruce")

# Trained from scratch with the defaults, checked at the end of the default budget: (robot, planner, policy).
BAR_HOLDERS = [("bruce", "ls", "ls"), ("bruce", "lipm", "lipm")] + [
    (robot, planner, name) for robot, pair in ROBOT_PAIRS.items() for planner, name in pair.items()]


@pytest.mark.parametrize("name", BRUCE_POLICIES)
def test_shipped_policy_metadata_records_how_it_was_made(name):
    policy = load_policy(resolve(name))
    meta = policy.meta
    assert policy.planner == name.split("_")[0] and meta["obs_layout"] == layout_id(BRUCE.num_joints)
    assert policy.planner == "lipm" or policy.planner_config().regulator == (name == "ls_regulator")
    assert (meta["task"].get("terrain", {}).get("levels", 0) > 0) == (name in ("ls_rough", "ls_gaps", "ls_robust"))
    assert (meta["task"].get("terrain", {}).get("kind", "rough") == "gaps") == (name == "ls_gaps")
    assert (meta["task"].get("push_curriculum", {}).get("levels", 0) > 0) == (name == "ls_robust")
    assert meta["command"].startswith("footfall train") and meta["git_commit"]
    cost = training_cost(meta)  # its own run and the runs it was fine-tuned from
    assert cost["samples"] > 1e7 and cost["wall_clock_s"] > 600 and cost["iterations"] >= 500
    assert policy.controller_config().ranges.step_duration_s == (0.2, 0.4)


@pytest.mark.parametrize("robot,planner,name", BAR_HOLDERS)
def test_the_paper_policies_are_of_todays_defaults_at_the_end_of_their_budget(robot, planner, name):
    """What `footfall train --robot ROBOT --planner PLANNER` makes today: a change of a training
    default reships them. The other planner's settings are recorded too but take no part."""
    needs_robot(robot)
    meta = load_policy(resolve(name)).meta
    today = policy_meta(TaskConfig(planner=planner, robot=robot), PPOConfig())
    others = tuple(f"task.{other}." for other in PLANNERS if other != planner)
    assert [key for key in _config_changes(meta, today, today) if not key.startswith(others)] == []
    assert meta["iterations"] == PPOConfig().max_iterations and "init_from" not in meta


@pytest.mark.parametrize("sim", ["mujoco", "pybullet"])
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_walks_forward_without_falling(name, sim):
    for robot, pair in ROBOT_PAIRS.items():
        if name in pair.values():
            needs_robot(robot)
    policy = load_policy(resolve(name))
    seconds, settle, vx = 4.0, 1.0, 0.5
    log = rollout(policy, make_sim(sim, 1, policy), torch.tensor([[vx, 0.0]]), torch.tensor([0.25]), seconds, settle)
    assert not log.fell[0]
    advance = float(log.final_xy[0, 0] - log.start_xy[0, 0])
    assert advance > 0.6 * vx * (seconds - settle)  # at least 60 % of the commanded distance
    assert np.mean(log.footstep_error_m[0]) < 0.05  # it walks on its footsteps


@pytest.mark.parametrize("sim", ["mujoco", pytest.param("pybullet", marks=pytest.mark.slow)])
@pytest.mark.parametrize("robot,planner,name", BAR_HOLDERS)
def test_the_paper_policies_pass_the_walking_bar(robot, planner, name, sim):
    """The contract of what ships: `footfall check NAME --require-bar`, all ten commands for 20 s
    (another robot: its commands and limits scaled from BRUCE's)."""
    needs_robot(robot)
    report = run_check(name, sim=sim)
    assert report["robot"] == robot
    failed = [c["criterion"] for c in walking_bar(report) if not c["passed"]]
    assert not failed, failed


@pytest.mark.slow
@pytest.mark.parametrize("plan_name", ["stones", "arc90", "turn180"])
def test_the_plan_policy_walks_each_bar_plan_in_pybullet_within_the_bar(plan_name):
    """ls_plans' bar, sim-to-sim: no fall, each footstep's touchdown within 6 cm of its target, 2.5 cm
    on average (`footfall eval plan --policy ls_plans --plan NAME --sim pybullet` reports the same)."""
    from footfall.evaluation.rollout import walk_plan
    from footfall.planners.plan import load_plan

    policy, plan = load_policy(resolve("ls_plans")), load_plan(plan_name)
    log = walk_plan(policy, make_sim("pybullet", 1, policy), plan, stop_s=0.5)
    assert not log.fell[0]
    td = np.array(log.touchdowns[0][1:len(plan.footsteps) + 1])
    error = np.hypot(td[:, 1] - td[:, 3], td[:, 2] - td[:, 4])
    assert len(td) == len(plan.footsteps) and error.mean() <= 0.025 and error.max() <= 0.06, error.round(3)


@pytest.mark.slow
def test_the_plan_policy_walks_to_a_goal_behind_it_and_stops_within_3_cm_and_0_1_rad(tmp_path):
    """A half turn on the spot, then 1 m: the hardest of `footfall eval goal`'s default goals."""
    from footfall.experiments import goal
    from footfall.experiments.run import run_experiment

    cfg = goal.Config(goals_x_m=(-1.0,), goals_y_m=(0.0,), goals_yaw_rad=(math.pi,))
    s = run_experiment("goal", "ls_plans", "pybullet", cfg, tmp_path, show_progress=False)["summary"]
    assert s["falls"] == 0 and s["position_error_max_m"] <= 0.03 and s["heading_error_max_rad"] <= 0.1, s


@pytest.mark.parametrize("sim", ["mujoco", pytest.param("pybullet", marks=pytest.mark.slow)])
def test_the_plan_policy_keeps_the_walking_bar(sim):
    """Trained on plans and turns, ls_plans still walks LS's own footsteps: `footfall check ls_plans --require-bar`."""
    report = run_check("ls_plans", sim=sim)
    failed = [c["criterion"] for c in walking_bar(report) if not c["passed"]]
    assert not failed, failed
