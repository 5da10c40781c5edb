"""One robot walking a policy under commands that change while it walks: the simulation side of
`footfall view`, with no knowledge of the browser.

Every control period is `ControlLoop.step` on the policy's own controller (evaluation's
`make_sim` / `make_controller`), so what the viewer shows is what training and evaluation run.
A control (command, planner switch, push, terrain) takes effect at the next `step`.

A footstep plan (a goal on the ground, `to_goal`'s, or a plan file) starts while the robot walks:
its first swing, the left foot in place, must start in right stance, as at a reset
(planners/plan.py). So the velocity planner plans on until the next right touchdown and a
`PlanPlanner` takes over there, its touchdowns counted from that swing (`MidWalkPlan`), with the
commands the rollout gives a plan at every touchdown; the gait clock runs on untouched. A velocity
command, a planner switch, a reset, a fall or a new terrain ends the plan.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections import deque
from dataclasses import dataclass
from typing import Callable

import numpy as np
import torch

from footfall.controller.loop import ControlLoop
from footfall.controller.policy import Policy
from footfall.errors import PlanError
from footfall.evaluation.rollout import check_commands, make_controller, make_sim, stand
from footfall.geometry import from_heading_frame, to_heading_frame
from footfall.planners import PlannerInput, StepPlanner, make_planner
from footfall.planners import plan_builder
from footfall.planners.gap_aware import GapAwarePlanner
from footfall.planners.plan import FootstepPlan, PlanPlanner, check_feasible, command_swing, plan_from_json
from footfall.robot.spec import RobotSpec
from footfall.sim.state import LEFT, RIGHT, RobotState
from footfall.terrain import Terrain

PUSH_PULSE_S = 0.1  # the push experiment's pulse: force = impulse / pulse
TOUCHDOWNS_KEPT = 12
GOAL_PLAN = "the plan to the goal"  # how a goal's plan is named where it is refused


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


def plan_from_upload(content: bytes, name: str) -> FootstepPlan:
    """A plan file's bytes as a plan (docs/plans.md); PlanError names what is wrong, in one line."""
    try:
        data = json.loads(content.decode("utf-8"))
    except UnicodeDecodeError:
        raise PlanError(f"{name}: not a text file") from None
    except ValueError as err:
        raise PlanError(f"{name}: not JSON ({err})") from None
    return plan_from_json(data, name)


Frame = tuple[torch.Tensor, float]
"""A plan's start frame in the world: its origin (2,) m and its heading, rad."""


def _local(xy: torch.Tensor, frame: Frame) -> tuple[float, float]:
    origin, yaw = frame
    x, y = to_heading_frame((xy - origin).reshape(1, 2), torch.tensor([yaw]))[0].tolist()
    return x, y


class MidWalkPlan(StepPlanner):
    """A footstep plan started while the robot walks (module docstring). `walking` plans until the
    first right touchdown after this is attached; that touchdown's swing is the plan's swing 0, and
    there `build(frame)` gives the plan for the start frame PlanPlanner then fixes (the right sole
    plus half the nominal width to its left, the heading commanded: PlanPlanner's docstring)."""

    name = "plan"
    reading = "a footstep plan's footsteps in order, from the next right-stance swing"

    def __init__(self, walking: StepPlanner, build: Callable[[Frame], FootstepPlan], policy: Policy,
                 source: str = "plan"):
        self.walking, self.build, self.policy, self.source = walking, build, policy, source  # source: names it in errors
        self.planner: PlanPlanner | None = None
        self.first_step = 0  # the controller's steps_taken at the plan's swing 0
        self.error: str | None = None  # why the plan could not start there
        self.footprints: list[tuple[int, float, float, float]] = []
        """(foot, x, y, yaw) of each footstep, world, once the plan has started."""

    def plan(self, inp: PlannerInput) -> torch.Tensor:
        if self.planner is None and self.error is None and bool(inp.swing_is_left[0]):
            self._start(inp)
        if self.planner is None:
            return self.walking.plan(inp)
        target = self.planner.plan(dataclasses.replace(inp, steps_taken=inp.steps_taken - self.first_step))
        if not self.footprints:  # its frame is fixed now
            self.footprints = self._world_footsteps()
        return target

    def commands(self, env_ids: torch.Tensor, steps_taken: torch.Tensor, stance_xy: torch.Tensor,
                 base_yaw: torch.Tensor):
        """PlanPlanner.commands of the swing that starts, counted from the plan's swing 0."""
        return self.planner.commands(env_ids, steps_taken - self.first_step, stance_xy, base_yaw)

    def _start(self, inp: PlannerInput) -> None:
        robot, ranges = self.policy.robot, self.policy.controller_config().ranges
        half = torch.tensor([[0.0, robot.nominal_width_m / 2]])
        origin = inp.stance_foot_pos[0, :2] + from_heading_frame(half, inp.heading[:1])[0]
        try:
            plan = self.build((origin, float(inp.heading[0])))
            check_feasible(plan, robot, ranges, self.source)
        except PlanError as err:  # the robot walks on under its velocity command
            self.error = str(err)
            return
        self.planner = PlanPlanner(plan, robot, 1, yaw_rate_radps=ranges.yaw_rate_radps)
        self.first_step = int(inp.steps_taken[0])

    def _world_footsteps(self) -> list[tuple[int, float, float, float]]:
        p = self.planner
        origin, yaw0 = p.origin_xy[0], float(p.start_yaw[0])
        footsteps = p.footstep_plan.footsteps
        local = torch.tensor([[f.x_m, f.y_m] for f in footsteps], dtype=torch.float64)
        world = origin + from_heading_frame(local, torch.full((len(local),), yaw0, dtype=torch.float64))
        return [(RIGHT if f.foot == "right" else LEFT, x, y, yaw0 + f.yaw_rad)
                for f, (x, y) in zip(footsteps, world.tolist())]


@dataclass
class Readout:
    """What the page shows under the controls."""

    sim_time_s: float
    command_mps: tuple[float, float]
    measured_mps: tuple[float, float]
    """Heading frame: the base's displacement over the last step / its duration (the regulator's v^a)."""
    step_duration_s: float
    yaw_rate_radps: float
    plan: str | None
    """Where a footstep plan walking (or about to) is; None under a velocity command."""
    last_footstep_error_m: float | None
    falls: int
    pushes: int
    real_time_factor: float


class LiveWalk:
    """A policy's robot in `sim_name` (one world) with live commands."""

    def __init__(self, policy: Policy, sim_name: str = "mujoco", vel_mps: tuple[float, float] = (0.0, 0.0),
                 step_duration_s: float | None = None, yaw_rate_radps: float = 0.0):
        self.policy, self.sim_name = policy, sim_name
        ranges = policy.controller_config().ranges
        self.vel_mps, self.yaw_rate_radps = vel_mps, yaw_rate_radps
        self.step_duration_s = step_duration_s if step_duration_s is not None else sum(ranges.step_duration_s) / 2
        self.planner_overrides: dict = {}
        self.terrain_choice = TerrainChoice()
        self.terrain: Terrain | None = None
        self.falls = self.pushes = 0
        self.sim_time_s = 0.0
        self.last_error_m: float | None = None
        self.touchdowns: deque[tuple[int, float, float, float]] = deque(maxlen=TOUCHDOWNS_KEPT)
        """(foot, x, y, z) of the last touchdowns, world frame."""
        self.plan_walk: MidWalkPlan | None = None
        """The footstep plan walking, or about to; None under a velocity command."""
        self.plan_error: str | None = None  # why the last plan could not start where it was to
        self._push_force = torch.zeros(1, 3)
        self._push_steps_left = 0
        self.sim = self.loop = None
        self._build()

    # --- controls ---------------------------------------------------------------------------
    def set_command(self, vx_mps: float, vy_mps: float, step_duration_s: float, yaw_rate_radps: float = 0.0) -> None:
        """A velocity command; it ends a footstep plan (the velocity planner plans the next swing)."""
        vel, t_d, omega = torch.tensor([[vx_mps, vy_mps]]), torch.tensor([step_duration_s]), torch.tensor([yaw_rate_radps])
        check_commands(self.policy, vel, t_d, omega)
        self.vel_mps, self.step_duration_s, self.yaw_rate_radps = (vx_mps, vy_mps), step_duration_s, yaw_rate_radps
        self._end_plan()
        self.loop.ctrl.set_command(torch.arange(1), vel, t_d, yaw_rate=omega)

    def set_planner(self, **overrides) -> None:
        """Replace planner config fields (e.g. regulator, hold_position) from the next plan on; a
        footstep plan ends, as under a velocity command."""
        self.planner_overrides.update(overrides)
        if self.plan_walk is not None:
            self.set_command(*self.vel_mps, self.step_duration_s, self.yaw_rate_radps)
        self._velocity_planner = make_planner(self.policy.planner, self.policy.planner_config(self.planner_overrides))
        self._install(self._velocity_planner)

    def set_goal(self, x_m: float, y_m: float) -> None:
        """Walk to the ground point (x_m, y_m), world, and stop there facing as it does now:
        `plan_builder.to_goal` (turn to face it, walk, turn back) built where the plan starts.
        PlanError, and nothing changes, unless the plan from where the robot is now (its soles'
        midpoint, its heading) is one the robot and the policy can walk."""
        goal = torch.tensor([x_m, y_m])

        def build(frame: Frame) -> FootstepPlan:
            return plan_builder.to_goal(self.policy.robot, *_local(goal, frame), 0.0)

        ctrl = self.loop.ctrl
        now = (self.state().foot_pos[0, :, :2].mean(0), float(ctrl.heading[0]))
        check_feasible(build(now), self.policy.robot, self.policy.controller_config().ranges, GOAL_PLAN)
        self._start_plan(build, GOAL_PLAN)

    def set_plan(self, plan: FootstepPlan, source: str = "plan") -> None:
        """Walk `plan` (its start frame where it starts); PlanError naming `source`, and nothing
        changes, unless the robot and the policy can walk it."""
        check_feasible(plan, self.policy.robot, self.policy.controller_config().ranges, source)
        self._start_plan(lambda frame: plan, source)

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
        """Standing at the origin facing +x, under the velocity command."""
        self._push_steps_left = 0
        self._end_plan()
        self.loop.ctrl.set_command(torch.arange(1), torch.tensor([list(self.vel_mps)]),
                                   torch.tensor([self.step_duration_s]), heading=torch.zeros(1),
                                   yaw_rate=torch.tensor([self.yaw_rate_radps]))
        stand(self.loop)
        self.touchdowns.clear()

    # --- footstep plans ---------------------------------------------------------------------
    def _install(self, planner: StepPlanner) -> None:
        ctrl = self.loop.ctrl
        ctrl.planner = planner if ctrl.perception is None else GapAwarePlanner(planner, ctrl.perception.footsteps)

    def _start_plan(self, build: Callable[[Frame], FootstepPlan], source: str) -> None:
        self.plan_walk, self.plan_error = MidWalkPlan(self._velocity_planner, build, self.policy, source), None
        self._install(self.plan_walk)

    def _end_plan(self) -> None:
        """The velocity planner back; the caller sets the velocity command."""
        if self.plan_walk is not None:
            self._install(self._velocity_planner)
            self.plan_walk = None

    def footprints(self) -> list[tuple[int, float, float, float]]:
        """(foot, x, y, yaw), world, of each footstep of the plan walking; [] before it starts."""
        return [] if self.plan_walk is None else self.plan_walk.footprints

    def plan_status(self) -> str | None:
        """Where the plan is, in a few words; None without one."""
        walk = self.plan_walk
        if walk is None:
            return None
        if walk.planner is None:
            return "starts at the next right-foot touchdown"
        count = len(walk.footprints)
        swing = int(self.loop.ctrl.steps_taken[0]) - walk.first_step
        end = np.mean([f[1:3] for f in walk.footprints[-2:]], 0)  # the feet's midpoint where it stops
        away = float(np.linalg.norm(end - self.state().foot_pos[0, :, :2].mean(0).numpy()))
        where = ("a step in place first" if swing == 0 else f"footstep {swing} of {count}" if swing <= count
                 else "done, stepping in place at its end")
        return f"{where}; its end {away:.2f} m away"

    # --- simulation -------------------------------------------------------------------------
    def _build(self) -> None:
        if self.sim is not None:
            self.sim.close()
        ranges = self.policy.controller_config().ranges
        self.terrain, height_map = _build_terrain(self.terrain_choice, ranges.vx_mps[1], self.policy.robot)
        self.sim = make_sim(self.sim_name, 1, self.policy, self.terrain)
        ctrl = make_controller(self.policy, 1, self.sim, height_map)
        self.loop = ControlLoop(self.sim, ctrl)
        self.plan_walk = None  # a new controller: its own planner
        self.set_planner()
        self.set_command(*self.vel_mps, self.step_duration_s, self.yaw_rate_radps)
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
            plan = self.plan_walk
            if plan is not None and plan.planner is not None:  # as the rollout walks a plan
                command_swing(plan, self.loop.ctrl, torch.arange(1), out.state)
            elif plan is not None and plan.error is not None:
                self.plan_error = plan.error
                self.set_command(*self.vel_mps, self.step_duration_s, self.yaw_rate_radps)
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
        vel, t_d, omega = self.vel_mps, self.step_duration_s, self.yaw_rate_radps
        if self.plan_walk is not None and self.plan_walk.planner is not None:  # the plan's commands
            vel, t_d, omega = tuple(ctrl.cmd_vel[0].tolist()), float(ctrl.step_duration_s[0]), float(ctrl.yaw_rate[0])
        return Readout(self.sim_time_s, vel, (float(v[0]), float(v[1])), t_d, omega, self.plan_status(),
                       self.last_error_m, self.falls, self.pushes, real_time_factor)

    def close(self) -> None:
        self.sim.close()


def planner_switches(policy: Policy) -> dict[str, bool]:
    """The planner's on/off fields the page offers, as trained: LS's regulator, and the position
    hold where the planner has one."""
    cfg = policy.planner_config()
    return {name: bool(getattr(cfg, name)) for name in ("regulator", "hold_position")
            if name in {f.name for f in dataclasses.fields(cfg)}}
