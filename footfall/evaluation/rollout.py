"""Run a trained policy under fixed commands in a simulator backend and record what happened.

Used by every experiment. The control period is `ControlLoop.step` (controller/loop.py), the
training task's own, so evaluation and training run the same planner, observation, clipping,
PD set-points and fall test.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
from torch import Tensor

from footfall.controller.controller import FootstepController, Perception
from footfall.controller.loop import ControlLoop, Terminations
from footfall.controller.policy import Policy
from footfall.errors import CommandError
from footfall.evaluation.metrics import joint_energy
from footfall.planners import StepPlanner, make_planner
from footfall.planners.gap_aware import GapAwareConfig
from footfall.planners.plan import FootstepPlan, PlanPlanner, check_feasible, command_swing, start_commands
from footfall.geometry import to_heading_frame, yaw_of
from footfall.sim.backends import make_backend
from footfall.terrain import Terrain
from footfall.terrain.heightmap import HeightMapConfig


SIMULATORS = ("mujoco", "pybullet")


def make_sim(name: str, num_envs: int, policy: Policy, terrain: Terrain | None = None):
    """A backend for `num_envs` of the policy's robots at its control rate and PD gains, on flat
    ground or on `terrain`. MuJoCo is the policy's training model; PyBullet, the sim-to-sim check,
    models the robot as its description says: its rotor inertia is the description's, whatever a
    policy trained with (the gains are the controller's, so they go with the policy)."""
    if name not in SIMULATORS:
        raise CommandError(f"unknown simulator {name!r}; choose from {', '.join(SIMULATORS)}")
    return make_backend(name, policy.robot, num_envs, policy.control_dt_s, policy.physics_config(),
                        terrain=terrain)


def make_controller(policy: Policy, num_envs: int, sim=None, height_map: HeightMapConfig | None = None,
                    seed: int = 0, planner_overrides: dict | None = None,
                    footsteps: GapAwareConfig | None = None, planner: StepPlanner | None = None) -> FootstepController:
    """The policy's planner (its trained config, with `planner_overrides` replaced), or `planner`
    instead (a PlanPlanner), and controller; with a height map, sampled by the sim's rays, the robot
    sees the ground (controller.Perception)."""
    if planner is None:
        planner = make_planner(policy.planner, policy.planner_config(planner_overrides))
    perception = None
    if height_map is not None:
        perception = Perception(sim.ground_heights, height_map, footsteps or GapAwareConfig(),
                                torch.Generator().manual_seed(seed))
    return FootstepController(policy.robot, num_envs, planner, policy.controller_config(), perception=perception)


def check_commands(policy: Policy, vel: Tensor, step_duration_s: Tensor, yaw_rate: Tensor | None = None) -> None:
    r = policy.controller_config().ranges
    eps = 1e-9
    checks = [("v_x", vel[:, 0], r.vx_mps), ("v_y", vel[:, 1], r.vy_mps),
              ("step duration", step_duration_s, r.step_duration_s)]
    if yaw_rate is not None:
        checks.append(("yaw rate", yaw_rate, r.yaw_rate_radps or (0.0, 0.0)))
    for name, values, (lo, hi) in checks:
        bad = (values < lo - eps) | (values > hi + eps)
        if bad.any():
            untrained = " (it was trained without turning)" if name == "yaw rate" and lo == hi == 0 else ""
            raise CommandError(f"{name} = {float(values[bad][0]):g} is outside the trained range "
                               f"[{lo:g}, {hi:g}]{untrained}")


def stand(loop: ControlLoop, start_xy: Tensor | None = None) -> None:
    """Every robot of the loop standing still in its nominal pose at start_xy (M, 2) m (default:
    the origin), its gait clock restarted in right stance under the commands it has."""
    n, robot = loop.sim.num_envs, loop.ctrl.robot
    ids = torch.arange(n)
    home = torch.tensor([0.0, 0.0, robot.nominal_base_height_m]).repeat(n, 1)
    if start_xy is not None:  # on level ground (terrain generators keep the start flat)
        home[:, :2] = start_xy
    loop.sim.set_state(ids, home, torch.tensor([1.0, 0, 0, 0]).repeat(n, 1), loop.ctrl.nominal_pose.repeat(n, 1))
    loop.ctrl.reset(ids, loop.sim.state())


@dataclass
class RolloutLog:
    """Per-robot records. Steps are counted after `settle_s`; arrays are numpy."""

    dt_s: float
    fell: np.ndarray  # (N,) bool; a simulation that went non-finite counts as a fall
    fall_time_s: np.ndarray  # (N,) s, inf if it did not fall
    sim_failed: np.ndarray  # (N,) bool: the simulation went non-finite (and was reset by its backend)
    step_velocity: list[list[tuple[float, float]]] = field(default_factory=list)  # heading-frame mean v per step
    footstep_error_m: list[list[float]] = field(default_factory=list)  # touchdown vs target, horizontal
    touchdowns: list[list[tuple[int, float, float, float, float]]] = field(default_factory=list)
    """(foot, x, y, target x, target y) per touchdown."""
    touchdown_yaw: list[list[tuple[float, float]]] = field(default_factory=list)
    """(the foot's yaw, its target's) per touchdown, rad."""
    base_xy: np.ndarray | None = None  # (T, N, 2) base position per control step
    base_vel: np.ndarray | None = None  # (T, N, 2) base velocity, heading frame
    base_yaw: np.ndarray | None = None  # (T, N) base yaw per control step, rad, wrapped to (-pi, pi]
    final_xy: np.ndarray | None = None  # (N, 2)
    start_xy: np.ndarray | None = None  # (N, 2) after settling
    mech_work_j: np.ndarray | None = None  # (N,) sum_j integral |tau_j qdot_j| dt after settling, J
    torque_sq_integral: np.ndarray | None = None  # (N,) sum_j integral tau_j^2 dt after settling, N^2 m^2 s


def rollout(policy: Policy, sim, vel: Tensor, step_duration_s: Tensor, seconds: float, settle_s: float = 2.0,
            terminations: Terminations = Terminations(), on_step=None, start_xy: Tensor | None = None,
            height_map: HeightMapConfig | None = None, planner_overrides: dict | None = None,
            footsteps: GapAwareConfig | None = None, plan: FootstepPlan | None = None,
            yaw_rate: Tensor | None = None) -> RolloutLog:
    """Walk N robots (one per command row): vel (N, 2) m/s heading frame, step_duration_s (N,) s,
    yaw_rate (N,) rad/s (None: no turn).

    `sim` is a backend with N robots at the policy's control period. `on_step(k, state, ctrl)`
    is called after every control step (pushes, video frames). A fallen robot stops recording.
    start_xy (N, 2) m places the robots (default: the origin); height_map gives them a height-map
    sensor and gap-aware footsteps (footsteps: their settings); planner_overrides (field -> value) change the policy's planner
    config for this rollout. The commands must be the policy's: its callers check them once, before
    any work (`check_commands`). With a plan every robot walks it (planners/plan.py; `walk_plan`):
    vel and step_duration_s are its first swing's (`start_commands`), and at each touchdown the
    next swing's commands are the plan's.
    """
    n = vel.shape[0]
    ranges = policy.controller_config().ranges
    planner = PlanPlanner(plan, policy.robot, n, yaw_rate_radps=ranges.yaw_rate_radps) if plan is not None else None
    ctrl = make_controller(policy, n, sim, height_map, planner_overrides=planner_overrides, footsteps=footsteps,
                           planner=planner)
    loop = ControlLoop(sim, ctrl, terminations)
    ctrl.set_command(torch.arange(n), vel, step_duration_s, yaw_rate=yaw_rate)
    stand(loop, start_xy)
    steps = int(round(seconds / ctrl.cfg.control_dt_s))
    settle = int(round(settle_s / ctrl.cfg.control_dt_s))
    log = RolloutLog(dt_s=ctrl.cfg.control_dt_s, fell=np.zeros(n, bool), fall_time_s=np.full(n, np.inf),
                     sim_failed=np.zeros(n, bool),
                     step_velocity=[[] for _ in range(n)], footstep_error_m=[[] for _ in range(n)],
                     touchdowns=[[] for _ in range(n)], touchdown_yaw=[[] for _ in range(n)],
                     mech_work_j=np.zeros(n), torque_sq_integral=np.zeros(n))
    xy, v, yaw = [], [], []
    for k in range(steps):
        # a robot that fell is not recorded any more: stop simulating it (PyBullet steps each world in turn)
        out = loop.step(policy.act(loop.observe()), active=torch.from_numpy(~log.fell))
        state, events = out.state, out.events
        if planner is not None and events.touchdown.any():  # the plan's commands for the swing that starts
            command_swing(planner, ctrl, torch.nonzero(events.touchdown).squeeze(-1), state)
        failed = out.sim_failed.numpy() & ~log.fell
        log.sim_failed |= failed
        down = out.fell.numpy() | failed
        new = down & ~log.fell
        log.fall_time_s[new] = (k + 1) * log.dt_s
        log.fell |= down
        if k + 1 == settle:
            log.start_xy = state.base_pos[:, :2].numpy().copy()
        xy.append(state.base_pos[:, :2].numpy().copy())
        v.append(to_heading_frame(state.base_lin_vel[:, :2], ctrl.heading).numpy())
        yaw.append(yaw_of(state.base_quat).numpy().copy())
        if k + 1 > settle:
            # Torques and speeds sampled once per control step: the PD set-point is constant over it.
            live = ~log.fell
            work, tau_sq = joint_energy(state.joint_torque.numpy()[None], state.joint_vel.numpy()[None], log.dt_s)
            log.mech_work_j[live] += work[live]
            log.torque_sq_integral[live] += tau_sq[live]
            step_v = to_heading_frame(ctrl.step_vel, ctrl.heading).numpy()
            for i in np.flatnonzero(events.touchdown.numpy() & ~log.fell):
                foot = int(events.touchdown_foot[i])
                log.step_velocity[i].append((float(step_v[i, 0]), float(step_v[i, 1])))
                log.footstep_error_m[i].append(float(events.touchdown_error_m[i]))
                # the target that foot was tracking was replaced only for the other foot, so it is still here
                tx, ty = (float(t) for t in ctrl.targets[i, foot, :2])
                fx, fy = (float(t) for t in state.foot_pos[i, foot, :2])
                log.touchdowns[i].append((foot, fx, fy, tx, ty))
                log.touchdown_yaw[i].append((float(state.foot_yaw[i, foot]), float(ctrl.targets[i, foot, 2])))
        if on_step is not None:
            on_step(k, state, ctrl)
    log.base_xy, log.base_vel, log.base_yaw = np.stack(xy), np.stack(v), np.stack(yaw)
    log.final_xy = log.base_xy[-1]
    if log.start_xy is None:
        log.start_xy = log.base_xy[0]
    return log


def walk_plan(policy: Policy, sim, plan: FootstepPlan, stop_s: float = 2.0, **options) -> RolloutLog:
    """Every robot of `sim` walks `plan` from the start (`stand`), then steps in place for stop_s;
    PlanError first unless the robot and the policy can walk it. Every touchdown is recorded:
    touchdown 0 is the left foot's first swing, in place, touchdown i + 1 lands on footsteps[i].
    `options` are `rollout`'s."""
    check_feasible(plan, policy.robot, policy.controller_config().ranges)
    return rollout(policy, sim, *start_commands(plan, sim.num_envs), plan.duration_s + stop_s, settle_s=0.0,
                   plan=plan, **options)
