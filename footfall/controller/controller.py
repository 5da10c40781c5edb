"""The footstep controller: gait clock, step planner, targets and PD set-points.

The same object drives training, MuJoCo evaluation and PyBullet evaluation. It reads only
`RobotState`; one control period is

    obs = observe(backend.state(), ctrl); a = clip(policy(obs))
    backend.step(ctrl.joint_targets(a)); events = ctrl.advance(backend.state())

run by `ControlLoop` (controller/loop.py) in training and in every evaluation.

Gait clock (as the LIPM baseline): phase phi in [0, 1) advances dt / (2 T_d) per control step;
phi in [0, 0.5) is right stance / left swing, then the reverse. When phi crosses 0.5 or 1 the
swing foot touches down (its error to its target is recorded), the other foot becomes the swing
foot and the planner gives it a new target. The stance foot keeps its previous target.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable, ClassVar

import torch
from torch import Tensor

from footfall.planners import PlannerInput, StepPlanner
from footfall.planners.gap_aware import GapAwareConfig, GapAwarePlanner
from footfall.planners.hold import update_anchor
from footfall.geometry import from_heading_frame, quat_rotate, wrap_angle
from footfall.robot.scaling import RATE, SPEED, TIME, FromRobot, scaled
from footfall.robot.spec import RobotSpec
from footfall.sim.state import LEFT, RIGHT, RobotState
from footfall.terrain.heightmap import HeightMapConfig, sense
from footfall.validation import ORDERED, POSITIVE, within


@dataclass(frozen=True)
class CommandRanges(FromRobot):
    """Commands a policy is trained for; evaluation refuses commands outside them. BRUCE's, scaled
    to another robot (robot/scaling.py): a bigger robot walks faster, with longer steps."""

    vx_mps: tuple[float, float] | None = scaled((-0.3, 0.7), SPEED)
    vy_mps: tuple[float, float] | None = scaled((-0.25, 0.25), SPEED)
    step_duration_s: tuple[float, float] | None = scaled((0.2, 0.4), TIME)
    yaw_rate_radps: tuple[float, float] | None = scaled((0.0, 0.0), RATE)
    """Turning, beyond the paper (which keeps the heading): (0, 0) trains none, and then the task
    draws no yaw rate at all, so a policy trained without turning is the same as before turning
    existed. With LS only: each footstep's heading advances omega T_d (planners/ls.py)."""

    DOMAINS: ClassVar = {"vx_mps": (ORDERED, within(-2.0, 2.0)), "vy_mps": (ORDERED, within(-2.0, 2.0)),
                         "step_duration_s": (ORDERED, within(0.1, 1.0)), "yaw_rate_radps": (ORDERED, within(-4.0, 4.0))}

    @property
    def turning(self) -> bool:
        return any(self.yaw_rate_radps or ())  # None (the robot's, not filled in) scales BRUCE's no turning


@dataclass(frozen=True)
class ControllerConfig:
    control_dt_s: float = 0.02
    """Policy period. 50 Hz (the baseline runs at 100 Hz): 10-20 decisions per step for T_d in
    [0.2, 0.4] s, and half the network evaluations, which matters on 2 cores."""
    action_scale_rad: float = 0.25
    """An angle: the same for every robot (Froude scaling keeps angles, robot/scaling.py)."""
    action_clip: float = 10.0
    ranges: CommandRanges = CommandRanges()

    DOMAINS: ClassVar = {"control_dt_s": (POSITIVE,), "action_scale_rad": (POSITIVE,), "action_clip": (POSITIVE,)}


@dataclass
class StepEvents:
    """What happened in the last `advance` call. Shapes (N,)."""

    touchdown: Tensor  # bool: a scheduled step ended
    touchdown_foot: Tensor  # long: which foot touched down (RIGHT / LEFT), valid where touchdown
    touchdown_error_m: Tensor  # horizontal distance from that foot to its target at touchdown


@dataclass
class Perception:
    """A robot that sees the ground: when it plans a step it samples a height map around its base,
    and its footsteps are kept off gaps (planners.gap_aware). One path for every source of heights:
    the simulator's rays in evaluation, the terrain itself in gap training."""

    ground_heights: Callable[[Tensor, Tensor], Tensor]
    """(points (M, K, 2) world xy, robot ids (M,)) -> ground heights (M, K), m."""
    height_map: HeightMapConfig = field(default_factory=HeightMapConfig)
    footsteps: GapAwareConfig = field(default_factory=GapAwareConfig)
    """Filled for the robot by the controller where left to it."""
    generator: torch.Generator | None = None  # for the map's noise


class FootstepController:
    """Batched gait clock and footstep targets for N robots."""

    def __init__(self, robot: RobotSpec, num_envs: int, planner: StepPlanner, cfg: ControllerConfig = ControllerConfig(),
                 device: str | torch.device = "cpu", perception: Perception | None = None):
        """perception None is a blind robot."""
        if perception is not None:
            perception = dataclasses.replace(perception, footsteps=perception.footsteps.for_robot(robot))
            planner = GapAwarePlanner(planner, perception.footsteps)
        self.num_envs, self.planner, self.cfg, self.device = num_envs, planner, cfg, device
        self.perception = perception
        n, dev = num_envs, device
        self.robot = robot
        self.nominal_pose = torch.tensor(robot.nominal_pose_rad, device=dev)
        self._hip_offset = torch.tensor(robot.hip_m, device=dev)  # [RIGHT, LEFT]
        self.phase = torch.zeros(n, device=dev)
        self.cmd_vel = torch.zeros(n, 2, device=dev)  # heading frame, m/s
        self.heading = torch.zeros(n, device=dev)  # rad, integrated from the yaw rate
        self.yaw_rate = torch.zeros(n, device=dev)  # rad/s, heading frame
        self.step_duration_s = torch.full((n,), 0.25, device=dev)
        self.targets = torch.zeros(n, 2, 3, device=dev)  # per foot: x, y (world), heading
        self.step_vel = torch.zeros(n, 2, device=dev)  # v^a_k, world xy
        self.prev_step_vel = torch.zeros(n, 2, device=dev)
        self._step_start_pos = torch.zeros(n, 2, device=dev)
        self._step_elapsed_s = torch.zeros(n, device=dev)
        self.steps_taken = torch.zeros(n, dtype=torch.long, device=dev)
        self.hold_anchor = torch.full((n, 2), float("nan"), device=dev)  # planners/hold.py

    # --- commands --------------------------------------------------------------------------
    def set_command(self, ids: Tensor, vel: Tensor, step_duration_s: Tensor, heading: Tensor | None = None,
                    yaw_rate: Tensor | None = None) -> None:
        """Commanded (v_x, v_y) (M, 2) in the heading frame and step duration (M,) for robots ids;
        optionally their heading (M,) rad now, and the yaw rate (M,) rad/s it turns at from here."""
        self.cmd_vel[ids] = vel
        self.step_duration_s[ids] = step_duration_s
        if heading is not None:
            self.heading[ids] = heading
        if yaw_rate is not None:
            self.yaw_rate[ids] = yaw_rate

    @property
    def swing_is_left(self) -> Tensor:
        return self.phase < 0.5

    @property
    def stance_foot(self) -> Tensor:
        """(N,) long index of the stance foot."""
        return torch.where(self.swing_is_left, RIGHT, LEFT)

    # --- clock -----------------------------------------------------------------------------
    def reset(self, ids: Tensor, state: RobotState) -> None:
        """Start robots ids in right stance with the left foot about to swing."""
        if len(ids) == 0:
            return
        self.phase[ids] = 0.0
        self.targets[ids, :, :2] = state.foot_pos[ids, :, :2]
        self.targets[ids, :, 2] = self.heading[ids, None]
        v0 = from_heading_frame(self.cmd_vel[ids], self.heading[ids])  # so the regulator starts at rest
        self.step_vel[ids], self.prev_step_vel[ids] = v0, v0
        self._step_start_pos[ids] = state.base_pos[ids, :2]
        self._step_elapsed_s[ids] = 0.0
        self.steps_taken[ids] = 0
        self.hold_anchor[ids] = float("nan")
        self._plan(ids, state)

    def advance(self, state: RobotState) -> StepEvents:
        """Advance the clock one control period; at each step switch, record the touchdown and plan."""
        dt = self.cfg.control_dt_s
        self.heading += self.yaw_rate * dt  # exact: adds 0.0 where nothing turns
        old_left_swing = self.swing_is_left
        self.phase = torch.remainder(self.phase + dt / (2.0 * self.step_duration_s), 1.0)
        self._step_elapsed_s += dt
        touchdown = old_left_swing != self.swing_is_left
        foot = torch.where(old_left_swing, LEFT, RIGHT)
        rows = torch.arange(self.num_envs, device=self.device)
        error = torch.linalg.norm(state.foot_pos[rows, foot, :2] - self.targets[rows, foot, :2], dim=-1)
        ids = torch.nonzero(touchdown).squeeze(-1)
        if len(ids):
            v = (state.base_pos[ids, :2] - self._step_start_pos[ids]) / self._step_elapsed_s[ids, None]
            self.prev_step_vel[ids], self.step_vel[ids] = self.step_vel[ids], v
            self._step_start_pos[ids] = state.base_pos[ids, :2]
            self._step_elapsed_s[ids] = 0.0
            self.steps_taken[ids] += 1
            self._plan(ids, state)
        return StepEvents(touchdown=touchdown, touchdown_foot=foot, touchdown_error_m=error)

    def replan(self, ids: Tensor, state: RobotState) -> None:
        """Plan the current swing of robots ids again, under the commands they have now (set right
        after their touchdown, before the swing foot has moved)."""
        self._plan(ids, state)

    def _plan(self, ids: Tensor, state: RobotState) -> None:
        swing_left = self.swing_is_left[ids]
        stance = torch.where(swing_left, RIGHT, LEFT)
        hip = torch.where(swing_left.unsqueeze(-1), self._hip_offset[LEFT], self._hip_offset[RIGHT])
        inp = PlannerInput(
            com_pos=state.com_pos[ids], base_lin_vel=state.base_lin_vel[ids],
            swing_hip_pos=state.base_pos[ids] + quat_rotate(state.base_quat[ids], hip),
            stance_foot_pos=state.foot_pos[ids, stance], swing_is_left=swing_left,
            cmd_vel=self.cmd_vel[ids], heading=self.heading[ids], step_duration_s=self.step_duration_s[ids],
            step_vel=self.step_vel[ids], prev_step_vel=self.prev_step_vel[ids],
            height_map=self._sense(ids, state), hold_anchor=self.hold_anchor[ids],
            env_ids=ids, steps_taken=self.steps_taken[ids], yaw_rate=self.yaw_rate[ids],
        )
        swing = torch.where(swing_left, LEFT, RIGHT)
        target = self.planner.plan(inp)
        self.targets[ids, swing] = target
        self.hold_anchor[ids] = update_anchor(inp.hold_anchor, inp.cmd_vel, inp.stance_foot_pos[:, :2], target[:, :2])

    def _sense(self, ids: Tensor, state: RobotState):
        p = self.perception
        if p is None:
            return None
        return sense(p.ground_heights, ids, state.base_pos[ids, :2], self.heading[ids], p.height_map, p.generator)

    # --- actions ---------------------------------------------------------------------------
    def joint_targets(self, actions: Tensor) -> Tensor:
        """PD set-points (N, J) rad: nominal pose + scaled actions (clipped by `ControlLoop`)."""
        return self.nominal_pose + self.cfg.action_scale_rad * actions

    def stance_target_yaw_error(self, state: RobotState) -> Tensor:
        """(N,) |yaw| rad of the stance foot's heading less its target's."""
        rows = torch.arange(self.num_envs, device=self.device)
        stance = self.stance_foot
        return wrap_angle(state.foot_yaw[rows, stance] - self.targets[rows, stance, 2]).abs()

    def stance_target_distance(self, state: RobotState) -> Tensor:
        """(N,) 3-D distance from the stance foot's sole to its target on the ground (z = 0)."""
        rows = torch.arange(self.num_envs, device=self.device)
        stance = self.stance_foot
        target = torch.cat([self.targets[rows, stance, :2], torch.zeros(self.num_envs, 1, device=self.device)], -1)
        return torch.linalg.norm(state.foot_pos[rows, stance] - target, dim=-1)
