"""Many robot simulations in MuJoCo Warp (`pip install footfall[gpu]`), on a GPU or on Warp's CPU
device, as torch views of Warp's arrays: no host copies between physics and the task.

The same model (sim/mujoco_model.py), physics settings and contract (sim/base.py) as
`MujocoBatch`; what differs is only how the worlds are stepped. Warp steps every world at once,
so the per-world operations of the contract are masks: a reset is `reset_data_keyframe` with a
per-world key (-1 leaves a world alone), robots not `active` are stepped and then put back.
Per-robot randomisation uses Warp's batched model fields (one row per world).
"""

from __future__ import annotations

import contextlib

import mujoco_warp as mjw
import torch
import warp as wp
from torch import Tensor

from footfall.robot.spec import RobotSpec
from footfall.sim.mujoco_model import GROUND_GROUP, SOLE_SITES, build_model
from footfall.sim.physics import PhysicsConfig
from footfall.sim.state import RobotState
from footfall.terrain import Terrain

_PER_WORLD = ("actuator_gainprm", "actuator_biasprm", "geom_friction", "body_mass")  # randomised per robot
_RAY_TOP_M = 5.0  # height-map rays start this high, as MujocoBatch's


class WarpBatch:
    """`num_envs` robot simulations in one MuJoCo Warp model (a `SimBackend`) on `device`
    ("cpu" or "cuda[:k]"). Tensors of `state()` live on that device and are views of Warp's arrays."""

    def __init__(self, robot: RobotSpec, num_envs: int, control_dt_s: float = 0.02, physics: PhysicsConfig = PhysicsConfig(),
                 num_threads: int = 0, terrain: Terrain | None = None, device: str = "cpu"):
        if num_envs < 1:
            raise ValueError(f"number of environments must be positive, got {num_envs}")
        physics = physics.for_robot(robot)
        self.physics, self.num_envs, self.robot = physics, num_envs, robot
        self.substeps = max(1, round(control_dt_s / physics.timestep_s))
        self.control_dt_s = self.substeps * physics.timestep_s
        self.num_threads = 1  # Warp schedules its own kernels; the argument is the C backend's
        self.device = torch.device(device)
        self._sole_forward = torch.tensor(robot.sole.forward, dtype=torch.float32, device=self.device)  # foot frame
        self._wp_device = wp.get_device(str(self.device))
        self.model = mjm = build_model(robot, physics, terrain)
        assert all(mjm.body_rootid[1:] == mjm.body(robot.base_body).id), "one robot, every other body its own"
        with self._scope():
            self._m = mjw.put_model(mjm, batch_sizes={name: num_envs for name in _PER_WORLD})
            # the solver stops at its iteration limits as MuJoCo C does, silently there: not a fault
            self._m.opt.warn_overflow &= ~(mjw.OverflowType.LS_ITERATIONS | mjw.OverflowType.ITERATIONS)
            self._d = mjw.make_data(mjm, nworld=num_envs)
        m, d, t = self._m, self._d, wp.to_torch
        self._qpos_adr = [int(mjm.joint(j).qposadr[0]) for j in robot.joint_names]
        self._dof_adr = [int(mjm.joint(j).dofadr[0]) for j in robot.joint_names]
        self._base_id = mjm.body(robot.base_body).id
        self._sole_ids = [mjm.site(name).id for name in SOLE_SITES]
        self._knee_ids = [mjm.body(name).id for name in robot.knee_bodies]
        self._qpos, self._qvel, self._ctrl, self._time = t(d.qpos), t(d.qvel), t(d.ctrl), t(d.time)
        self._force, self._touch = t(d.actuator_force), t(d.sensordata)
        self._site_xpos, self._site_xmat = t(d.site_xpos), t(d.site_xmat)  # (N, nsite, 3), (N, nsite, 3, 3)
        self._xipos, self._xpos, self._xfrc = t(d.xipos), t(d.xpos), t(d.xfrc_applied)
        self._gain, self._bias = t(m.actuator_gainprm), t(m.actuator_biasprm)  # (N, nu, 10)
        self._friction, self._mass = t(m.geom_friction), t(m.body_mass)  # (N, ngeom, 3), (N, nbody)
        self._nominal_kp = torch.tensor(physics.kp_nm_per_rad, device=self.device)
        self._nominal_kd = torch.tensor(physics.kd_nms_per_rad, device=self.device)
        self._nominal_friction = self._friction[..., 0].clone()
        self._nominal_base_mass = float(mjm.body_mass[self._base_id])
        self._home = torch.tensor(mjm.key("home").qpos, dtype=torch.float32, device=self.device)
        self._ground = mjw._src.types.vec6(*[1 if g == GROUND_GROUP else 0 for g in range(6)])
        self._graph = None  # on a GPU, the control period's physics steps as one CUDA graph
        self.reset_to_home(torch.arange(num_envs, device=self.device))

    def _scope(self) -> contextlib.ExitStack:
        """Warp on this backend's device and, on a GPU, on torch's current stream (no races)."""
        scope = contextlib.ExitStack()
        scope.enter_context(wp.ScopedDevice(self._wp_device))
        if self.device.type == "cuda":
            scope.enter_context(wp.ScopedStream(wp.stream_from_torch(self.device)))
        return scope

    # --- state ---------------------------------------------------------------------------
    def state(self) -> RobotState:
        q, v = self._qpos, self._qvel
        mats = self._site_xmat[:, self._sole_ids]  # (N, 2, 3, 3)
        f = self._sole_forward  # the sole's forward axis in the world: mats @ f
        foot_yaw = torch.atan2((mats[..., 1, :] * f).sum(-1), (mats[..., 0, :] * f).sum(-1))
        return RobotState(
            base_pos=q[:, 0:3], base_quat=q[:, 3:7], base_lin_vel=v[:, 0:3], base_ang_vel=v[:, 3:6],
            joint_pos=q[:, self._qpos_adr], joint_vel=v[:, self._dof_adr], joint_torque=self._force,
            foot_pos=self._site_xpos[:, self._sole_ids], foot_yaw=foot_yaw,
            foot_force_z=self._touch, com_pos=self._robot_com(),
            knee_height=self._xpos[:, self._knee_ids, 2],
        )

    def _robot_com(self) -> Tensor:
        """(N, 3) the robot's CoM from each world's own body masses. Not `subtree_com`: MuJoCo
        Warp's set_const keeps one subtree mass for all worlds, so it misses the randomised base
        mass. Every body but the world's (which holds only the ground) is the robot's."""
        mass = self._mass[:, 1:]
        return (mass[..., None] * self._xipos[:, 1:]).sum(1) / mass.sum(1, keepdim=True)

    def ground_heights(self, points_xy: Tensor, ids: Tensor | None = None) -> Tensor:
        """Ground height (M, K) under world points (M, K, 2) of robots ids (default all), by rays
        cast down onto the ground geoms only; NaN where none is hit."""
        rows = torch.arange(self.num_envs, device=self.device) if ids is None else ids.to(self.device)
        k = points_xy.shape[1]
        pnt = torch.zeros(self.num_envs, k, 3, device=self.device)
        pnt[rows, :, :2] = points_xy.to(self.device, torch.float32)
        pnt[..., 2] = _RAY_TOP_M
        vec = torch.zeros_like(pnt)
        vec[..., 2] = -1.0
        with self._scope():
            dist = wp.zeros((self.num_envs, k), dtype=float)
            mjw.rays(self._m, self._d, wp.from_torch(pnt, dtype=wp.vec3), wp.from_torch(vec, dtype=wp.vec3),
                     self._ground, True, wp.full(k, -1, dtype=int), dist, wp.zeros((self.num_envs, k), dtype=int),
                     wp.zeros((self.num_envs, k), dtype=wp.vec3))
        d = wp.to_torch(dist)[rows]
        return torch.where(d >= 0, _RAY_TOP_M - d, torch.full_like(d, float("nan")))

    # --- control -------------------------------------------------------------------------
    def step(self, joint_targets: Tensor, active: Tensor | None = None) -> Tensor:
        """Hold `joint_targets` (N, J) rad for one control period where `active` (N,) bool
        (default all). Returns (N,) bool: worlds whose state went non-finite; they are reset."""
        self._ctrl.copy_(joint_targets)
        held = None if active is None or bool(active.all()) else ~active.to(self.device)
        if held is not None:  # Warp steps every world: keep the state of those that must not move
            kept = (self._qpos[held].clone(), self._qvel[held].clone(), self._time[held].clone())
        with self._scope():
            self._physics_steps()
            if held is not None:
                self._qpos[held], self._qvel[held], self._time[held] = kept
                mjw.forward(self._m, self._d)
        failed = ~(torch.isfinite(self._qpos).all(1) & torch.isfinite(self._qvel).all(1))
        if bool(failed.any()):
            self.reset_to_home(torch.nonzero(failed).squeeze(-1))
        return failed

    def _physics_steps(self) -> None:
        """`substeps` physics steps, then mj_forward: mj_step leaves sites, CoM, sensors and
        actuator forces at the state before its last integration, and the controller must read
        the state it acts on (MujocoBatch's mjbatch does the same, forward=True)."""
        if self.device.type != "cuda":
            self._period()
            return
        if self._graph is None:  # the first call compiles the kernels, which a capture cannot
            self._period()
            with wp.ScopedCapture() as capture:
                self._period()
            self._graph = capture.graph
            return
        wp.capture_launch(self._graph)

    def _period(self) -> None:
        for _ in range(self.substeps):
            mjw.step(self._m, self._d)
        mjw.forward(self._m, self._d)

    def set_base_force(self, force_n: Tensor) -> None:
        """External force (N, 3) at the base's CoM, held until changed (push pulses)."""
        self._xfrc[:, self._base_id, :3] = force_n.to(self.device)

    def model_fault(self, world: int) -> str | None:
        for name in _PER_WORLD:
            if not bool(torch.isfinite(wp.to_torch(getattr(self._m, name))[world]).all()):  # (N, ...) each
                return f"its model's {name} is not finite"
        return None

    def close(self) -> None:
        self._m = self._d = self._graph = None

    # --- resets --------------------------------------------------------------------------
    def reset_to_home(self, ids: Tensor) -> None:
        self._reset(torch.as_tensor(ids, device=self.device, dtype=torch.long))
        with self._scope():
            mjw.fwd_kinematics(self._m, self._d)

    def set_state(self, ids: Tensor, base_pos: Tensor, base_quat: Tensor, joint_pos: Tensor,
                  base_lin_vel: Tensor | None = None, joint_vel: Tensor | None = None) -> None:
        """Place robots `ids` (M,) at a pose: base (M, 3), (M, 4), joints (M, 10); velocities zero
        unless given."""
        if len(ids) == 0:
            return
        ids = ids.to(self.device)
        self._reset(ids)
        dev = self.device
        self._qpos[ids, 0:3], self._qpos[ids, 3:7] = base_pos.to(dev), base_quat.to(dev)
        self._qpos[ids[:, None], self._qpos_adr] = joint_pos.to(dev)
        if base_lin_vel is not None:
            self._qvel[ids, 0:3] = base_lin_vel.to(dev)
        if joint_vel is not None:
            self._qvel[ids[:, None], self._dof_adr] = joint_vel.to(dev)
        # kinematics only: sites, CoM and knees are what the controller reads before the next step
        with self._scope():
            mjw.fwd_kinematics(self._m, self._d)

    def _reset(self, ids: Tensor) -> None:
        """Worlds ids to the home keyframe (time, forces, warm starts cleared), the others untouched."""
        if len(ids) == 0:
            return
        key = torch.full((self.num_envs,), -1, dtype=torch.int32, device=self.device)
        key[ids] = 0
        with self._scope():
            mjw.reset_data_keyframe(self._m, self._d, wp.from_torch(key))
        self._xfrc[ids] = 0.0

    def add_base_velocity(self, ids: Tensor, delta_xy: Tensor) -> None:
        """Push: add (M, 2) m/s to the base's world-frame horizontal velocity."""
        self._qvel[ids.to(self.device), 0:2] += delta_xy.to(self.device)

    # --- randomisation -------------------------------------------------------------------
    def set_actuator_scales(self, ids: Tensor, kp_scale: Tensor, kd_scale: Tensor, strength: Tensor) -> None:
        """Per-robot PD gain and motor-strength factors, each (M, 10): tau = s (kp' e - kd' qdot)."""
        ids, dev = ids.to(self.device), self.device
        kp = self._nominal_kp * kp_scale.to(dev) * strength.to(dev)
        kd = self._nominal_kd * kd_scale.to(dev) * strength.to(dev)
        self._gain[ids, :, 0], self._bias[ids, :, 1], self._bias[ids, :, 2] = kp, -kp, -kd

    def set_friction_and_mass(self, friction_scale: Tensor, added_base_mass_kg: Tensor) -> None:
        """Per-robot ground friction factor (N,) and mass added to the base (N,), for the whole run."""
        self._friction[..., 0] = self._nominal_friction * friction_scale.to(self.device)[:, None]
        self._mass[:, self._base_id] = self._nominal_base_mass + added_base_mass_kg.to(self.device)
        with self._scope():
            mjw.set_const(self._m, self._d)  # subtree masses and inertias follow the new mass

