"""Each configuration's planner on the two walker models of `planners.stability`: what it asks of a
walker that lands exactly on its targets, recorded in study.json beside the trained policies."""

from __future__ import annotations

STABILITY_STEP_DURATIONS_S = (0.2, 0.25, 0.3, 0.4)
STABILITY_CMD_MPS = 0.5


def stability(task) -> dict:
    """The configuration's planner on the two walker models of `planners.stability`, at 0.5 m/s from
    0.05 m/s too fast (BRUCE's; another robot's scaled: robot/scaling.py): per step duration the
    per-step factor on a speed error (< 1 converges) and the speed after 40 steps, m/s."""
    import torch

    from footfall.planners import make_planner
    from footfall.planners.stability import Walker, step_contraction, walk
    from footfall.robot.scaling import SPEED, TIME
    from footfall.robot.spec import load_robot

    robot = load_robot(task.robot)
    scale = robot.scale
    planner = make_planner(task.planner, task.planner_config_for(robot))
    t = torch.tensor(scale(TIME, STABILITY_STEP_DURATIONS_S))
    out = {}
    for model in ("lipm", "kinematic"):
        vx = walk(planner, model, t, scale(SPEED, STABILITY_CMD_MPS), Walker.of(robot),
                  vx_error_mps=scale(SPEED, 0.05))
        out[model] = {"factor": step_contraction(vx).tolist(), "speed_mps": vx[:, -2:].mean(-1).tolist()}
    return out
