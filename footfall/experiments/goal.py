"""`goal`: walk to a spot (x, y, heading) and stop there (beyond the paper; docs/plans.md).

For each goal, a pose of the feet's midpoint in the start frame (planners/plan.py), the robot plans
its footsteps with `plan_builder.to_goal` (turn to face the goal, walk straight to it, turn to the
goal's heading; the feet side by side at the end), walks the plan, then steps in place for `stop_s`
on its last footholds. Measured at the end: the midpoint of each foot's latest touchdown against
the goal (m), and the mean of the two feet's touchdown headings against the goal's heading (rad).
The simulators are deterministic: each goal is one trial.

Defaults for BRUCE: eight goals up to 2 m away, ahead, beside, behind and turned on the spot, at
T_d = 0.25 s; distances scale with the robot (robot/scaling.py). A policy that turns (trained with
`--controller.ranges.yaw-rate-radps`) walks them best; one that does not turns at its heading
command alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from footfall.evaluation.trials import RunSpec, Trial
from footfall.experiments.section import COUNT, POSITIVE, Row, Section
from footfall.planners.plan_builder import to_goal
from footfall.robot.scaling import LENGTH, TIME, scaled
from footfall.robot.spec import RobotSpec
from footfall.validation import at_least, within

NAME = "goal"
QUICK = {"goals_x_m": (1.0, 0.0), "goals_y_m": (0.5, 0.0), "goals_yaw_rad": (0.0, math.pi / 2)}
PAPER: dict = {}
PANELS = 1
TRIALS_OF_ROBOT = True  # a goal's plan is built for the robot's width and steps
POLICY_PLANNER = False  # the plan gives the footsteps: no --ls.* or --lipm.* fields


@dataclass
class Config:
    goals_x_m: tuple[float, ...] | None = scaled((1.0, 2.0, 1.0, 1.2, 0.0, -1.0, 0.0, 1.5), LENGTH)
    goals_y_m: tuple[float, ...] | None = scaled((0.0, 0.0, 1.0, -1.2, 0.6, 0.0, 0.0, -0.5), LENGTH)
    goals_yaw_rad: tuple[float, ...] = (0.0, 0.0, math.pi / 2, -math.pi / 4, 0.0, math.pi, math.pi / 2, 0.5)
    step_duration_s: float | None = scaled(0.25, TIME)
    stop_s: float = 2.0

    DOMAINS: ClassVar = {"goals_x_m": (within(-10.0, 10.0),), "goals_y_m": (within(-10.0, 10.0),),
                         "goals_yaw_rad": (within(-math.pi, math.pi),), "step_duration_s": (at_least(1e-3),),
                         "stop_s": (at_least(0.1),)}
    HELP: ClassVar = {
        "goals_x_m": "each goal's x, m, along the initial heading (one per goal)",
        "goals_y_m": "each goal's y, m, to the left (one per goal)",
        "goals_yaw_rad": "each goal's heading relative to the initial one, rad, in [-pi, pi] (one per goal)",
        "step_duration_s": "T_d of every step, s",
        "stop_s": "seconds of stepping in place after the plan, at least 0.1",
    }


def validate(cfg: Config, robot: RobotSpec) -> None:
    n = len(cfg.goals_x_m)
    if n == 0 or len(cfg.goals_y_m) != n or len(cfg.goals_yaw_rad) != n:
        raise ValueError(f"--goals-x-m, --goals-y-m and --goals-yaw-rad: one value per goal each (got "
                         f"{n}, {len(cfg.goals_y_m)} and {len(cfg.goals_yaw_rad)})")


def goals(cfg: Config) -> list[tuple[float, float, float]]:
    return list(zip(cfg.goals_x_m, cfg.goals_y_m, cfg.goals_yaw_rad))


def _key(goal: tuple[float, float, float]) -> str:
    return "({:g}, {:g}, {:g})".format(*goal)


def trials(cfg: Config, robot: RobotSpec) -> dict:
    out = {}
    for goal in goals(cfg):
        plan = to_goal(robot, *goal, step_duration_s=cfg.step_duration_s)
        out[_key(goal)] = ([Trial(0.0, 0.0, plan.step_duration_s)],
                           RunSpec(plan.duration_s + cfg.stop_s, settle_s=0.0, plan=plan))
    return out


def final_pose(touchdowns: list, touchdown_yaw_rad: list) -> tuple[np.ndarray, np.ndarray, float, float] | None:
    """From a run's touchdowns: the feet's midpoint (world, m) at each foot's latest touchdown and that
    of their targets, the mean of the two touchdown headings and of the target headings (rad); None
    before both feet have landed."""
    latest = {}
    for (foot, x, y, tx, ty), (yaw, target_yaw) in zip(touchdowns, touchdown_yaw_rad):
        latest[int(foot)] = (x, y, tx, ty, yaw, target_yaw)
    if len(latest) < 2:
        return None
    a, b = latest[0], latest[1]

    def mean_angle(p, q):
        return p + math.remainder(q - p, 2 * math.pi) / 2
    return (np.array([(a[0] + b[0]) / 2, (a[1] + b[1]) / 2]), np.array([(a[2] + b[2]) / 2, (a[3] + b[3]) / 2]),
            mean_angle(a[4], b[4]), mean_angle(a[5], b[5]))


def summarize(cfg: Config, results: dict, robot: RobotSpec) -> dict:
    rows = []
    for goal in goals(cfg):
        run = results[_key(goal)][0]
        pose = None if run["fell"] else final_pose(run["touchdowns"], run["touchdown_yaw_rad"])
        row = {"goal": list(goal), "distance_m": round(math.hypot(goal[0], goal[1]), 4), "fell": run["fell"],
               "fall_time_s": run["fall_time_s"], "position_error_m": None, "heading_error_rad": None}
        if pose is not None:
            mid, target, yaw, target_yaw = pose
            row.update(final_xy_m=mid.round(5).tolist(), goal_xy_m=target.round(5).tolist(),
                       position_error_m=round(float(np.hypot(*(mid - target))), 5),
                       heading_error_rad=round(abs(math.remainder(yaw - target_yaw, 2 * math.pi)), 5))
        rows.append(row)
    pos = [r["position_error_m"] for r in rows if r["position_error_m"] is not None]
    yaw = [r["heading_error_rad"] for r in rows if r["heading_error_rad"] is not None]
    return {"per_goal": rows, "falls": sum(r["fell"] for r in rows), "goals": len(rows),
            "position_error_mean_m": float(np.mean(pos)) if pos else None,
            "position_error_max_m": float(np.max(pos)) if pos else None,
            "heading_error_mean_rad": float(np.mean(yaw)) if yaw else None,
            "heading_error_max_rad": float(np.max(yaw)) if yaw else None}


def plot(data: dict, axes) -> None:
    (ax,) = axes
    s = data["summary"]
    for k, row in enumerate(s["per_goal"]):
        color = f"C{k % 10}"
        gx, gy, gyaw = row["goal"]
        ax.plot(0, 0, "k+")
        ax.scatter([gx], [gy], s=120, marker="o", facecolor="none", edgecolor=color)
        ax.annotate("", (gx + 0.15 * math.cos(gyaw), gy + 0.15 * math.sin(gyaw)), (gx, gy),
                    arrowprops={"arrowstyle": "->", "color": color})
        if row["fell"]:
            ax.scatter([gx], [gy], marker="x", s=90, color="tab:red", zorder=3)
        elif row["position_error_m"] is not None:
            # the end pose in the goal's own frame: its error drawn 10 times larger, so that a cm shows
            (fx, fy), (tx, ty) = row["final_xy_m"], row["goal_xy_m"]
            ax.plot([gx, gx + 10 * (fx - tx)], [gy, gy + 10 * (fy - ty)], color=color, lw=2)
    title = f"{s['falls']} of {s['goals']} fell"
    if s["position_error_mean_m"] is not None:
        title += (f"; end error mean {100 * s['position_error_mean_m']:.1f} cm, worst "
                  f"{100 * s['position_error_max_m']:.1f} cm,\nheading mean {s['heading_error_mean_rad']:.3f} rad, "
                  f"worst {s['heading_error_max_rad']:.3f} rad (errors drawn 10x)")
    ax.set(xlabel="goal x [m]", ylabel="goal y [m]", title=title)
    ax.set_aspect("equal", adjustable="datalim")


def report_section(cfg: Config) -> Section:
    return Section("Walking to a goal", [
        Row("end position error, mean [m]", lambda s: s["position_error_mean_m"], ".3f", better="lower",
            domain=POSITIVE),
        Row("end position error, worst [m]", lambda s: s["position_error_max_m"], ".3f", better="lower",
            domain=POSITIVE),
        Row("end heading error, mean [rad]", lambda s: s["heading_error_mean_rad"], ".3f", better="lower",
            domain=POSITIVE),
        Row("falls", lambda s: s["falls"], "d", better="lower", domain=COUNT, trials=lambda s: s["goals"])],
        note="Each goal's plan from plan_builder.to_goal, then stepping in place; the feet's midpoint and mean "
             "heading at each foot's latest touchdown against the goal.",
        caption="Each goal (circle, its heading an arrow) with the end position's error drawn 10 times larger; "
                "falls crossed.")
