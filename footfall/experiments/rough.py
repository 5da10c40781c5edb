"""`rough`: blind walking on random rough ground, success rate per roughness level (fig. 7)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.robot.scaling import LENGTH, SPEED, TIME, scaled
from footfall.robot.spec import RobotSpec
from footfall.experiments.section import RATE, Row, Section, lookup
from footfall.evaluation.metrics import success_rate
from footfall.evaluation.trials import RunSpec, Trial
from footfall.terrain import TerrainError, rough

NAME = "rough"
QUICK = {"amplitudes_m": (0.0, 0.02, 0.04), "trials": 4}  # footfall report --quick: a first look in a few minutes
# Figure 7 and its text: "approximately 60 % greater stability in trials" for LS (no per-level numbers)
PAPER = {"lipm": {}, "ls": {"mean_success_ratio_to_lipm": 1.6}}
PANELS = 1


@dataclass
class Config:
    amplitudes_m: tuple[float, ...] | None = scaled((0.0, 0.01, 0.02, 0.03, 0.04), LENGTH)  # heights in +-amplitude
    block_m: float | None = scaled(0.1, LENGTH)  # size of the square blocks of one height
    trials: int = 20  # per level, side by side across the course
    vx_mps: float | None = scaled(0.4, SPEED)
    step_duration_s: float | None = scaled(0.25, TIME)
    seconds: float = 5.0  # success: this long without a fall
    settle_s: float = 1.0
    seed: int = 0


def validate(cfg: Config, robot: RobotSpec) -> None:
    if cfg.trials < 1:
        raise ValueError(f"--trials must be at least 1, got {cfg.trials}")
    if not cfg.amplitudes_m or min(cfg.amplitudes_m) < 0:
        raise TerrainError("roughness amplitudes must be non-negative")
    if cfg.block_m <= 0 or cfg.seconds <= 0 or cfg.settle_s < 0:
        raise ValueError("need --block-m > 0, --seconds > 0 and --settle-s >= 0")


def trials(cfg: Config) -> dict:
    length = cfg.vx_mps * (cfg.settle_s + cfg.seconds) + 2.0
    groups = {}
    for level, amplitude in enumerate(cfg.amplitudes_m):
        terrain = rough(amplitude, cfg.block_m, seed=cfg.seed * 1000 + level, length_m=length, width_m=4.0,
                        start_x_m=-1.0, flat_until_x_m=0.2)
        ys = np.linspace(-1.5, 1.5, cfg.trials) if cfg.trials > 1 else np.zeros(1)
        groups[f"{amplitude:g}"] = ([Trial(cfg.vx_mps, 0.0, cfg.step_duration_s, start_xy=(0.0, float(y))) for y in ys],
                                    RunSpec(cfg.seconds, cfg.settle_s, keep_steps=False, terrain=terrain))
    return groups


def summarize(cfg: Config, results: dict, robot: RobotSpec) -> dict:
    rows = []
    for key, runs in results.items():
        fell = [r["fell"] for r in runs if r is not None]
        rows.append({"amplitude_m": float(key), "trials": len(fell), "success_rate": success_rate(fell)})
    return {"per_level": rows, "mean_success_rate": float(np.mean([r["success_rate"] for r in rows]))}


def plot(data: dict, axes) -> None:
    (ax,) = axes
    rows = data["summary"]["per_level"]
    ax.bar([f"{100 * r['amplitude_m']:g}" for r in rows], [r["success_rate"] for r in rows], color="tab:green")
    ax.set(xlabel="roughness amplitude [cm]", ylabel="success rate (5 s, no fall)", ylim=(0, 1.05),
           title=f"blind, {data['protocol']['vx_mps']} m/s")


def report_section(cfg: Config) -> Section:
    def rate(amplitude):
        return Row(f"success at +-{100 * amplitude:g} cm",
                   lambda s: lookup(s["per_level"], "amplitude_m", amplitude, "success_rate"), ".2f", domain=RATE,
                   trials=lambda s: lookup(s["per_level"], "amplitude_m", amplitude, "trials"))
    return Section("Rough terrain, blind (figure 7)",
                   [rate(a) for a in cfg.amplitudes_m]
                   + [Row("mean success", lambda s: s["mean_success_rate"], ".2f", better="higher", domain=RATE,
                          trials=lambda s: sum(r["trials"] for r in s["per_level"]))],
                   note="The paper: LS has about 60 % more successes than LIPM (no per-level figures).",
                   figures="",
                   extra="`LS trained on rough ground` is the LS policy fine-tuned with `--terrain.levels` (lanes of "
                         "rough blocks up to +-4 cm, a curriculum), and `LS trained with pushes on rough ground` the "
                         "same with the push curriculum too (`--push-curriculum.levels`): beyond the paper, whose "
                         "policies only saw flat ground.\n\n![rough terrain](rough_comparison.png)\n\n"
                         "*Success per roughness level, one bar per policy and simulator (hatched: MuJoCo): look "
                         "for the level at which each policy's bars drop.*",
                   caption="Success per roughness level for one policy.")
