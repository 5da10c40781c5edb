"""Fine-tuning onto commands the parent run was never given.

A policy trained without turning has only ever observed a yaw-rate command of 0 plus its training
noise: its observation normaliser holds a standard deviation of about the noise (0.06 rad/s), so
a fine-tune at 1.5 rad/s would feed the networks an input 25 standard deviations out. Where the
new run commands a yaw rate its parent never did, that input's statistics start as the new
command's: the mean and variance of a uniform draw over the trained range. The normaliser then
goes on updating as usual."""

from __future__ import annotations

from footfall.controller.observations import terms
from footfall.robot.spec import load_robot
from footfall.task.config import TaskConfig

YAW_RATE = 2  # velocity_command's entries: v_x, v_y, yaw rate


def _offset(name: str, num_joints: int) -> int:
    start = 0
    for term in terms(num_joints):
        if term.name == name:
            return start
        start += term.dim
    raise KeyError(name)


def fit_normaliser_to_new_commands(parent: dict, task: TaskConfig) -> list[str]:
    """Set, in the parent checkpoint `parent` (in place), the observation normaliser's statistics of
    each command `task` trains that the parent's task never did; the names of those commands."""
    ranges = task.for_robot(load_robot(task.robot)).controller.ranges
    parent_ranges = parent["meta"]["task"]["controller"]["ranges"]
    if not ranges.turning or any(parent_ranges.get("yaw_rate_radps") or ()):
        return []
    lo, hi = ranges.yaw_rate_radps
    index = _offset("velocity_command", len(parent["meta"]["joints"])) + YAW_RATE
    for key in ("actor_state_dict", "critic_state_dict"):
        state = parent[key]
        if "obs_normalizer._mean" not in state:
            continue
        var = (hi - lo) ** 2 / 12
        state["obs_normalizer._mean"][..., index] = (lo + hi) / 2
        state["obs_normalizer._var"][..., index] = var
        state["obs_normalizer._std"][..., index] = var ** 0.5
    return ["yaw_rate_radps"]
