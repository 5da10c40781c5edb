"""The training task: a robot walking on planned footsteps, batched MuJoCo, rsl_rl `VecEnv`.

One `step(actions)`:
  1-2. one period of the control loop (controller/loop.py, the same as every evaluation's): PD
     set-points from the clipped actions, physics (non-finite sims reset), the gait clock
     (touchdowns recorded, new footstep targets planned), falls;
  3. pushes; rewards (each term logged); time-outs;
  4. finished episodes reset (randomised gains, new commands), commands resampled on schedule;
  5. observations: actor gets uniform noise, critic the clean copy.

`extras["log"]` keys (means over environments this step): `rew/<term>` weighted reward terms,
`metrics/velocity_error_mps`, `metrics/footstep_error_m` (touchdowns this step),
`metrics/nonfinite_resets` (count), `metrics/falls` (count).

A world whose simulation fails again right after each reset has a fault in its model (a randomised
field gone non-finite), which no reset mends: it is taken out of the batch (`retired`: no longer
stepped, reset or rewarded, never done, out of the means) and named once in `extras["retired"]`,
{world: what is wrong}; if every world is out, the run cannot go on (RunError).
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict
from torch import Tensor

from footfall.controller.controller import FootstepController, Perception
from footfall.controller.loop import ControlLoop
from footfall.controller.observations import obs_dim, noise_scale
from footfall.errors import RunError
from footfall.planners import make_planner
from footfall.planners.gap_aware import GapAwareConfig
from footfall.geometry import from_heading_frame
from footfall.robot.spec import load_robot
from footfall.sim.backends import make_backend
from footfall.task import rewards as R
from footfall.task.config import TaskConfig

# A world whose simulation fails within this many control steps of the reset that followed its
# last failure, _FAULT_REPEATS failures in a row, is faulty: reset standing, a robot cannot fall,
# let alone blow up honestly, within 0.1 s.
_EARLY_STEPS = 5
_FAULT_REPEATS = 3


class WalkingEnv:
    """rsl_rl VecEnv over `cfg.num_envs` simulations of `cfg.backend`, tensors on `cfg.device`."""

    def __init__(self, cfg: TaskConfig, curriculum: dict | None = None):
        """curriculum: `curriculum_state()` of an earlier run of the same task, so that a resumed run
        goes on at its robots' terrain and push levels and its command scale."""
        if cfg.num_envs < 1:
            raise ValueError(f"--num-envs must be positive, got {cfg.num_envs}")
        self.robot = robot = load_robot(cfg.robot)
        self.cfg = cfg = cfg.for_robot(robot)  # every field left to the robot filled in
        self.device = dev = torch.device(cfg.device)
        self.num_envs = n = cfg.num_envs
        self._reward_params = cfg.reward_params
        self.num_actions = robot.num_joints
        self.generator = torch.Generator(dev).manual_seed(cfg.seed)
        terrain = cfg.terrain.terrain()
        self.sim = make_backend(cfg.backend, robot, n, cfg.controller.control_dt_s, cfg.physics_for(robot), cfg.num_threads,
                                terrain, cfg.device)
        self.terrain_level = torch.zeros(n, dtype=torch.long, device=dev)  # curriculum lane (rough-ground training)
        self.push_level = torch.zeros(n, dtype=torch.long, device=dev)  # push curriculum level
        self._push_velocity_mps = torch.tensor(cfg.push_curriculum.velocities(cfg.randomization.push_velocity_mps),
                                               device=dev)
        self._episode_start_xy = torch.zeros(n, 2, device=dev)
        cur = cfg.command_curriculum
        self.command_scale = cur.start_scale if cur.enabled else 1.0  # of the velocity command ranges
        self._episode_velocity_reward = torch.zeros(n, device=dev)  # unweighted sum over the episode, max 2 per step
        perception = None
        if terrain is not None and cfg.terrain.kind == "gaps":  # the evaluation's map and gap-aware footsteps
            perception = Perception(self._terrain_heights(terrain), footsteps=GapAwareConfig())
        self.ctrl = FootstepController(robot, n, make_planner(cfg.planner, cfg.planner_config_for(robot)),
                                       cfg.controller, dev, perception)
        self.loop = ControlLoop(self.sim, self.ctrl, cfg.terminations)
        self.dt_s = self.loop.dt_s
        self.max_episode_length = int(round(cfg.episode_length_s / self.dt_s))
        self._resample_every = max(1, int(round(cfg.command_resample_s / self.dt_s)))
        self._push_every = max(1, int(round(cfg.randomization.push_interval_s / self.dt_s)))
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.retired = torch.zeros(n, dtype=torch.bool, device=dev)
        self._any_retired = False  # a Python flag: the common case costs no device read per step
        self._failure_streak = torch.zeros(n, dtype=torch.long, device=dev)
        self.actions = torch.zeros(n, robot.num_joints, device=dev)
        self.prev_actions = torch.zeros_like(self.actions)
        self.prev_prev_actions = torch.zeros_like(self.actions)
        self._noise = (noise_scale(robot.num_joints, dev) if cfg.randomization.observation_noise
                       else torch.zeros(obs_dim(robot.num_joints), device=dev))
        # (terms, 1): each term's Table 1 weight times the policy period
        self._weight_per_step = torch.tensor([[getattr(cfg.rewards, name) * self.dt_s] for name in R.TERMS], device=dev)
        self._reward_keys = [f"rew/{name}" for name in R.TERMS]

        if curriculum is not None:
            self._load_curriculum(curriculum)
        rnd = cfg.randomization
        self.sim.set_friction_and_mass(self._uniform(rnd.friction, n), self._uniform(rnd.added_base_mass_kg, n))
        self._reset(torch.arange(n, device=dev))
        if cfg.random_episode_start:
            self.episode_length_buf = torch.randint(0, self.max_episode_length, (n,), generator=self.generator,
                                                    device=dev)
        self._obs = self._observations()

    # --- rsl_rl VecEnv -------------------------------------------------------------------
    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: Tensor) -> tuple[TensorDict, Tensor, Tensor, dict]:
        cfg = self.cfg
        out = self.loop.step(actions, ~self.retired if self._any_retired else None)
        state, events, nonfinite = out.state, out.events, out.sim_failed
        log_nonfinite = nonfinite.sum().float()
        retired_now = self._retire_faulty(nonfinite)
        self.prev_prev_actions, self.prev_actions, self.actions = self.prev_actions, self.actions, out.actions
        self.episode_length_buf += 1
        self._push()
        if cfg.step_command_resample_prob > 0 and events.touchdown.any():
            self._resample_at_touchdown(events.touchdown, state)

        inputs = R.RewardInputs(state, self.ctrl, self.actions, self.prev_actions, self.prev_prev_actions,
                                self.dt_s, cfg.controller.action_scale_rad, self._reward_params)
        raw = torch.stack([term(inputs) for term in R.TERMS.values()])  # (terms, N)
        weighted = raw * self._weight_per_step  # one product and one mean for all terms
        reward = weighted.sum(0)
        in_batch = weighted[:, ~self.retired] if self._any_retired else weighted
        log = dict(zip(self._reward_keys, in_batch.mean(1).tolist()))
        if cfg.command_curriculum.enabled:
            self._episode_velocity_reward += raw[list(R.TERMS).index("velocity_tracking")]

        if cfg.only_positive_rewards:
            reward = torch.clamp(reward, min=0.0)
        fell = out.fell
        time_out = self.episode_length_buf >= self.max_episode_length
        if self._any_retired:
            fell, time_out, nonfinite = fell & ~self.retired, time_out & ~self.retired, nonfinite & ~self.retired
            reward[self.retired] = 0.0
        reward -= cfg.rewards.termination * fell.float()
        reward[nonfinite] = 0.0  # the state was replaced by the home pose: nothing to credit
        done = fell | time_out | nonfinite

        cmd_world = from_heading_frame(self.ctrl.cmd_vel, self.ctrl.heading)
        velocity_error = torch.linalg.norm(cmd_world - state.base_lin_vel[:, :2], dim=-1)
        touchdown = events.touchdown
        if self._any_retired:
            velocity_error, touchdown = velocity_error[~self.retired], touchdown & ~self.retired
        log["metrics/velocity_error_mps"] = velocity_error.mean()
        if touchdown.any():
            log["metrics/footstep_error_m"] = events.touchdown_error_m[touchdown].mean()
        log["metrics/nonfinite_resets"] = log_nonfinite
        log["metrics/falls"] = fell.sum().float()

        done_ids = torch.nonzero(done).squeeze(-1)
        if cfg.command_curriculum.enabled:
            self._update_command_scale(time_out & ~fell & ~nonfinite)
            log["metrics/command_scale"] = torch.tensor(self.command_scale)
        if cfg.terrain.levels > 0:
            self._update_levels(done_ids, fell, state)
            log["metrics/terrain_level"] = self.terrain_level.float().mean()
        if cfg.push_curriculum.levels > 0:
            self._update_push_levels(done_ids, fell, time_out & ~fell & ~nonfinite)
            log["metrics/push_velocity_mps"] = self._push_velocity_mps[self.push_level].mean()
        self._reset(done_ids)
        resample = (self.episode_length_buf % self._resample_every == 0) & ~done
        self._sample_commands(torch.nonzero(resample).squeeze(-1))
        self._obs = self._observations()
        extras = {"time_outs": time_out & ~fell, "log": log}
        if retired_now:
            extras["retired"] = retired_now
        return self._obs, reward, done, extras

    def curriculum_state(self) -> dict:
        """What the curricula reached: per robot (N,) its terrain lane and push level, and the
        command scale."""
        return {"terrain_level": self.terrain_level.cpu(), "push_level": self.push_level.cpu(),
                "command_scale": self.command_scale}

    def _load_curriculum(self, state: dict) -> None:
        for key, top in (("terrain_level", self.cfg.terrain.levels), ("push_level", self.cfg.push_curriculum.levels)):
            level = getattr(self, key)
            saved = state.get(key)
            if saved is not None and saved.shape == level.shape:  # another robot count: start at level 0
                level.copy_(saved.to(self.device).clamp(0, max(top - 1, 0)))
        self.command_scale = float(state.get("command_scale", self.command_scale))

    # --- pieces --------------------------------------------------------------------------
    def _retire_faulty(self, failed: Tensor) -> dict[int, str]:
        """Take the worlds whose simulation keeps failing right after its reset out of the batch;
        returns {world: what is wrong with its model} for those taken out now."""
        streak = self._failure_streak
        streak[failed] += 1
        streak[~failed & (self.episode_length_buf > _EARLY_STEPS)] = 0  # it lived: that failure was its state's
        faulty = torch.nonzero((streak >= _FAULT_REPEATS) & ~self.retired).squeeze(-1).tolist()
        if not faulty:
            return {}
        found = {i: self.sim.model_fault(i) or "no randomised field of its model is non-finite" for i in faulty}
        self.retired[faulty] = True
        self._any_retired = True
        if bool(self.retired.all()):
            raise RunError(f"every world's simulation fails again right after its reset (world {faulty[0]}: "
                           f"{found[faulty[0]]}): nothing is left to train on")
        return found

    def _uniform(self, bounds: tuple[float, float], *shape: int) -> Tensor:
        lo, hi = bounds
        return lo + (hi - lo) * torch.rand(*shape, generator=self.generator, device=self.device)

    def _observations(self) -> TensorDict:
        clean = self.loop.observe()
        noisy = clean + self._noise * (2 * torch.rand(clean.shape, generator=self.generator, device=self.device) - 1)
        return TensorDict({"policy": noisy, "critic": clean}, batch_size=[self.num_envs])

    def _terrain_heights(self, terrain):
        """Ground heights for gap training, read from the terrain itself: what the evaluation's rays
        see without noise, at a small fraction of their cost (1,800 points per planned step, for
        tens of robots per step)."""
        def heights(points_xy: Tensor, _ids: Tensor) -> Tensor:
            return torch.as_tensor(terrain.height_at(points_xy.cpu().numpy()), dtype=torch.float32, device=self.device)
        return heights

    def _sample_commands(self, ids: Tensor) -> None:
        m = len(ids)
        if m == 0:
            return
        r = self.cfg.controller.ranges
        vel = self.command_scale * torch.stack([self._uniform(r.vx_mps, m), self._uniform(r.vy_mps, m)], -1)
        u = torch.rand(m, generator=self.generator, device=self.device)
        vel[u < self.cfg.zero_command_prob] = 0.0
        vel[(u >= self.cfg.zero_command_prob) & (u < self.cfg.zero_command_prob + self.cfg.forward_only_prob), 1] = 0.0
        step_duration_s = self._uniform(r.step_duration_s, m)
        yaw_rate = None
        if r.turning:  # drawn only where turning is trained: the draws without it stay as they were
            yaw_rate = self.command_scale * self._uniform(r.yaw_rate_radps, m)
            yaw_rate[torch.rand(m, generator=self.generator, device=self.device) < self.cfg.zero_yaw_rate_prob] = 0.0
        self.ctrl.set_command(ids, vel, step_duration_s, yaw_rate=yaw_rate)

    def _resample_at_touchdown(self, touchdown: Tensor, state) -> None:
        """A new command for a share of the robots that just touched down, and their new swing's
        footstep planned for it."""
        draw = torch.rand(self.num_envs, generator=self.generator, device=self.device)
        ids = torch.nonzero(touchdown & (draw < self.cfg.step_command_resample_prob)).squeeze(-1)
        if len(ids):
            self._sample_commands(ids)
            if self.cfg.heading_jump_rad > 0:
                j = self.cfg.heading_jump_rad
                self.ctrl.heading[ids] += self._uniform((-j, j), len(ids))
            self.ctrl.replan(ids, state)

    def _reset(self, ids: Tensor) -> None:
        m = len(ids)
        if m == 0:
            return
        rnd = self.cfg.randomization
        joints = self.ctrl.nominal_pose + 0.05 * (2 * torch.rand(m, self.robot.num_joints, generator=self.generator,
                                                                 device=self.device) - 1)
        base = torch.tensor([0.0, 0.0, self.robot.nominal_base_height_m], device=self.device).repeat(m, 1)
        base[:, 1] = self.terrain_level[ids].float() * self.cfg.terrain.lane_width_m  # the lane's start pad
        self._episode_start_xy[ids] = base[:, :2]
        quat = torch.tensor([1.0, 0.0, 0.0, 0.0], device=self.device).repeat(m, 1)
        start_yaw = None
        if self.cfg.random_start_heading:  # a turn about z: (cos(yaw / 2), 0, 0, sin(yaw / 2))
            start_yaw = self._uniform((-math.pi, math.pi), m)
            quat[:, 0], quat[:, 3] = torch.cos(start_yaw / 2), torch.sin(start_yaw / 2)
        self.sim.set_state(ids, base, quat, joints)
        self.sim.set_actuator_scales(ids, self._uniform(rnd.kp_scale, m, self.robot.num_joints),
                                     self._uniform(rnd.kd_scale, m, self.robot.num_joints),
                                     self._uniform(rnd.motor_strength, m, 1).expand(m, self.robot.num_joints))
        self.episode_length_buf[ids] = 0
        self._episode_velocity_reward[ids] = 0.0
        self.actions[ids] = self.prev_actions[ids] = self.prev_prev_actions[ids] = 0.0
        if self.cfg.controller.ranges.turning:  # the robot restarts facing its base's heading
            self.ctrl.heading[ids] = 0.0 if start_yaw is None else start_yaw
        self._sample_commands(ids)
        if self.cfg.start_at_command:
            self.sim.add_base_velocity(ids, from_heading_frame(self.ctrl.cmd_vel[ids], self.ctrl.heading[ids]))
        self.ctrl.reset(ids, self.sim.state())

    def _update_command_scale(self, finished: Tensor) -> None:
        """Widen the command ranges once the episodes finished this step tracked them well."""
        if not finished.any():
            return
        cur = self.cfg.command_curriculum
        share = self._episode_velocity_reward[finished] / (2.0 * self.episode_length_buf[finished].clamp(min=1))
        if float(share.mean()) >= cur.promote_at:
            self.command_scale = min(1.0, self.command_scale + cur.step)

    def _update_levels(self, ids: Tensor, fell: Tensor, state) -> None:
        """Curriculum: up a lane after walking far enough without a fall, down one after a fall."""
        if len(ids) == 0:
            return
        walked = torch.linalg.norm(state.base_pos[ids, :2] - self._episode_start_xy[ids], dim=-1)
        up = ~fell[ids] & (walked > self.cfg.terrain.promote_distance_m)
        step = torch.where(fell[ids], -1, torch.where(up, 1, 0))
        self.terrain_level[ids] = (self.terrain_level[ids] + step).clamp(0, self.cfg.terrain.levels - 1)

    def _update_push_levels(self, ids: Tensor, fell: Tensor, survived: Tensor) -> None:
        """Push curriculum: up a level after an episode survived to its time limit, down after a fall."""
        step = torch.where(fell[ids], -1, torch.where(survived[ids], 1, 0))
        self.push_level[ids] = (self.push_level[ids] + step).clamp(0, self.cfg.push_curriculum.levels - 1)

    def _push(self) -> None:
        due = (self.episode_length_buf % self._push_every == 0) & (self.episode_length_buf > 0) & ~self.retired
        ids = torch.nonzero(due).squeeze(-1)
        if len(ids) and self._push_velocity_mps.max() > 0:
            v = self._push_velocity_mps[self.push_level[ids]].unsqueeze(-1)  # (M, 1) per robot's level
            self.sim.add_base_velocity(ids, v * (2 * torch.rand(len(ids), 2, generator=self.generator,
                                                                device=self.device) - 1))
