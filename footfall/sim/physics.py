"""Physics settings of a simulator backend, apart from any simulator (loading a policy imports no
physics engine)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

from footfall.errors import ConfigError
from footfall.robot.spec import RobotSpec
from footfall.validation import NON_NEGATIVE, POSITIVE, at_least


@dataclass(frozen=True)
class PhysicsConfig:
    """Simulation settings shared by every backend. An empty gain or armature tuple stands for
    the robot description's (`for_robot`)."""

    timestep_s: float = 0.005
    """Physics step. 200 Hz keeps 1024 batched simulations fast on 2 cores; the PD loop runs here."""
    solver_iterations: int = 4
    ls_iterations: int = 8
    kp_nm_per_rad: tuple[float, ...] = ()
    kd_nms_per_rad: tuple[float, ...] = ()
    armature_kgm2: tuple[float, ...] = ()
    ground_friction: float = 1.0

    DOMAINS: ClassVar = {"timestep_s": (POSITIVE,), "solver_iterations": (at_least(1),), "ls_iterations": (at_least(1),),
                         "kp_nm_per_rad": (POSITIVE,), "kd_nms_per_rad": (NON_NEGATIVE,),
                         "armature_kgm2": (NON_NEGATIVE,), "ground_friction": (POSITIVE,)}

    def for_robot(self, robot: RobotSpec, prefix: str = "physics.") -> PhysicsConfig:
        """These settings with the robot's gains and armature where none are given; a tuple of
        another length than the robot's joints is a ConfigError."""
        filled = {}
        for name, own in (("kp_nm_per_rad", robot.kp_nm_per_rad), ("kd_nms_per_rad", robot.kd_nms_per_rad),
                          ("armature_kgm2", robot.armature_kgm2)):
            value = getattr(self, name) or own
            if len(value) != robot.num_joints:
                raise ConfigError(f"--{prefix}{name}".replace("_", "-"), value,
                                  f"needs one value per joint of {robot.name} ({robot.num_joints})")
            filled[name] = tuple(value)
        return dataclasses.replace(self, **filled)
