"""Many MuJoCo simulations of a robot stepped in C on all cores (`mjbatch`), as torch views.

The backend owns physics only: it fills `RobotState` and takes joint-position targets, which
MuJoCo's position actuators turn into clipped PD torques at every physics step.
"""

from __future__ import annotations

import mjbatch
import mujoco
import numpy as np
import torch
from torch import Tensor

from footfall.robot.spec import RobotSpec
from footfall.sim.mujoco_model import GROUND_GROUP, SOLE_SITES, build_model
from footfall.sim.physics import PhysicsConfig
from footfall.sim.state import RobotState
from footfall.terrain import Terrain

_F32 = np.float32
# MuJoCo resets a simulation whose qpos, qvel or qacc went bad and only counts a warning
_UNSTABLE = [int(w) for w in (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                              mujoco.mjtWarning.mjWARN_BADQACC)]
_WARNING_COUNT = 1  # mjWarningStat is (lastinfo, number): lastinfo is the DOF index, often 0


def _columns(indices: list[int]) -> slice | list[int]:
    """Evenly spaced indices as a slice: a strided view costs a few microseconds where indexing
    (N, ...) state columns with a list copies at ~50 us, and a step reads ten such columns."""
    indices = [int(i) for i in indices]
    step = indices[1] - indices[0] if len(indices) > 1 else 1
    if step > 0 and all(b - a == step for a, b in zip(indices, indices[1:])):
        return slice(indices[0], indices[-1] + 1, step)
    return list(indices)


_RAY_TOP_M = 5.0  # height-map rays start this high
_GROUND_ONLY = np.array([1 if g == GROUND_GROUP else 0 for g in range(6)], dtype=np.uint8)


class MujocoBatch:
    """`num_envs` robot simulations (a `SimBackend`, sim/base.py). `step()` advances one control
    period of `substeps` physics steps. Tensors returned by `state()` are live views of MuJoCo's
    buffers where the types allow."""

    def __init__(self, robot: RobotSpec, num_envs: int, control_dt_s: float = 0.02, physics: PhysicsConfig = PhysicsConfig(),
                 num_threads: int = 0, terrain: Terrain | None = None):
        if num_envs < 1:
            raise ValueError(f"number of environments must be positive, got {num_envs}")
        self.physics = physics = physics.for_robot(robot)
        self.robot = robot
        self._sole_forward = torch.tensor(robot.sole.forward, dtype=torch.float32)  # in the foot frame
        self.num_envs = num_envs
        self.substeps = max(1, round(control_dt_s / physics.timestep_s))
        self.control_dt_s = self.substeps * physics.timestep_s
        self.model = build_model(robot, physics, terrain)
        # forward=True: sites, CoM and sensors are current with qpos when the controller reads them.
        self.batch = mjbatch.Batch(self.model, num_envs, num_threads, forward=True)
        self.num_threads = self.batch.num_threads
        m = self.model
        self._qpos_adr = _columns([m.joint(j).qposadr[0] for j in robot.joint_names])
        self._dof_adr = _columns([m.joint(j).dofadr[0] for j in robot.joint_names])
        self._base_id = m.body(robot.base_body).id
        self._sole_ids = _columns([m.site(name).id for name in SOLE_SITES])
        self._knee_ids = _columns([m.body(name).id for name in robot.knee_bodies])
        self._home = self.model.key("home").qpos.copy()

        b = self.batch
        self._qpos64, self._qvel64 = b.bind("qpos"), b.bind("qvel")  # writable views of the state
        t = torch.from_numpy
        self._ctrl = b.bind("ctrl", _F32)
        self._force = t(b.bind("actuator_force", _F32))
        self._site_xpos, self._site_xmat = t(b.bind("site_xpos", _F32)), t(b.bind("site_xmat", _F32))
        self._touch = t(b.bind("sensordata", _F32))
        self._subtree_com, self._xpos = t(b.bind("subtree_com", _F32)), t(b.bind("xpos", _F32))
        self._xfrc = b.bind("xfrc_applied", _F32)
        self._warning = b.bind("warning")
        self._time = b.bind("time")
        self._gain, self._bias = b.expand("actuator_gainprm"), b.expand("actuator_biasprm")
        self._key_qpos, self._key_qvel = b.expand("key_qpos"), b.expand("key_qvel")  # (N, 1, nq), (N, 1, nv)
        self._friction, self._mass = b.expand("geom_friction"), b.expand("body_mass")
        self._nominal_kp = np.array(physics.kp_nm_per_rad, dtype=np.float64)
        self._nominal_kd = np.array(physics.kd_nms_per_rad, dtype=np.float64)
        self._nominal_friction = self._friction.copy()
        self._per_world = {"geom_friction": self._friction, "body_mass": self._mass,
                           "actuator_gainprm": self._gain, "actuator_biasprm": self._bias}
        self._nominal_base_mass = float(m.body_mass[self._base_id])
        self._state: RobotState | None = None  # built once per state change: a step reads it 2-3 times
        self.reset_to_home(np.arange(num_envs))

    # --- state ---------------------------------------------------------------------------
    def state(self) -> RobotState:
        if self._state is None:
            self._state = self._read_state()
        return self._state

    def _read_state(self) -> RobotState:
        q = torch.from_numpy(self._qpos64).float()  # the state rows are float64; copy to float32
        v = torch.from_numpy(self._qvel64).float()
        soles = self._site_xpos[:, self._sole_ids]
        mats = self._site_xmat[:, self._sole_ids]  # (N, 2, 9), row-major: row r is m[3 r: 3 r + 3]
        f = self._sole_forward  # the sole's forward axis in the world: mats @ f
        foot_yaw = torch.atan2((mats[..., 3:6] * f).sum(-1), (mats[..., 0:3] * f).sum(-1))
        return RobotState(
            base_pos=q[:, 0:3], base_quat=q[:, 3:7], base_lin_vel=v[:, 0:3], base_ang_vel=v[:, 3:6],
            joint_pos=q[:, self._qpos_adr], joint_vel=v[:, self._dof_adr], joint_torque=self._force,
            foot_pos=soles, foot_yaw=foot_yaw, foot_force_z=self._touch,
            com_pos=self._subtree_com[:, self._base_id], knee_height=self._xpos[:, self._knee_ids, 2],
        )

    def ground_heights(self, points_xy: Tensor, ids: Tensor | None = None) -> Tensor:
        """Ground height (M, K) under world points (M, K, 2) for robots ids (default all), by rays
        cast down onto the ground geom only (the robot does not occlude); NaN where none is hit."""
        rows = np.arange(self.num_envs) if ids is None else ids.numpy().astype(np.int64)
        k = points_xy.shape[1]
        pnt = np.zeros((self.num_envs, k, 3), dtype=np.float64)
        pnt[rows, :, :2] = points_xy.detach().numpy()
        pnt[..., 2] = _RAY_TOP_M
        vec = np.zeros_like(pnt)
        vec[..., 2] = -1.0
        dist = np.empty((self.num_envs, k), dtype=np.float64)
        self.batch.rays(pnt, vec, dist, geomgroup=_GROUND_ONLY, ids=rows)
        dist = dist[rows]
        return torch.from_numpy(np.where(dist >= 0, _RAY_TOP_M - dist, np.nan)).float()

    # --- control -------------------------------------------------------------------------
    def step(self, joint_targets: Tensor, active: Tensor | None = None) -> Tensor:
        """Hold `joint_targets` (N, J) rad for one control period, for the robots where `active`
        (N,) bool (default all; evaluation stops stepping robots that fell). Returns (N,) bool:
        simulations whose state went non-finite or that MuJoCo flagged unstable; they are reset."""
        self._ctrl[:] = joint_targets.detach().numpy()
        before = self._warning[:, _UNSTABLE, _WARNING_COUNT].copy()
        stepped = np.ones(self.num_envs, bool) if active is None else active.numpy().astype(bool)
        time_before = self._time.copy()
        failed = np.zeros(self.num_envs, dtype=bool)
        self._state = None
        try:
            self.batch.step(ids=stepped, nstep=self.substeps)
        except RuntimeError:
            # A MuJoCo error: the others still ran, and a failing simulation keeps the state (and
            # the clock) it had before the call, which is how it is found.
            failed = stepped & (self._time == time_before)
            if not failed.any():
                raise
        failed |= (self._warning[:, _UNSTABLE, _WARNING_COUNT] != before).any(axis=1)
        failed |= ~np.isfinite(self._qpos64).all(axis=1) | ~np.isfinite(self._qvel64).all(axis=1)
        if failed.any():
            self.reset_to_home(np.flatnonzero(failed))
        return torch.from_numpy(failed)

    def set_base_force(self, force_n: Tensor) -> None:
        """External force (N, 3) at the base's CoM, held until changed (push pulses)."""
        self._xfrc[:, self._base_id, :3] = force_n.numpy()

    def model_fault(self, world: int) -> str | None:
        for name, values in self._per_world.items():
            if not np.isfinite(values[world]).all():
                return f"its model's {name} is not finite"
        return None

    def close(self) -> None:
        self.batch = None  # mjbatch frees its worlds and threads with the object

    # --- resets --------------------------------------------------------------------------
    def reset_to_home(self, ids: Tensor | np.ndarray) -> None:
        ids = np.asarray(ids, dtype=np.int64)
        self._key_qpos[ids, 0], self._key_qvel[ids, 0] = self._home, 0.0
        self._reset_to_key(ids)

    def set_state(self, ids: Tensor, base_pos: Tensor, base_quat: Tensor, joint_pos: Tensor,
                  base_lin_vel: Tensor | None = None, joint_vel: Tensor | None = None) -> None:
        """Place robots `ids` (M,) at a pose: base (M, 3), (M, 4), joints (M, 10); velocities zero
        unless given."""
        idx = ids.numpy().astype(np.int64)
        if len(idx) == 0:
            return
        qpos = self._home[None].repeat(len(idx), 0)
        qpos[:, 0:3], qpos[:, 3:7] = base_pos.numpy(), base_quat.numpy()
        qpos[:, self._qpos_adr] = joint_pos.numpy()
        qvel = np.zeros((len(idx), self.model.nv))
        if base_lin_vel is not None:
            qvel[:, 0:3] = base_lin_vel.numpy()
        if joint_vel is not None:
            qvel[:, self._dof_adr] = joint_vel.numpy()
        self._key_qpos[idx, 0], self._key_qvel[idx, 0] = qpos, qvel
        self._reset_to_key(idx)

    def _reset_to_key(self, idx: np.ndarray) -> None:
        # mjbatch's reset always ends in mj_forward: with the pose in each world's own keyframe, a
        # reset to any pose is one mj_forward, not a reset's and then the new pose's.
        self.batch.reset(idx, keyframe=0)
        self._xfrc[idx] = 0.0
        self._state = None

    def add_base_velocity(self, ids: Tensor, delta_xy: Tensor) -> None:
        """Push: add (M, 2) m/s to the base's world-frame horizontal velocity."""
        idx = ids.numpy().astype(np.int64)
        self._qvel64[idx, 0:2] += delta_xy.numpy()
        self._state = None

    # --- randomisation -------------------------------------------------------------------
    def set_actuator_scales(self, ids: Tensor, kp_scale: Tensor, kd_scale: Tensor, strength: Tensor) -> None:
        """Per-robot PD gain and motor-strength factors, each (M, 10): tau = s (kp' e - kd' qdot)."""
        idx = ids.numpy().astype(np.int64)
        kp = self._nominal_kp[None] * kp_scale.numpy() * strength.numpy()
        kd = self._nominal_kd[None] * kd_scale.numpy() * strength.numpy()
        gain = self._gain[idx]
        bias = self._bias[idx]
        gain[..., 0], bias[..., 1], bias[..., 2] = kp, -kp, -kd
        self._gain[idx], self._bias[idx] = gain, bias

    def set_friction_and_mass(self, friction_scale: Tensor, added_base_mass_kg: Tensor) -> None:
        """Per-robot ground friction factor (N,) and mass added to the base (N,), for the whole run."""
        self._friction[:, :, 0] = self._nominal_friction[:, :, 0] * friction_scale.numpy()[:, None]
        self._mass[:, self._base_id] = self._nominal_base_mass + added_base_mass_kg.numpy()
        self.batch.set_const()
