"""`gaps`: crossing trenches with the height map and gap-aware footsteps, per gap width (fig. 8)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from footfall.robot.scaling import LENGTH, SPEED, TIME, scaled
from footfall.robot.spec import RobotSpec
from footfall.experiments.section import RATE, Row, Section, lookup
from footfall.evaluation.metrics import success_rate
from footfall.evaluation.trials import RunSpec, Trial
from footfall.terrain import TerrainError, gaps
from footfall.planners.gap_aware import GapAwareConfig
from footfall.terrain.heightmap import HeightMapConfig

NAME = "gaps"
QUICK = {"trials": 2, "widths_m": (0.05, 0.2)}  # footfall report --quick: a first look in a few minutes
PAPER = {"lipm": {}, "ls": {"max_width_m": 0.30}}  # figure 8's caption: LS "crosses gaps up to 30 cm"; no LIPM figure
PANELS = 2


@dataclass
class Config:
    widths_m: tuple[float, ...] | None = scaled((0.05, 0.10, 0.15, 0.20, 0.25, 0.30), LENGTH)
    trials: int = 10  # per width, starting at different distances (gait phases) from the gap
    vx_mps: float | None = scaled(0.6, SPEED)
    step_duration_s: float | None = scaled(0.25, TIME)
    gap_x_m: float | None = scaled(1.0, LENGTH)  # where the gap starts
    depth_m: float | None = scaled(0.3, LENGTH)
    seconds: float = 5.0
    settle_s: float = 0.5
    clear_m: float | None = scaled(0.3, LENGTH)  # success: no fall, and the base this far past the gap at the end
    blind_too: bool = True  # also run each course without the height map
    height_map: HeightMapConfig = field(default_factory=HeightMapConfig)
    footsteps: GapAwareConfig = field(default_factory=GapAwareConfig)
    """The gap-aware footsteps: edge margins, normal step and crossing reach (`--footsteps.*`), the
    robot's foot and steps where not given."""


def validate(cfg: Config, robot: RobotSpec) -> None:
    if cfg.trials < 1:
        raise ValueError(f"--trials must be at least 1, got {cfg.trials}")
    if not cfg.widths_m or min(cfg.widths_m) <= 0:
        raise TerrainError("gap widths must be positive")
    if cfg.seconds <= 0 or cfg.depth_m <= 0 or cfg.settle_s < 0 or cfg.clear_m < 0 or cfg.gap_x_m <= 0:
        raise ValueError("need --seconds > 0, --depth-m > 0, --settle-s >= 0, --clear-m >= 0 and --gap-x-m > 0")


def course(cfg: Config, width: float):
    """The course of one width: a trench at gap_x_m, long enough for the run."""
    return gaps((width,), first_x_m=cfg.gap_x_m, spacing_m=width + 1.0, depth_m=cfg.depth_m, width_m=1.0,
                length_m=cfg.gap_x_m + 1.0 + cfg.vx_mps * (cfg.seconds + cfg.settle_s) + 1.0)


def trials(cfg: Config) -> dict:
    # start positions spread over one stride (2 steps), so the gap meets every gait phase
    stride = 2 * cfg.vx_mps * cfg.step_duration_s
    starts = [-0.5 + stride * i / cfg.trials for i in range(cfg.trials)]
    groups = {}
    for width in cfg.widths_m:
        terrain = course(cfg, width)
        for sensed in (True, False) if cfg.blind_too else (True,):
            groups[f"{width:g} {'map' if sensed else 'blind'}"] = (
                [Trial(cfg.vx_mps, 0.0, cfg.step_duration_s, start_xy=(x, 0.0)) for x in starts],
                RunSpec(cfg.seconds, cfg.settle_s, terrain=terrain, height_map=cfg.height_map if sensed else None,
                        footsteps=cfg.footsteps))
    return groups


def summarize(cfg: Config, results: dict, robot: RobotSpec) -> dict:
    rows = {}
    for key, runs in results.items():
        width, mode = key.split()
        done = [r for r in runs if r is not None]
        crossed = [not r["fell"] and r["final_xy"][0] > cfg.gap_x_m + float(width) + cfg.clear_m for r in done]
        rows.setdefault(width, {"width_m": float(width)})[f"success_{mode}"] = success_rate(~np.array(crossed, bool))
        rows[width][f"fell_{mode}"] = int(sum(r["fell"] for r in done))
    return {"per_width": list(rows.values())}


def plot(data: dict, axes) -> None:
    ax, ax2 = axes
    rows = data["summary"]["per_width"]
    w = [100 * r["width_m"] for r in rows]
    ax.plot(w, [r.get("success_map") for r in rows], "o-", label="height map + gap-aware steps")
    if any("success_blind" in r for r in rows):
        ax.plot(w, [r.get("success_blind") for r in rows], "s--", label="blind")
    ax.set(xlabel="gap width [cm]", ylabel="success rate (crossed, no fall)", ylim=(-0.05, 1.05),
           title=f"{data['protocol']['vx_mps']} m/s")
    ax.legend(fontsize=8)
    # commanded footsteps of a trial on the widest gap crossed with the map, over the ground
    cfg = data["protocol"]
    crossed = [r for r in rows if (r.get("success_map") or 0) > 0]
    width = (crossed[-1] if crossed else rows[0])["width_m"]
    runs = [r for r in data["results"][f"{width:g} map"] if r is not None]
    run = next((r for r in runs if not r["fell"]), runs[0] if runs else None)
    x0, x1 = cfg["gap_x_m"] - 1.0, cfg["gap_x_m"] + width + 1.0
    ground = course(Config(**{k: v for k, v in cfg.items() if k not in ("height_map", "footsteps")}), width)
    (ox, oy), (sx, sy) = ground.origin_xy, ground.size_xy_m
    image = ax2.imshow(ground.heights_m, origin="lower", extent=(ox, ox + sx, oy, oy + sy), cmap="Greys_r",
                       vmin=-cfg["depth_m"], vmax=0.0, aspect="auto")
    ax2.figure.colorbar(image, ax=ax2, label="ground height [m]", shrink=0.8)
    td = np.array(run["touchdowns"]).reshape(-1, 5) if run else np.zeros((0, 5))
    for foot, color, name in ((0, "tab:red", "right"), (1, "tab:blue", "left")):
        rows_f = td[(td[:, 0] == foot) & (td[:, 3] > x0) & (td[:, 3] < x1)]
        ax2.scatter(rows_f[:, 3], rows_f[:, 4], s=90, marker="s", facecolor="none", edgecolor=color, label=f"{name} target")
        ax2.scatter(rows_f[:, 1], rows_f[:, 2], s=25, marker="x", color=color, label=f"{name} touchdown")
    ax2.set(xlim=(x0, x1), ylim=(-0.3, 0.3), xlabel="x [m]", ylabel="y [m]",
            title=f"commanded footsteps, {100 * width:g} cm gap")
    ax2.legend(fontsize=7, ncol=2, loc="lower right")


def widest_crossed(per_width: list[dict], rate: float) -> float | None:
    """The widest gap, m, crossed with the height map in at least `rate` of the trials, every
    narrower one too; None where not even the narrowest is."""
    widest = None
    for r in per_width:
        if (r.get("success_map") or 0.0) < rate - 1e-9:  # 2 in 10 comes out as 0.19999999999999996
            break
        widest = r["width_m"]
    return widest


def report_section(cfg: Config) -> Section:
    def rate(width, mode):
        return Row(f"{100 * width:g} cm, {mode}", lambda s: lookup(s["per_width"], "width_m", width, f"success_{mode}"),
                   ".2f", better="higher" if mode == "map" else "", domain=RATE, trials=lambda s: cfg.trials)
    widest = Row("widest crossed in half the trials, map [m]", lambda s: widest_crossed(s["per_width"], 0.5), ".2f",
                 paper=lambda p: p.get("max_width_m"), better="higher")
    return Section("Gaps, with the height map (figure 8)",
                   [rate(w, m) for w in cfg.widths_m for m in ("map", "blind")] + [widest],
                   note="Success: no fall and the base past the gap. `map`: height map and gap-aware footsteps; "
                        "`blind`: neither. The paper: LS crosses gaps up to the maximum step length, 30 cm.",
                   caption="Left: success per gap width with the height map (solid) and blind (dashed); right: the "
                           "footsteps commanded over the widest gap crossed, the trench dark: look for the step that "
                           "spans the trench.")
