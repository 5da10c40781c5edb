"""PyBullet backend: the sim-to-sim simulator, same robot, same `RobotState`, same controller.

One PyBullet world per robot (DIRECT, headless), 1 ms physics steps, PD torques
tau = kp (q_des - q) - kd qdot, clipped, applied at every step as in MuJoCo.

PyBullet has no joint armature: it loads the robot's model with each rotor inertia folded into its
link (robot/pybullet_model.py), a real sim-to-sim difference left for the policy to tolerate.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pybullet as pb
import torch
from torch import Tensor

from footfall.robot.pybullet_model import pybullet_urdf
from footfall.robot.spec import RobotSpec
from footfall.sim.state import RobotState
from footfall.terrain import Terrain


def _to_wxyz(q_xyzw) -> list[float]:
    return [q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]]


def _positions_and_velocities(joint_states) -> tuple[list[float], list[float]]:
    """getJointStates' positions and velocities, J each."""
    return [s[0] for s in joint_states], [s[1] for s in joint_states]


def _cross(a, b) -> np.ndarray:
    """np.cross of two 3-vectors, the same products in the same order, without its axis handling
    (a tenth of a state read)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def inertial_offset(client: int, body: int):
    """Pose of the base's inertial frame in its link frame. PyBullet's base pose is that of its
    principal inertia frame, not the URDF link frame we report."""
    info = pb.getDynamicsInfo(body, -1, physicsClientId=client)
    return info[3], info[4]


def reset_base_pose(client: int, body: int, offset, pos, quat_wxyz) -> None:
    """Place the base link frame at pos (3,) with orientation quat_wxyz (4,)."""
    w, x, y, z = quat_wxyz
    com, com_quat = pb.multiplyTransforms(list(pos), [x, y, z, w], *offset)
    pb.resetBasePositionAndOrientation(body, com, com_quat, physicsClientId=client)


_GROUND_FILTER_GROUP = 2  # collision group of the ground; height-map rays test only it
_RAY_TOP_M = 5.0


def _add_ground(client: int, terrain: Terrain | None) -> int:
    """A plane, or the terrain as a height field (PyBullet centres it at the body's origin, halfway
    between its lowest and highest point; data index = x + y * rows)."""
    if terrain is None:
        shape = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client)
        position = [0.0, 0.0, 0.0]
    else:
        h = terrain.heights_m
        shape = pb.createCollisionShape(pb.GEOM_HEIGHTFIELD, meshScale=[terrain.cell_m, terrain.cell_m, 1.0],
                                        heightfieldData=h.ravel().tolist(), numHeightfieldRows=h.shape[1],
                                        numHeightfieldColumns=h.shape[0], physicsClientId=client)
        position = [*terrain.center_xy, (float(h.min()) + float(h.max())) / 2]
    body = pb.createMultiBody(0, shape, basePosition=position, physicsClientId=client)
    pb.setCollisionFilterGroupMask(body, -1, _GROUND_FILTER_GROUP, -1, physicsClientId=client)
    return body


class PyBulletSim:
    """`num_envs` independent PyBullet worlds stepped in turn (a `SimBackend`, sim/base.py), with
    explicit PD torques at every physics step."""

    def __init__(self, robot: RobotSpec, num_envs: int, control_dt_s: float = 0.02, timestep_s: float = 0.001,
                 kp_nm_per_rad: tuple[float, ...] = (), kd_nms_per_rad: tuple[float, ...] = (),
                 ground_friction: float = 1.0, solver_iterations: int = 50, terrain: Terrain | None = None):
        """Gains default to the robot description's; the rotor inertia is always the description's
        (the robot as built)."""
        if num_envs < 1:
            raise ValueError(f"number of environments must be positive, got {num_envs}")
        self.num_envs = num_envs
        self.timestep_s = timestep_s
        self.substeps = max(1, round(control_dt_s / timestep_s))
        self.control_dt_s = self.substeps * timestep_s
        self.num_threads = 1
        self.robot = robot
        self._nominal_kp = np.asarray(kp_nm_per_rad or robot.kp_nm_per_rad, dtype=np.float64)
        self._nominal_kd = np.asarray(kd_nms_per_rad or robot.kd_nms_per_rad, dtype=np.float64)
        self._torque_limits = [float(x) for x in robot.torque_limit_nm]
        self._sole_point_m = np.array(robot.sole.point_m)
        self._sole_forward = np.array(robot.sole.forward)  # in the foot frame
        self.kp = np.tile(self._nominal_kp, (num_envs, 1))  # (N, J) per robot, randomisable
        self.kd = np.tile(self._nominal_kd, (num_envs, 1))
        self._ground_friction = ground_friction
        self._clients, self._robots, self._grounds = [], [], []
        self._urdf_dir = tempfile.TemporaryDirectory(prefix="footfall-pybullet-")
        urdf = Path(self._urdf_dir.name) / f"{robot.name}_rotors.urdf"
        urdf.write_text(pybullet_urdf(robot))
        for _ in range(num_envs):
            c = pb.connect(pb.DIRECT)
            pb.setGravity(0, 0, -9.81, physicsClientId=c)
            pb.setPhysicsEngineParameter(fixedTimeStep=timestep_s, numSolverIterations=solver_iterations,
                                         physicsClientId=c)
            ground = _add_ground(c, terrain)
            pb.changeDynamics(ground, -1, lateralFriction=ground_friction, physicsClientId=c)
            body = pb.loadURDF(str(urdf), [0, 0, robot.nominal_base_height_m],
                               flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
            self._clients.append(c)
            self._robots.append(body)
            self._grounds.append(ground)
        c, r = self._clients[0], self._robots[0]
        names = {pb.getJointInfo(r, j, physicsClientId=c)[1].decode(): j for j in range(pb.getNumJoints(r, physicsClientId=c))}
        links = {pb.getJointInfo(r, j, physicsClientId=c)[12].decode(): j for j in range(pb.getNumJoints(r, physicsClientId=c))}
        self._joints = [names[n] for n in robot.joint_names]
        self._feet = [links[f] for f in robot.foot_bodies]
        self._knees = [links[name] for name in robot.knee_bodies]
        self._num_links = pb.getNumJoints(r, physicsClientId=c)
        masses = np.array([pb.getDynamicsInfo(r, j, physicsClientId=c)[0] for j in range(-1, self._num_links)])
        self._masses = np.tile(masses, (num_envs, 1))  # (N, links + 1), the base first
        self._nominal_base_mass = float(masses[0])
        self._inertial_local = inertial_offset(c, r)
        self._inertial_local_inv = pb.invertTransform(*self._inertial_local)
        for c, r in zip(self._clients, self._robots):
            pb.setJointMotorControlArray(r, list(range(self._num_links)), pb.VELOCITY_CONTROL,
                                         forces=[0.0] * self._num_links, physicsClientId=c)
            for foot in self._feet:
                pb.changeDynamics(r, foot, lateralFriction=1.0, physicsClientId=c)
        self._force = np.zeros((num_envs, 3))
        self._q_des = np.tile(np.asarray(robot.nominal_pose_rad), (num_envs, 1))  # PD set-points held
        self._state: RobotState | None = None
        self.reset_to_home(torch.arange(num_envs))

    def close(self) -> None:
        for c in self._clients:
            pb.disconnect(c)
        self._clients = []
        self._urdf_dir.cleanup()

    # --- state ---------------------------------------------------------------------------
    def _read(self, i: int) -> dict:
        c, r = self._clients[i], self._robots[i]
        com, com_quat = pb.getBasePositionAndOrientation(r, physicsClientId=c)
        base, quat_xyzw = pb.multiplyTransforms(com, com_quat, *self._inertial_local_inv)
        base = np.array(base)
        rot = np.array(pb.getMatrixFromQuaternion(quat_xyzw)).reshape(3, 3)
        v_com, omega = (np.array(x) for x in pb.getBaseVelocity(r, physicsClientId=c))
        v_base = v_com + _cross(omega, base - np.array(com))
        q, qd = _positions_and_velocities(pb.getJointStates(r, self._joints, physicsClientId=c))
        links = pb.getLinkStates(r, list(range(self._num_links)), computeForwardKinematics=True, physicsClientId=c)
        link_com = np.array([com] + [link[0] for link in links])
        feet, yaws = [], []
        for f in self._feet:
            frame_rot = np.array(pb.getMatrixFromQuaternion(links[f][5])).reshape(3, 3)
            feet.append(np.array(links[f][4]) + frame_rot @ self._sole_point_m)
            forward = frame_rot @ self._sole_forward  # the sole's forward axis in the world
            yaws.append(np.arctan2(forward[1], forward[0]))
        force = [sum(pt[9] for pt in pb.getContactPoints(r, linkIndexA=f, physicsClientId=c)) for f in self._feet]
        return {
            "base_pos": base, "base_quat": _to_wxyz(quat_xyzw), "base_lin_vel": v_base,
            "base_ang_vel": rot.T @ omega, "joint_pos": q, "joint_vel": qd, "joint_torque": self._pd_torque(i, q, qd),
            "foot_pos": feet, "foot_yaw": yaws, "foot_force_z": force,
            "com_pos": (self._masses[i][:, None] * link_com).sum(0) / self._masses[i].sum(),
            "knee_height": [links[k][4][2] for k in self._knees],
        }

    def state(self) -> RobotState:
        if self._state is None:
            rows = [self._read(i) for i in range(self.num_envs)]
            self._state = RobotState(**{k: torch.tensor(np.array([row[k] for row in rows]), dtype=torch.float32)
                                        for k in rows[0]})
        return self._state

    # --- control -------------------------------------------------------------------------
    def step(self, joint_targets: Tensor, active: Tensor | None = None) -> Tensor:
        """Hold `joint_targets` (N, J) rad for one control period, in the worlds where `active`
        (N,) bool (default all). Returns (N,) bool: worlds whose state went non-finite; they are
        reset to the home pose, as MuJoCo resets its own."""
        self._q_des[:] = joint_targets.detach().numpy().astype(np.float64)
        stepped = np.ones(self.num_envs, bool) if active is None else active.numpy().astype(bool)
        pushed = self._force.any(1)
        joints = self._joints
        for i, (c, r) in enumerate(zip(self._clients, self._robots)):
            if not stepped[i]:
                continue
            force = list(self._force[i])
            # most of an evaluation's time outside Bullet is this loop: nothing in it that a control step fixes
            for _ in range(self.substeps):
                q, qd = _positions_and_velocities(pb.getJointStates(r, joints, physicsClientId=c))
                tau = self._pd_torque(i, q, qd)
                pb.setJointMotorControlArray(r, joints, pb.TORQUE_CONTROL, forces=tau, physicsClientId=c)
                if pushed[i]:
                    com = pb.getBasePositionAndOrientation(r, physicsClientId=c)[0]
                    pb.applyExternalForce(r, -1, force, com, pb.WORLD_FRAME, physicsClientId=c)
                pb.stepSimulation(physicsClientId=c)
        self._state = None
        state = self.state()
        failed = ~(torch.isfinite(state.base_pos).all(-1) & torch.isfinite(state.joint_pos).all(-1)
                   & torch.isfinite(state.base_lin_vel).all(-1) & torch.isfinite(state.joint_vel).all(-1))
        if failed.any():
            self.reset_to_home(failed.nonzero().squeeze(-1))
        return failed

    def reset_to_home(self, ids: Tensor) -> None:
        """Robots ids (M,) standing still in the nominal pose at the origin."""
        m = len(ids)
        self.set_state(ids, torch.tensor([[0.0, 0.0, self.robot.nominal_base_height_m]]).repeat(m, 1),
                       torch.tensor([[1.0, 0, 0, 0]]).repeat(m, 1), torch.tensor(self.robot.nominal_pose_rad).repeat(m, 1))

    def _pd_torque(self, i: int, q: list[float], qd: list[float]) -> list[float]:
        """World i's clipped PD torque at joint state (q, qd): what it applies from there, and what
        `state()` reports (MuJoCo's actuator force is the same law at the same state)."""
        # Float by float, not as arrays: numpy's dispatch on ten joints costs more than the arithmetic,
        # and this runs every substep. The same operations in the same order give the same doubles;
        # the clip keeps NaN, as np.clip does.
        torques = []
        for kp, kd, target, p, v, limit in zip(self.kp[i].tolist(), self.kd[i].tolist(), self._q_des[i].tolist(),
                                               q, qd, self._torque_limits):
            t = kp * (target - p) - kd * v
            torques.append(-limit if t < -limit else limit if t > limit else t)
        return torques

    def set_base_force(self, force_n: Tensor) -> None:
        """External force (N, 3) at the base's CoM, held until changed (push pulses)."""
        self._force[:] = force_n.numpy()

    def ground_heights(self, points_xy: Tensor, ids: Tensor | None = None) -> Tensor:
        """Ground height (M, K) under world points (M, K, 2) for robots ids (default all), by rays
        cast down that test only the ground (the robot does not occlude); NaN where none is hit."""
        rows = range(self.num_envs) if ids is None else ids.tolist()
        pts = points_xy.detach().numpy().astype(np.float64)
        out = np.full(pts.shape[:2], np.nan)
        for m, i in enumerate(rows):
            top = [[x, y, _RAY_TOP_M] for x, y in pts[m]]
            bottom = [[x, y, -_RAY_TOP_M] for x, y in pts[m]]
            hits = pb.rayTestBatch(top, bottom, collisionFilterMask=_GROUND_FILTER_GROUP,
                                   physicsClientId=self._clients[i])
            out[m] = [h[3][2] if h[0] >= 0 else np.nan for h in hits]
        return torch.from_numpy(out).float()

    def add_base_velocity(self, ids: Tensor, delta_xy: Tensor) -> None:
        for i, dv in zip(ids.tolist(), delta_xy.numpy()):
            c, r = self._clients[i], self._robots[i]
            v, w = pb.getBaseVelocity(r, physicsClientId=c)
            pb.resetBaseVelocity(r, [v[0] + dv[0], v[1] + dv[1], v[2]], w, physicsClientId=c)
        self._state = None

    def set_actuator_scales(self, ids: Tensor, kp_scale: Tensor, kd_scale: Tensor, strength: Tensor) -> None:
        idx = ids.numpy().astype(np.int64)
        self.kp[idx] = self._nominal_kp[None] * kp_scale.numpy() * strength.numpy()
        self.kd[idx] = self._nominal_kd[None] * kd_scale.numpy() * strength.numpy()

    def set_friction_and_mass(self, friction_scale: Tensor, added_base_mass_kg: Tensor) -> None:
        for i, (c, r) in enumerate(zip(self._clients, self._robots)):
            # Bullet multiplies the two bodies' coefficients; the feet keep 1.0
            pb.changeDynamics(self._grounds[i], -1, lateralFriction=self._ground_friction * float(friction_scale[i]),
                              physicsClientId=c)
            self._masses[i, 0] = self._nominal_base_mass + float(added_base_mass_kg[i])
            pb.changeDynamics(r, -1, mass=self._masses[i, 0], physicsClientId=c)
        self._state = None

    def model_fault(self, world: int) -> str | None:
        c = self._clients[world]
        friction = pb.getDynamicsInfo(self._grounds[world], -1, physicsClientId=c)[1]
        for name, values in (("ground friction", [friction]), ("masses", self._masses[world]),
                             ("kp", self.kp[world]), ("kd", self.kd[world])):
            if not np.isfinite(values).all():
                return f"its {name} is not finite"
        return None

    def set_state(self, ids: Tensor, base_pos: Tensor, base_quat: Tensor, joint_pos: Tensor,
                  base_lin_vel: Tensor | None = None, joint_vel: Tensor | None = None) -> None:
        for row, i in enumerate(ids.tolist()):
            c, r = self._clients[i], self._robots[i]
            reset_base_pose(c, r, self._inertial_local, base_pos[row].tolist(), base_quat[row].tolist())
            v = [0.0, 0.0, 0.0] if base_lin_vel is None else base_lin_vel[row].tolist()
            pb.resetBaseVelocity(r, v, [0.0, 0.0, 0.0], physicsClientId=c)
            for k, j in enumerate(self._joints):
                qd = 0.0 if joint_vel is None else float(joint_vel[row, k])
                pb.resetJointState(r, j, float(joint_pos[row, k]), qd, physicsClientId=c)
            self._force[i] = 0.0
        self._state = None
