"""Simulator backends by name, for training and evaluation alike: `mujoco` (MuJoCo C, every core),
`warp` (MuJoCo Warp on `device`, a GPU or Warp's CPU device; `pip install footfall[gpu]`) and
`pybullet` (the sim-to-sim check). All keep the contract of sim/base.py, for the same robot and
`PhysicsConfig`, so the task and the evaluation above them are one code path each."""

from __future__ import annotations

from footfall.errors import UsageError
from footfall.robot.spec import RobotSpec
from footfall.sim.base import SimBackend
from footfall.sim.physics import PhysicsConfig
from footfall.terrain import Terrain

BACKENDS = ("mujoco", "warp", "pybullet")
PYBULLET_TIMESTEP_S = 0.001  # the sim-to-sim check's own physics step, whatever a policy trained with


def make_backend(name: str, robot: RobotSpec, num_envs: int, control_dt_s: float, physics: PhysicsConfig,
                 num_threads: int = 0, terrain: Terrain | None = None, device: str = "cpu") -> SimBackend:
    """`num_envs` robots stepped every `control_dt_s`. PyBullet takes the gains and ground friction of
    `physics` and keeps its own 1 ms step and the robot's rotor inertia (the robot as built)."""
    if device != "cpu" and name != "warp":
        raise UsageError(f"--device {device}: the {name} backend runs on the CPU; use --backend warp")
    if name == "mujoco":
        from footfall.sim.mujoco_batch import MujocoBatch

        return MujocoBatch(robot, num_envs, control_dt_s, physics, num_threads, terrain)
    if name == "warp":
        try:
            from footfall.sim.warp_batch import WarpBatch
        except ImportError as err:
            raise UsageError(f"--backend warp needs mujoco-warp ({err.name} is missing): "
                             f"pip install 'footfall[gpu]'") from None
        return WarpBatch(robot, num_envs, control_dt_s, physics, num_threads, terrain, device)
    if name == "pybullet":
        from footfall.sim.pybullet_backend import PyBulletSim

        physics = physics.for_robot(robot)
        return PyBulletSim(robot, num_envs, control_dt_s, PYBULLET_TIMESTEP_S, kp_nm_per_rad=physics.kp_nm_per_rad,
                           kd_nms_per_rad=physics.kd_nms_per_rad, ground_friction=physics.ground_friction,
                           terrain=terrain)
    raise UsageError(f"--backend {name!r}: expected one of {', '.join(BACKENDS)}")
