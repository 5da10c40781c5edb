"""`velocity`: per-step forward velocity against a constant command, and a velocity profile (fig. 4)."""

from __future__ import annotations

from dataclasses import dataclass

from footfall.robot.scaling import SPEED, TIME, scaled
from footfall.robot.spec import RobotSpec
from footfall.experiments.section import SIGNED, YES_NO, Row, Section
from footfall.evaluation.metrics import velocity_tracking
from footfall.evaluation.trials import RunSpec, Trial

NAME = "velocity"
QUICK = {"steps": 30, "profile_seconds": 8.0}  # footfall report --quick: a first look in a few minutes
PAPER = {"lipm": {"mae_mps": 0.0767, "std_mps": 0.0540}, "ls": {"mae_mps": 0.0136, "std_mps": 0.0141}}  # table 2


@dataclass
class Config:
    vx_mps: float | None = scaled(0.5, SPEED)
    step_duration_s: float | None = scaled(0.25, TIME)
    steps: int = 100  # per-step velocities measured after settling
    settle_s: float = 2.0
    profile_times_s: tuple[float, ...] = (0.0, 3.0, 6.0, 9.0, 12.0)  # breakpoints of the profile
    profile_vx_mps: tuple[float, ...] | None = scaled((0.2, 0.4, 0.6, 0.3, 0.0), SPEED)
    profile_seconds: float = 15.0


def validate(cfg: Config, robot: RobotSpec) -> None:
    if cfg.steps < 1 or cfg.settle_s < 0 or cfg.profile_seconds <= 0:
        raise ValueError("need --steps >= 1, --settle-s >= 0 and --profile-seconds > 0")
    if len(cfg.profile_times_s) != len(cfg.profile_vx_mps):
        raise ValueError("--profile-times-s and --profile-vx-mps need the same number of values")


def trials(cfg: Config) -> dict[str, tuple[list[Trial], RunSpec]]:
    steady = Trial(cfg.vx_mps, 0.0, cfg.step_duration_s)
    profile = Trial(cfg.profile_vx_mps[0], 0.0, cfg.step_duration_s,
                    vx_profile=tuple(zip(cfg.profile_times_s, cfg.profile_vx_mps)))
    return {"steady": ([steady], RunSpec((cfg.steps + 2) * cfg.step_duration_s, cfg.settle_s)),
            "profile": ([profile], RunSpec(cfg.profile_seconds, cfg.settle_s, keep_traces=True))}


def summarize(cfg: Config, results: dict[str, list[dict]], robot: RobotSpec) -> dict:
    run = results["steady"][0]
    out = velocity_tracking(run["step_vx_mps"][:cfg.steps], cfg.vx_mps)
    out["fell"] = run["fell"] or results["profile"][0]["fell"]
    return out


def plot(data: dict, ax_pair) -> None:
    cfg, res = data["protocol"], data["results"]
    ax, ax2 = ax_pair
    prof = res["profile"][0]
    if prof and "base_vel" in prof:
        dt = data["control_dt_s"]
        t = [dt * (k + 1) for k in range(len(prof["base_vel"]))]
        ax.plot(t, [v[0] for v in prof["base_vel"]], lw=0.8, label="base v_x")
        end = cfg["profile_seconds"]
        pts = [(t, v) for t, v in zip(cfg["profile_times_s"], cfg["profile_vx_mps"]) if t < end]
        pts.append((end, pts[-1][1] if pts else cfg["profile_vx_mps"][0]))
        ax.step([p[0] for p in pts], [p[1] for p in pts], where="post", color="k", lw=1.5, label="command")
        ax.set(xlabel="time [s]", ylabel="forward velocity [m/s]", title="velocity profile")
        ax.legend(loc="upper right", fontsize=8)
    steady = res["steady"][0]
    if steady:
        v = steady["step_vx_mps"][:cfg["steps"]]
        ax2.plot(range(1, len(v) + 1), v, ".-", lw=0.6, label="per-step mean v_x")
        ax2.axhline(cfg["vx_mps"], color="k", lw=1.5, label="command")
        s = data["summary"]
        if s.get("mae_mps") is not None:
            ax2.set_title(f"{cfg['vx_mps']} m/s: MAE {s['mae_mps']:.4f}, std {s['std_mps']:.4f} m/s")
        ax2.set(xlabel="step", ylabel="forward velocity [m/s]")
        ax2.legend(loc="lower right", fontsize=8)


PANELS = 2


def report_section(cfg: Config) -> Section:
    return Section("Velocity tracking (table 2, figure 4)", [
        Row("MAE [m/s]", lambda s: s["mae_mps"], paper=lambda p: p.get("mae_mps"), better="lower"),
        Row("std [m/s]", lambda s: s["std_mps"], paper=lambda p: p.get("std_mps"), better="lower"),
        Row("mean v_x [m/s]", lambda s: s["mean_mps"], ".3f", domain=SIGNED),
        Row("fell", lambda s: s["fell"], domain=YES_NO),
    ], caption="Left: the base's forward velocity (blue) under the stepped command (black); right: each step's "
               "mean velocity against the constant command. Look for how closely and how soon blue follows black.")
