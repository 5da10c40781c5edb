"""`steps`: footstep tracking at 0.6 m/s, touchdown against target for each step (table 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.robot.scaling import SPEED, TIME, scaled
from footfall.robot.spec import RobotSpec
from footfall.experiments.section import Row, Section
from footfall.evaluation.trials import RunSpec, Trial

NAME = "steps"
QUICK = {}  # footfall report --quick: a first look in a few minutes
PAPER = {"lipm": {"mae_m": 0.003}, "ls": {"mae_m": 0.002}}  # table 3
PANELS = 1


@dataclass
class Config:
    vx_mps: float | None = scaled(0.6, SPEED)
    step_duration_s: float | None = scaled(0.25, TIME)
    steps: int = 20
    settle_s: float = 2.0


def validate(cfg: Config, robot: RobotSpec) -> None:
    if cfg.steps < 1 or cfg.settle_s < 0:
        raise ValueError("need --steps >= 1 and --settle-s >= 0")


def trials(cfg: Config) -> dict:
    return {"walk": ([Trial(cfg.vx_mps, 0.0, cfg.step_duration_s)],
                     RunSpec((cfg.steps + 2) * cfg.step_duration_s, cfg.settle_s))}


def summarize(cfg: Config, results: dict, robot: RobotSpec) -> dict:
    run = results["walk"][0]
    err = np.array(run["footstep_error_m"][:cfg.steps])
    return {"steps": int(err.size), "mae_m": float(err.mean()) if err.size else None,
            "max_m": float(err.max()) if err.size else None, "fell": run["fell"]}


def plot(data: dict, axes) -> None:
    (ax,) = axes
    run = data["results"]["walk"][0]
    if not run:
        return
    td = np.array(run["touchdowns"][:data["protocol"]["steps"]]).reshape(-1, 5)
    for foot, color, name in ((0, "tab:red", "right"), (1, "tab:blue", "left")):
        rows = td[td[:, 0] == foot]
        ax.scatter(rows[:, 3], rows[:, 4], s=90, marker="s", facecolor="none", edgecolor=color, label=f"{name} target")
        ax.scatter(rows[:, 1], rows[:, 2], s=25, marker="x", color=color, label=f"{name} touchdown")
    s = data["summary"]
    ax.set(xlabel="x [m]", ylabel="y [m]", title=f"footsteps at {data['protocol']['vx_mps']} m/s: "
           f"MAE {s['mae_m']:.4f} m" if s.get("mae_m") is not None else "footsteps")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7, ncol=2)


def report_section(cfg: Config) -> Section:
    return Section("Footstep tracking (table 3)", [
        Row("footstep MAE [m]", lambda s: s["mae_m"], paper=lambda p: p.get("mae_m"), paper_spec=".3f", better="lower"),
        Row("largest error [m]", lambda s: s["max_m"]),
    ], caption="Footstep targets (squares) and touchdowns (crosses), right red, left blue: a cross inside its "
               "square is a step that landed on its target.")
