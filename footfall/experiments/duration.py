"""`duration`: velocity tracking and falls for each step duration in the trained range."""

from __future__ import annotations

from dataclasses import dataclass

from footfall.robot.scaling import SPEED, TIME, scaled
from footfall.robot.spec import RobotSpec
from footfall.experiments.section import COUNT, Row, Section, lookup
from footfall.evaluation.metrics import velocity_tracking
from footfall.evaluation.trials import RunSpec, Trial

NAME = "duration"
QUICK = {"seconds": 6.0}  # footfall report --quick: a first look in a few minutes
PAPER = {"lipm": {"falls": 0}, "ls": {"falls": 0}}  # "walks without falls over [0.2, 0.4] s"
PANELS = 1


@dataclass
class Config:
    step_durations_s: tuple[float, ...] | None = scaled((0.20, 0.25, 0.30, 0.35, 0.40), TIME)
    vx_mps: float | None = scaled(0.5, SPEED)
    seconds: float = 20.0
    settle_s: float = 2.0


def validate(cfg: Config, robot: RobotSpec) -> None:
    if not cfg.step_durations_s or cfg.seconds <= 0 or cfg.settle_s < 0:
        raise ValueError("need step durations, --seconds > 0 and --settle-s >= 0")


def trials(cfg: Config) -> dict:
    return {"walk": ([Trial(cfg.vx_mps, 0.0, t) for t in cfg.step_durations_s], RunSpec(cfg.seconds, cfg.settle_s))}


def summarize(cfg: Config, results: dict, robot: RobotSpec) -> dict:
    rows = []
    for t_d, run in zip(cfg.step_durations_s, results["walk"]):
        if run is not None:
            rows.append({"step_duration_s": t_d, "fell": run["fell"], **velocity_tracking(run["step_vx_mps"], cfg.vx_mps)})
    return {"per_duration": rows, "falls": sum(r["fell"] for r in rows),
            "worst_mae_mps": max((r["mae_mps"] for r in rows if r["mae_mps"] is not None), default=None)}


def plot(data: dict, axes) -> None:
    (ax,) = axes
    rows = data["summary"]["per_duration"]
    t = [r["step_duration_s"] for r in rows]
    mae = [r["mae_mps"] or 0.0 for r in rows]
    colors = ["tab:red" if r["fell"] else "tab:green" for r in rows]
    ax.bar(t, mae, width=0.03, color=colors)
    ax.set(xlabel="step duration T_d [s]", ylabel="per-step velocity MAE [m/s]",
           title=f"{data['protocol']['vx_mps']} m/s (red: fell)")


def report_section(cfg: Config) -> Section:
    def mae_at(t_d):
        return Row(f"MAE at T_d = {t_d:.2f} s", lambda s: lookup(s["per_duration"], "step_duration_s", t_d, "mae_mps"))
    return Section("Step duration", [
        Row("falls", lambda s: s["falls"], "g", paper=lambda p: p.get("falls"), better="lower", domain=COUNT,
            trials=lambda s: len(s["per_duration"])),
        Row("worst velocity MAE [m/s]", lambda s: s["worst_mae_mps"], better="lower"),
    ] + [mae_at(t) for t in cfg.step_durations_s],
        caption="Per-step velocity error at each step duration, a red bar where the walk fell: look for the "
                "durations where the bar grows.")
