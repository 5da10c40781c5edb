"""Physics settings of a simulator backend, apart from any simulator (loading a policy imports no
physics engine)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from footfall.robot import constants as C
from footfall.validation import NON_NEGATIVE, POSITIVE, at_least, length


@dataclass(frozen=True)
class PhysicsConfig:
    """Simulation settings shared by every backend."""

    timestep_s: float = 0.005
    """Physics step. 200 Hz keeps 1024 batched simulations fast on 2 cores; the PD loop runs here."""
    solver_iterations: int = 4
    ls_iterations: int = 8
    kp_nm_per_rad: tuple[float, ...] = C.KP_NM_PER_RAD
    kd_nms_per_rad: tuple[float, ...] = C.KD_NMS_PER_RAD
    armature_kgm2: float = C.ARMATURE_KGM2
    ground_friction: float = 1.0

    DOMAINS: ClassVar = {"timestep_s": (POSITIVE,), "solver_iterations": (at_least(1),), "ls_iterations": (at_least(1),),
                         "kp_nm_per_rad": (POSITIVE, length(C.NUM_JOINTS)),
                         "kd_nms_per_rad": (NON_NEGATIVE, length(C.NUM_JOINTS)),
                         "armature_kgm2": (NON_NEGATIVE,), "ground_friction": (POSITIVE,)}
