"""Adding a planner is one `register_planner` call: the task, `footfall train`, `footfall eval`, the
walking bar and the policy loader read the one registry (footfall/planners/__init__.py)."""

import json
import signal
from dataclasses import dataclass
from typing import ClassVar

import pytest
import torch

from footfall.cli import main
from footfall.controller.policy import load_policy
from footfall.evaluation.walking_bar import BAR_VELOCITY_MAE_MPS, run_check, walking_bar
from footfall.geometry import from_heading_frame
from footfall.planners import PLANNERS, StepPlanner, make_planner, register_planner
from footfall.planners.base import swing_side
from footfall.robot.scaling import described, for_robot
from footfall.robot.spec import load_robot
from footfall.task.config import TaskConfig
from footfall.validation import POSITIVE


@dataclass
class FixedStepConfig:
    width_m: float | None = described("steps.nominal_width_m")  # None: the robot's, filled by for_robot

    DOMAINS: ClassVar = {"width_m": (POSITIVE,)}

    def for_robot(self, robot):
        return for_robot(self, robot)


class FixedStepPlanner(StepPlanner):
    """The swing foot lands v T_d ahead of the stance foot and width_m beside it (heading frame)."""

    name = "fixed"
    reading = "fixed: stance foot + (v_x T_d, s width_m + v_y T_d) in the heading frame"

    def __init__(self, cfg: FixedStepConfig):
        self.cfg = cfg

    def plan(self, inp):
        side = swing_side(inp.swing_is_left, inp.cmd_vel)
        step = torch.stack([inp.cmd_vel[:, 0] * inp.step_duration_s,
                            side * self.cfg.width_m + inp.cmd_vel[:, 1] * inp.step_duration_s], -1)
        xy = inp.stance_foot_pos[:, :2] + from_heading_frame(step, inp.heading)
        return torch.cat([xy, inp.heading[:, None]], -1)


@pytest.fixture
def fixed_planner():
    register_planner("fixed", FixedStepPlanner, FixedStepConfig, 0.08)
    yield
    del PLANNERS["fixed"]


def test_a_name_is_registered_once_and_a_config_needs_for_robot(fixed_planner):
    with pytest.raises(ValueError, match="registered already"):
        register_planner("fixed", FixedStepPlanner, FixedStepConfig, 0.08)

    @dataclass
    class NoRobot:
        width_m: float = 0.1
    with pytest.raises(TypeError, match="for_robot"):
        register_planner("other", FixedStepPlanner, NoRobot, 0.08)
    assert "other" not in PLANNERS


def test_the_task_and_the_walking_bar_read_a_registered_planner(fixed_planner):
    task = TaskConfig(planner="fixed")
    assert task.planner_config() == FixedStepConfig() and task.planners["ls"].regulator is False
    assert BAR_VELOCITY_MAE_MPS["fixed"] == 0.08 and list(BAR_VELOCITY_MAE_MPS) == ["ls", "lipm", "fixed"]
    assert task.planner_config_for(load_robot("bruce")) == FixedStepConfig(width_m=0.14)  # the robot's feet apart
    assert isinstance(make_planner("fixed", FixedStepConfig(width_m=0.14)), FixedStepPlanner)


def test_a_registered_planner_trains_two_iterations_evaluates_and_walks_the_bar(fixed_planner, tmp_path, capsys):
    run, out = tmp_path / "run", tmp_path / "eval"
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}  # `footfall train` sets both
    try:
        status = main(["train", "--planner", "fixed", "--fixed.width-m", "0.15", "--num-envs", "8", "--iterations", "2",
                       "--check-every", "0", "--num-threads", "1", "--ppo.num-steps-per-env", "8",
                       "--ppo.num-mini-batches", "2", "--run-dir", str(run)])
    finally:
        for s, handler in handlers.items():
            signal.signal(s, handler)
    assert status == 0
    policy = load_policy(run / "checkpoint.pt")
    assert policy.planner == "fixed" and policy.planner_config() == FixedStepConfig(width_m=0.15)
    assert policy.meta["task"]["fixed"] == {"width_m": 0.15} and policy.meta["iterations"] == 2
    assert policy.meta["planner_reading"] == FixedStepPlanner.reading

    # `footfall eval` takes the planner's own overrides and records them
    assert main(["eval", "velocity", "--policy", str(run / "checkpoint.pt"), "--sim", "mujoco", "--steps", "2",
                 "--settle-s", "0.5", "--profile-seconds", "1", "--fixed.width-m", "0.16", "--out", str(out)]) == 0
    data = json.loads((out / "velocity.json").read_text())
    assert data["planner"] == "fixed" and data["planner_config"] == {"width_m": 0.16}

    bar = {c["key"]: c for c in walking_bar(run_check(policy, seconds=1.5, settle_s=0.5))}
    assert bar["velocity_mae_mps"]["limit"] == 0.08
    capsys.readouterr()
