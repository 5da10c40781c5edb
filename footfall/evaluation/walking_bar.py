"""`footfall check CHECKPOINT`: does a policy walk? Falls, velocity and footstep errors under the
walking bar's fixed commands: ten trials on the evaluation engine of every experiment (trials.py:
one batched MuJoCo call, or PyBullet worlds over the worker pool) with its metrics (metrics.py).

The bar is BRUCE's; another robot walks it scaled by Froude number, as every default is
(robot/scaling.py, legs r times BRUCE's): commanded speeds and the velocity-error limit by sqrt(r),
step durations by sqrt(r), the footstep-error and drift limits by r. Its commands stay inside the
robot's command ranges, which scale by the same rule.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from footfall.controller.policy import Policy, load_policy
from footfall.planners import PLANNERS
from footfall.robot.scaling import LENGTH, SPEED, TIME, Scale
from footfall.evaluation.metrics import velocity_tracking
from footfall.evaluation.trials import RunSpec, Trial, check_trial_commands, run_trials
from footfall.policies import resolve


# (name, v_x, v_y, T_d): the walking bar of the shipped policies.
COMMANDS = (
    ("stand", 0.0, 0.0, 0.25),
    ("vx0.3", 0.3, 0.0, 0.25),
    ("vx0.5", 0.5, 0.0, 0.25),
    ("vx0.6", 0.6, 0.0, 0.25),
    ("vx0.5_T0.20", 0.5, 0.0, 0.20),
    ("vx0.5_T0.30", 0.5, 0.0, 0.30),
    ("vx0.5_T0.40", 0.5, 0.0, 0.40),
    ("back0.2", -0.2, 0.0, 0.25),
    ("left0.2", 0.0, 0.2, 0.25),
    ("right0.2", 0.0, -0.2, 0.25),
)


def run_check(checkpoint: str | Policy, seconds: float = 20.0, settle_s: float = 2.0, sim: str = "mujoco",
              show_progress: bool = False) -> dict:
    """The walking bar's trials, on the evaluation engine every experiment uses (trials.py), of a
    checkpoint (path or shipped name) or of a loaded policy. `seconds` include the settling."""
    policy = checkpoint if isinstance(checkpoint, Policy) else load_policy(resolve(checkpoint))
    scale = policy.robot.scale
    commands = bar_commands(scale)
    trials = [Trial(vx, vy, t_d) for _, vx, vy, t_d in commands]
    check_trial_commands(policy, trials)
    results, interrupted = run_trials(policy, sim, trials, RunSpec(seconds - settle_s, settle_s), "check",
                                      show_progress=show_progress)
    if interrupted:
        raise KeyboardInterrupt
    rows = []
    for (name, vx, vy, t_d), r in zip(commands, results):
        v_x, v_y = velocity_tracking(r["step_vx_mps"], vx), velocity_tracking(r["step_vy_mps"], vy)
        rows.append({
            "command": name, "vx_mps": vx, "vy_mps": vy, "step_duration_s": t_d,
            "fell": r["fell"], "fall_time_s": r["fall_time_s"], "steps": v_x["steps"],  # fall time after settling
            "mean_vx_mps": v_x["mean_mps"], "mean_vy_mps": v_y["mean_mps"],
            "step_vx_mae_mps": v_x["mae_mps"], "step_vy_mae_mps": v_y["mae_mps"],
            "footstep_error_mean_m": float(np.mean(r["footstep_error_m"])) if r["footstep_error_m"] else None,
            "drift_m": r["distance_m"],
        })
    name = "current policy" if isinstance(checkpoint, Policy) else str(checkpoint)
    return {"checkpoint": name, "planner": policy.planner, "robot": policy.robot.name,
            "leg_length_ratio": scale.length_ratio, "sim": sim, "seconds": seconds,
            "settle_s": settle_s, "iterations": policy.meta.get("iterations"), "results": rows}


def bar_commands(scale: Scale = Scale()) -> tuple[tuple[str, float, float, float], ...]:
    """COMMANDS for a robot at `scale`: speeds and step durations scaled (names kept: they name the
    bar's criteria)."""
    return tuple((name, scale(SPEED, vx), scale(SPEED, vy), scale(TIME, t_d)) for name, vx, vy, t_d in COMMANDS)


class _PlannerLimits(Mapping):
    """Planner name -> the bar's velocity MAE limit, m/s, as the planner registry holds it
    (`RegisteredPlanner.bar_velocity_mae_mps`): a planner registered later has its own."""

    def __getitem__(self, planner: str) -> float:
        return PLANNERS[planner].bar_velocity_mae_mps

    def __iter__(self):
        return iter(PLANNERS)

    def __len__(self) -> int:
        return len(PLANNERS)


# The walking bar of the shipped policies.
BAR_VELOCITY_MAE_MPS: Mapping[str, float] = _PlannerLimits()
BAR_FOOTSTEP_ERROR_M = 0.02
BAR_STAND_DRIFT_M = 0.2


def bar_limits(planner: str, scale: Scale = Scale()) -> dict[str, float]:
    """Each measured criterion's limit, by its key in `walking_bar`'s checks, for a policy of
    `planner` on a robot at `scale`."""
    return {"velocity_mae_mps": scale(SPEED, BAR_VELOCITY_MAE_MPS[planner]),
            "footstep_error_m": scale(LENGTH, BAR_FOOTSTEP_ERROR_M),
            "stand_drift_m": scale(LENGTH, BAR_STAND_DRIFT_M)}


def bar_description() -> str:
    """The walking bar's criteria and thresholds, as `footfall check --help` states them."""
    mae = " or ".join(f"{limit:g} m/s for {planner.upper()}" for planner, limit in BAR_VELOCITY_MAE_MPS.items())
    return (f"The walking bar is four criteria: no fall under any of the {len(COMMANDS)} commands; per-step "
            f"velocity MAE at 0.5 m/s (T_d 0.25 s) at most {mae}; mean footstep error at 0.6 m/s at most "
            f"{BAR_FOOTSTEP_ERROR_M:g} m; drift when stepping in place (over --seconds, default 20 s) at most "
            f"{BAR_STAND_DRIFT_M:g} m. These are BRUCE's; another robot's speeds, step durations and limits are "
            f"scaled by Froude number (docs/robots.md).")


def walking_bar(report: dict) -> list[dict]:
    """Each criterion of the walking bar with its measured value and verdict, at the report's robot's
    scale (reports from before robots were recorded: BRUCE's)."""
    rows = {r["command"]: r for r in report["results"]}
    scale = Scale(report.get("leg_length_ratio", 1.0))
    checks = [{"key": f"fell/{name}", "criterion": f"no fall: {name}", "value": r["fall_time_s"], "limit": None,
               "passed": not r["fell"]} for name, r in rows.items()]

    def at_most(key, criterion, value, limit):
        checks.append({"key": key, "criterion": criterion, "value": value, "limit": limit,
                       "passed": value is not None and value <= limit})

    limits = bar_limits(report["planner"], scale)
    walk, fast = rows["vx0.5"], rows["vx0.6"]  # named by BRUCE's commands; another robot's are scaled
    at_most("velocity_mae_mps", f"step velocity MAE at {walk['vx_mps']:.3g} m/s, T_d {walk['step_duration_s']:.3g} s "
            "[m/s]", walk["step_vx_mae_mps"], limits["velocity_mae_mps"])
    at_most("footstep_error_m", f"footstep error at {fast['vx_mps']:.3g} m/s [m]", fast["footstep_error_mean_m"],
            limits["footstep_error_m"])
    at_most("stand_drift_m", "drift when stepping in place [m]", rows["stand"]["drift_m"], limits["stand_drift_m"])
    return checks


def bar_figures(checks: list[dict]) -> dict[str, float]:
    """The walking bar as flat figures for progress logs: `bar/<criterion>` (nan when there was
    nothing to measure), `bar/falls` (count) and `bar/passed` (0 or 1)."""
    figures = {f"bar/{c['key']}": float("nan") if c["value"] is None else float(c["value"])
               for c in checks if not c["key"].startswith("fell/")}
    figures["bar/falls"] = float(sum(not c["passed"] for c in checks if c["key"].startswith("fell/")))
    figures["bar/passed"] = float(all(c["passed"] for c in checks))
    return figures
