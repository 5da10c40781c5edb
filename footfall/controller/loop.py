"""One control period, the same in training and in every evaluation.

    actions (clipped once) -> PD set-points -> physics for one control period (a `SimBackend`)
    -> gait clock (touchdowns, new footstep targets) -> falls

The training task (task/env.py) adds rewards, resets and pushes around `ControlLoop.step`; an
evaluation rollout (experiments/rollout.py) adds its commands, pushes and records. Both observe
with `ControlLoop.observe` before each decision.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from torch import Tensor

from footfall.controller.controller import FootstepController, StepEvents
from footfall.controller.observations import observe, projected_gravity
from footfall.robot.scaling import RATE, SPEED, FromRobot, described, scaled
from footfall.sim.base import SimBackend
from footfall.sim.state import RobotState
from footfall.validation import NON_NEGATIVE, POSITIVE, within


@dataclass
class Terminations(FromRobot):
    """When a robot counts as fallen, in training and in every evaluation: the robot description's
    heights, and speeds BRUCE's scaled to the robot (`for_robot`, robot/scaling.py)."""

    min_base_height_m: float | None = described("min_base_height_m")
    min_knee_height_m: float | None = described("min_knee_height_m")
    max_gravity_xy: float = 0.7
    max_lin_vel_mps: float | None = scaled(10.0, SPEED)
    max_ang_vel_radps: float | None = scaled(8.0, RATE)

    DOMAINS: ClassVar = {"min_base_height_m": (NON_NEGATIVE,), "min_knee_height_m": (NON_NEGATIVE,),
                         "max_gravity_xy": (within(0, 1),), "max_lin_vel_mps": (POSITIVE,),
                         "max_ang_vel_radps": (POSITIVE,)}


def fallen(state: RobotState, t: Terminations) -> Tensor:
    """(N,) bool: base or knees too low, tilted past |g_x| or |g_y| > max_gravity_xy, or tumbling;
    `t` filled for the robot."""
    g = projected_gravity(state.base_quat)
    return ((state.base_pos[:, 2] < t.min_base_height_m)
            | (state.knee_height.min(-1).values < t.min_knee_height_m)
            | (g[:, :2].abs().max(-1).values > t.max_gravity_xy)
            | (torch.linalg.norm(state.base_lin_vel, dim=-1) > t.max_lin_vel_mps)
            | (torch.linalg.norm(state.base_ang_vel, dim=-1) > t.max_ang_vel_radps))


@dataclass
class ControlStep:
    """What one control period did. Shapes (N,) unless noted."""

    actions: Tensor  # (N, J) the policy's actions as applied (clipped)
    state: RobotState  # after the physics and the clock (the backend's, valid until its next step)
    events: StepEvents
    fell: Tensor  # bool: fallen by the terminations (a failed simulation is not counted here)
    sim_failed: Tensor  # bool: the simulation went non-finite and its backend reset it


class ControlLoop:
    """A backend and a footstep controller stepped together at the controller's control period."""

    def __init__(self, sim: SimBackend, ctrl: FootstepController, terminations: Terminations = Terminations()):
        if abs(sim.control_dt_s - ctrl.cfg.control_dt_s) > 1e-9:
            raise ValueError(f"the simulator's control period ({sim.control_dt_s:g} s, whole physics steps) is not "
                             f"the controller's ({ctrl.cfg.control_dt_s:g} s)")
        self.sim, self.ctrl, self.terminations = sim, ctrl, terminations.for_robot(ctrl.robot)
        self.dt_s = ctrl.cfg.control_dt_s

    def observe(self) -> Tensor:
        """(N, obs_dim) the policy's clean observation of the current state."""
        return observe(self.sim.state(), self.ctrl)

    def step(self, actions: Tensor, active: Tensor | None = None) -> ControlStep:
        """Apply actions (N, J) for one control period in the worlds where `active` (N,) bool
        (default all)."""
        clip = self.ctrl.cfg.action_clip
        actions = torch.clamp(actions, -clip, clip)
        failed = self.sim.step(self.ctrl.joint_targets(actions), active)
        state = self.sim.state()
        events = self.ctrl.advance(state)
        return ControlStep(actions, state, events, fallen(state, self.terminations) & ~failed, failed)
