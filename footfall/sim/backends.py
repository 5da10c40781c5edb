"""The training environment's physics, by name: `--backend mujoco` (MuJoCo C, every core) or
`--backend warp` (MuJoCo Warp on `--device`, a GPU or Warp's CPU device; `pip install footfall[gpu]`).
Both keep the contract of sim/base.py, so the task above them is one code path."""

from __future__ import annotations

from footfall.errors import UsageError
from footfall.sim.base import SimBackend
from footfall.sim.physics import PhysicsConfig
from footfall.terrain import Terrain

BACKENDS = ("mujoco", "warp")


def make_backend(name: str, num_envs: int, control_dt_s: float, physics: PhysicsConfig, num_threads: int = 0,
                 terrain: Terrain | None = None, device: str = "cpu") -> SimBackend:
    if name == "mujoco":
        if device != "cpu":
            raise UsageError(f"--device {device}: the mujoco backend runs on the CPU; use --backend warp")
        from footfall.sim.mujoco_batch import MujocoBatch

        return MujocoBatch(num_envs, control_dt_s, physics, num_threads, terrain)
    if name == "warp":
        try:
            from footfall.sim.warp_batch import WarpBatch
        except ImportError as err:
            raise UsageError(f"--backend warp needs mujoco-warp ({err.name} is missing): "
                             f"pip install 'footfall[gpu]'") from None
        return WarpBatch(num_envs, control_dt_s, physics, num_threads, terrain, device)
    raise UsageError(f"--backend {name!r}: expected one of {', '.join(BACKENDS)}")
