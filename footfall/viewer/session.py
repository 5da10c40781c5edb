"""One robot walking a policy under commands that change while it walks: the simulation side of
`footfall view`, with no knowledge of the browser.

Every control period is `ControlLoop.step` on the policy's own controller (evaluation's
`make_sim` / `make_controller`), so what the viewer shows is what training and evaluation run.
A control (command, planner switch, push, terrain) takes effect at the next `step`.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import torch

from footfall.controller.loop import ControlLoop
from footfall.controller.policy import Policy
from footfall.evaluation.rollout import check_commands, make_controller, make_sim, stand
from footfall.geometry import to_heading_frame
from footfall.planners import make_planner
from footfall.planners.gap_aware import GapAwarePlanner
from footfall.robot.spec import RobotSpec
from footfall.sim.state import RobotState
from footfall.terrain import Terrain

PUSH_PULSE_S = 0.1  # the push experiment's pulse: force = impulse / pulse
TOUCHDOWNS_KEPT = 12


@dataclass(frozen=True)
class TerrainChoice:
    """What the robot walks on: "flat", "rough" (blocks of +-amplitude_m) or "gaps" (one trench
    gap_m wide, 1 m ahead, seen through the policy's height map)."""

    kind: str = "flat"
    amplitude_m: float = 0.0
    gap_m: float = 0.0


def terrain_levels(policy: Policy) -> dict[str, list[float]]:
    """The terrains the viewer offers a policy, by kind, with their levels (m). Rough ground for
    every policy: the paper walks its flat-trained policies blind on it. A gap course only for a
    policy trained on gaps: it needs the height map and gap-aware footsteps it was trained with."""
    trained = policy.meta.get("task", {}).get("terrain", {})
    levels = max(int(trained.get("levels", 0)), 4)
    out = {"flat": [0.0]}
    amplitude = float(trained.get("max_amplitude_m", 0.04))
    out["rough"] = [round(amplitude * (k + 1) / levels, 4) for k in range(levels)]
    if trained.get("kind") == "gaps" and int(trained.get("levels", 0)) > 0:
        gap = float(trained["max_gap_m"])
        out["gaps"] = [round(gap * (k + 1) / levels, 4) for k in range(levels)]
    return out


def _build_terrain(choice: TerrainChoice, vx_max_mps: float, robot: RobotSpec):
    """(terrain or None, height map or None) for a choice: courses for half a minute at full speed,
    a gap course's trenches 1.5 m apart from 1 m ahead (the gaps experiment's first one, the robot's)."""
    if choice.kind == "flat":
        return None, None
    from footfall.experiments import protocol_for
    from footfall.terrain import gaps, rough

    length = 3.0 + 30.0 * max(vx_max_mps, 0.1)
    if choice.kind == "rough":
        return rough(choice.amplitude_m, length_m=length, width_m=4.0, start_x_m=-2.0, flat_until_x_m=0.3), None
    cfg = protocol_for("gaps", robot)
    count = int((length - 4.0) // 1.5)
    course = gaps((choice.gap_m,) * count, first_x_m=cfg.gap_x_m, spacing_m=1.5, depth_m=cfg.depth_m, width_m=3.0,
                  length_m=length, start_x_m=-2.0)
    return course, cfg.height_map


@dataclass
class Readout:
    """What the page shows under the controls."""

    sim_time_s: float
    command_mps: tuple[float, float]
    measured_mps: tuple[float, float]
    """Heading frame: the base's displacement over the last step / its duration (the regulator's v^a)."""
    step_duration_s: float
    last_footstep_error_m: float | None
    falls: int
    pushes: int
    real_time_factor: float


class LiveWalk:
    """A policy's robot in `sim_name` (one world) with live commands."""

    def __init__(self, policy: Policy, sim_name: str = "mujoco", vel_mps: tuple[float, float] = (0.0, 0.0),
                 step_duration_s: float | None = None):
        self.policy, self.sim_name = policy, sim_name
        ranges = policy.controller_config().ranges
        self.vel_mps = vel_mps
        self.step_duration_s = step_duration_s if step_duration_s is not None else sum(ranges.step_duration_s) / 2
        self.planner_overrides: dict = {}
        self.terrain_choice = TerrainChoice()
        self.terrain: Terrain | None = None
        self.falls = self.pushes = 0
        self.sim_time_s = 0.0
        self.last_error_m: float | None = None
        self.touchdowns: deque[tuple[int, float, float, float]] = deque(maxlen=TOUCHDOWNS_KEPT)
        """(foot, x, y, z) of the last touchdowns, world frame."""
        self._push_force = torch.zeros(1, 3)
        self._push_steps_left = 0
        self.sim = self.loop = None
        self._build()

    # --- controls ---------------------------------------------------------------------------
    def set_command(self, vx_mps: float, vy_mps: float, step_duration_s: float) -> None:
        vel, t_d = torch.tensor([[vx_mps, vy_mps]]), torch.tensor([step_duration_s])
        check_commands(self.policy, vel, t_d)
        self.vel_mps, self.step_duration_s = (vx_mps, vy_mps), step_duration_s
        self.loop.ctrl.set_command(torch.arange(1), vel, t_d)

    def set_planner(self, **overrides) -> None:
        """Replace planner config fields (e.g. regulator, hold_position) from the next plan on."""
        self.planner_overrides.update(overrides)
        ctrl = self.loop.ctrl
        planner = make_planner(self.policy.planner, self.policy.planner_config(self.planner_overrides))
        ctrl.planner = planner if ctrl.perception is None else GapAwarePlanner(planner, ctrl.perception.footsteps)

    def push(self, impulse_ns: float, direction_deg: float) -> None:
        """A horizontal impulse on the base over the push experiment's pulse; direction in the
        heading frame, 0 = forward, 90 = to the left."""
        yaw = float(self.loop.ctrl.heading[0]) + math.radians(direction_deg)
        steps = max(1, round(PUSH_PULSE_S / self.loop.dt_s))
        force = impulse_ns / (steps * self.loop.dt_s)
        self._push_force = torch.tensor([[force * math.cos(yaw), force * math.sin(yaw), 0.0]])
        self._push_steps_left = steps
        self.pushes += 1

    def set_terrain(self, choice: TerrainChoice) -> None:
        self.terrain_choice = choice
        self._build()

    def reset(self) -> None:
        self._push_steps_left = 0
        stand(self.loop)
        self.loop.ctrl.set_command(torch.arange(1), torch.tensor([list(self.vel_mps)]),
                                   torch.tensor([self.step_duration_s]))
        self.touchdowns.clear()

    # --- simulation -------------------------------------------------------------------------
    def _build(self) -> None:
        if self.sim is not None:
            self.sim.close()
        ranges = self.policy.controller_config().ranges
        self.terrain, height_map = _build_terrain(self.terrain_choice, ranges.vx_mps[1], self.policy.robot)
        self.sim = make_sim(self.sim_name, 1, self.policy, self.terrain)
        ctrl = make_controller(self.policy, 1, self.sim, height_map)
        self.loop = ControlLoop(self.sim, ctrl)
        self.set_planner()
        self.set_command(*self.vel_mps, self.step_duration_s)
        self.reset()

    def step(self) -> RobotState:
        """One control period; a fall is counted and the robot stood up again."""
        if self._push_steps_left:
            self.sim.set_base_force(self._push_force)
        out = self.loop.step(self.policy.act(self.loop.observe()))
        if self._push_steps_left:
            self._push_steps_left -= 1
            if not self._push_steps_left:
                self.sim.set_base_force(torch.zeros(1, 3))
        self.sim_time_s += self.loop.dt_s
        if bool(out.events.touchdown[0]):
            foot = int(out.events.touchdown_foot[0])
            self.last_error_m = float(out.events.touchdown_error_m[0])
            self.touchdowns.append((foot, *(float(v) for v in out.state.foot_pos[0, foot])))
        if bool(out.fell[0] | out.sim_failed[0]):
            self.falls += 1
            self.reset()
        return self.sim.state()

    def state(self) -> RobotState:
        return self.sim.state()

    def targets(self) -> np.ndarray:
        """(2, 3) per foot [right, left]: target x, y (world) and heading."""
        return self.loop.ctrl.targets[0].numpy().copy()

    def swing_foot(self) -> int:
        return int(1 - self.loop.ctrl.stance_foot[0])

    def readout(self, real_time_factor: float) -> Readout:
        ctrl = self.loop.ctrl
        v = to_heading_frame(ctrl.step_vel, ctrl.heading)[0]
        return Readout(self.sim_time_s, self.vel_mps, (float(v[0]), float(v[1])), self.step_duration_s,
                       self.last_error_m, self.falls, self.pushes, real_time_factor)

    def close(self) -> None:
        self.sim.close()


def planner_switches(policy: Policy) -> dict[str, bool]:
    """The planner's on/off fields the page offers, as trained: LS's regulator, and the position
    hold where the planner has one."""
    cfg = policy.planner_config()
    return {name: bool(getattr(cfg, name)) for name in ("regulator", "hold_position")
            if name in {f.name for f in dataclasses.fields(cfg)}}
