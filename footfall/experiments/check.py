"""`footfall check CHECKPOINT`: does a policy walk? Falls, velocity and footstep errors under the
walking bar's fixed commands: ten trials on the evaluation engine of every experiment (trials.py:
one batched MuJoCo call, or PyBullet worlds over the worker pool) with its metrics (metrics.py)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from footfall.errors import UsageError
from footfall.io import write_atomic
from footfall.validation import check_output_file, finite
from footfall.controller.policy import Policy, load_policy
from footfall.policies import resolve
from footfall.experiments.metrics import velocity_tracking
from footfall.experiments.rollout import SIMULATORS
from footfall.experiments.trials import RunSpec, Trial, run_trials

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
    trials = [Trial(vx, vy, t_d) for _, vx, vy, t_d in COMMANDS]
    results, interrupted = run_trials(checkpoint, sim, trials, RunSpec(seconds - settle_s, settle_s), "check",
                                      show_progress=show_progress)
    if interrupted:
        raise KeyboardInterrupt
    rows = []
    for (name, vx, vy, t_d), r in zip(COMMANDS, results):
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
    return {"checkpoint": name, "planner": policy.planner, "sim": sim, "seconds": seconds,
            "settle_s": settle_s, "iterations": policy.meta.get("iterations"), "results": rows}


# The walking bar of the shipped policies: (criterion, command, field, limit per planner).
BAR_VELOCITY_MAE_MPS = {"ls": 0.05, "lipm": 0.10}  # paper: 0.0136 / 0.0767
BAR_FOOTSTEP_ERROR_M = 0.02
BAR_STAND_DRIFT_M = 0.2


def walking_bar(report: dict) -> list[dict]:
    """Each criterion of the walking bar with its measured value and verdict."""
    rows = {r["command"]: r for r in report["results"]}
    checks = [{"key": f"fell/{name}", "criterion": f"no fall: {name}", "value": r["fall_time_s"], "limit": None,
               "passed": not r["fell"]} for name, r in rows.items()]

    def at_most(key, criterion, value, limit):
        checks.append({"key": key, "criterion": criterion, "value": value, "limit": limit,
                       "passed": value is not None and value <= limit})

    at_most("velocity_mae_mps", "step velocity MAE at 0.5 m/s, T_d 0.25 s [m/s]", rows["vx0.5"]["step_vx_mae_mps"],
            BAR_VELOCITY_MAE_MPS[report["planner"]])
    at_most("footstep_error_m", "footstep error at 0.6 m/s [m]", rows["vx0.6"]["footstep_error_mean_m"],
            BAR_FOOTSTEP_ERROR_M)
    at_most("stand_drift_m", "drift when stepping in place [m]", rows["stand"]["drift_m"], BAR_STAND_DRIFT_M)
    return checks


def bar_figures(checks: list[dict]) -> dict[str, float]:
    """The walking bar as flat figures for progress logs: `bar/<criterion>` (nan when there was
    nothing to measure), `bar/falls` (count) and `bar/passed` (0 or 1)."""
    figures = {f"bar/{c['key']}": float("nan") if c["value"] is None else float(c["value"])
               for c in checks if not c["key"].startswith("fell/")}
    figures["bar/falls"] = float(sum(not c["passed"] for c in checks if c["key"].startswith("fell/")))
    figures["bar/passed"] = float(all(c["passed"] for c in checks))
    return figures


def _fmt(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def format_table(report: dict) -> str:
    lines = [f"{report['checkpoint']} ({report['planner']}, {report['sim']}, {report['seconds']:g} s per command)",
             f"{'command':<12} {'fell':>5} {'steps':>5} {'mean vx':>8} {'vx MAE':>7} {'mean vy':>8} "
             f"{'vy MAE':>7} {'step err':>8} {'drift':>6}"]
    for r in report["results"]:
        fell = f"{r['fall_time_s']:.1f}s" if r["fell"] else "no"
        lines.append(f"{r['command']:<12} {fell:>5} {r['steps']:>5} {_fmt(r['mean_vx_mps'], '8.3f')} "
                     f"{_fmt(r['step_vx_mae_mps'], '7.3f')} {_fmt(r['mean_vy_mps'], '8.3f')} "
                     f"{_fmt(r['step_vy_mae_mps'], '7.3f')} {_fmt(r['footstep_error_mean_m'], '8.3f')} {r['drift_m']:6.2f}")
    return "\n".join(lines)


def _main(args: argparse.Namespace) -> int:
    if not 0 <= args.settle < args.seconds:
        raise UsageError(f"--seconds {args.seconds:g} --settle {args.settle:g}: need 0 <= --settle < --seconds")
    if args.json:
        check_output_file(args.json, "--json")
    report = run_check(args.checkpoint, args.seconds, args.settle, args.sim, show_progress=True)
    print(format_table(report))
    report["walking_bar"] = walking_bar(report)
    report["passes_walking_bar"] = all(c["passed"] for c in report["walking_bar"])
    failed = [c["criterion"] for c in report["walking_bar"] if not c["passed"]]
    print("walking bar: " + ("PASSED" if not failed else f"not passed ({len(failed)} of "
                             f"{len(report['walking_bar'])} criteria failed: {'; '.join(failed)})"))
    if args.json:
        write_atomic(args.json, lambda tmp: Path(tmp).write_text(json.dumps(report, indent=2)))
        print(f"wrote {args.json}")
    else:
        print(json.dumps(report))
    return 1 if args.require_bar and not report["passes_walking_bar"] else 0


def add_parser(sub) -> None:
    p = sub.add_parser("check", help="walk a policy under fixed commands; print falls and errors",
                       description="Runs the walking bar's commands side by side and prints falls, per-step "
                                   "velocity error and footstep error, as a table and as JSON.")
    p.add_argument("checkpoint", help="a checkpoint written by `footfall train`, or ls / lipm (shipped)")
    p.add_argument("--sim", choices=SIMULATORS, default="mujoco", help="simulator (default: mujoco)")
    p.add_argument("--seconds", type=finite, default=20.0, help="seconds per command (default: 20)")
    p.add_argument("--settle", type=finite, default=2.0, help="seconds ignored at the start (default: 2)")
    p.add_argument("--json", default=None, help="also write the JSON report to this file")
    p.add_argument("--require-bar", action="store_true", help="exit 1 unless the walking bar is passed")
    p.set_defaults(func=_main)
