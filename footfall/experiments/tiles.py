"""`tiles`: motion tiles of the robot walking with its footstep targets drawn (fig. 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.robot.scaling import SPEED, TIME, scaled
from footfall.robot.spec import RobotSpec
from footfall.experiments.section import Section
from footfall.controller.policy import load_policy
from footfall.evaluation.trials import RunSpec, Trial
from footfall.policies import resolve

NAME = "tiles"
QUICK = {}  # footfall report --quick: a first look in a few minutes
PAPER: dict = {}
PANELS = 0


@dataclass
class Config:
    vx_mps: float | None = scaled(0.6, SPEED)
    step_duration_s: float | None = scaled(0.25, TIME)
    start_s: float = 3.0  # first tile, s after the start
    interval_s: float = 0.1
    tiles: int = 8
    width_px: int = 240
    height_px: int = 320


def validate(cfg: Config, robot: RobotSpec) -> None:
    if cfg.tiles < 1 or cfg.interval_s <= 0 or cfg.start_s < 0 or cfg.width_px < 16 or cfg.height_px < 16:
        raise ValueError("need --tiles >= 1, --interval-s > 0, --start-s >= 0 and images of at least 16 px")


def trials(cfg: Config) -> dict:
    """The one walk the tiles are taken from (for the command check; `run` renders it)."""
    return {"walk": ([Trial(cfg.vx_mps, 0.0, cfg.step_duration_s)], RunSpec(cfg.start_s + cfg.tiles * cfg.interval_s, 0.0))}


def run(cfg: Config, policy_ref: str, sim_name: str, planner_overrides: dict | None = None) -> tuple[dict, np.ndarray]:
    """Returns (record, strip image (H, W * tiles, 3) uint8)."""
    from footfall.evaluation.render import filmed_rollout

    policy = load_policy(resolve(policy_ref))
    dt = policy.control_dt_s
    at = [int(round((cfg.start_s + i * cfg.interval_s) / dt)) - 1 for i in range(cfg.tiles)]
    camera = {"width": cfg.width_px, "height": cfg.height_px, "distance_m": 1.0, "yaw_deg": 0.0, "pitch_deg": -10.0}
    log, frames = filmed_rollout(policy, sim_name, (cfg.vx_mps, 0.0), cfg.step_duration_s,
                                 cfg.start_s + cfg.tiles * cfg.interval_s, 0.0, lambda k: k in at, camera,
                                 planner_overrides=planner_overrides)
    blank = np.full((cfg.height_px, cfg.width_px, 3), 255, np.uint8)
    strip = np.concatenate([frames.get(k, blank) for k in at], axis=1)
    return {"tile_times_s": [(k + 1) * dt for k in at if k in frames], "fell": bool(log.fell[0])}, strip


def report_section(cfg: Config) -> Section:
    return Section("Motion tiles (figure 3)", note="Right targets red, left blue.", figures="every",
                   caption=f"{cfg.tiles} frames {cfg.interval_s:g} s apart at {cfg.vx_mps:g} m/s: look for each "
                           "foot landing on its target.")
