"""The contract every simulator backend keeps (`MujocoBatch`, `PyBulletSim`), as rsl_rl's `VecEnv`
is for environments. The controller, the training task and every evaluation talk to physics only
through it; tests/test_backends.py runs one suite against each backend.

Conventions. N robots, one world each; tensors are CPU float32, SI units, world frame unless a
field of `RobotState` says otherwise. `ids` is an (M,) long tensor of robot indices.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from torch import Tensor

from footfall.sim.state import RobotState


@runtime_checkable
class SimBackend(Protocol):
    num_envs: int
    control_dt_s: float
    """One control period: a whole number of physics steps (the controller asserts it is its own)."""
    num_threads: int

    def state(self) -> RobotState:
        """The robots' state after the last step or reset. Read-only, and valid until the next call
        that changes the simulation: its tensors may be views of the backend's buffers (MuJoCo's
        are), so clone what must outlive a step."""

    def step(self, joint_targets: Tensor, active: Tensor | None = None) -> Tensor:
        """Hold PD set-points (N, J) rad for one control period, in the worlds where `active` (N,)
        bool (default all; the others are not stepped). Returns (N,) bool: worlds whose state went
        non-finite (or that the engine flagged unstable). Those are already reset to the home pose,
        so the state stays finite; the caller decides what the failure means."""

    def reset_to_home(self, ids: Tensor) -> None:
        """Robots ids standing still in the nominal pose at the origin, no external force."""

    def set_state(self, ids: Tensor, base_pos: Tensor, base_quat: Tensor, joint_pos: Tensor,
                  base_lin_vel: Tensor | None = None, joint_vel: Tensor | None = None) -> None:
        """Place robots ids: base (M, 3) m and (M, 4) w-x-y-z, joints (M, 10) rad; velocities (M, 3)
        m/s world and (M, 10) rad/s, zero unless given. External forces are cleared."""

    def add_base_velocity(self, ids: Tensor, delta_xy: Tensor) -> None:
        """A push as a velocity change: add (M, 2) m/s to the base's world-frame horizontal velocity."""

    def set_base_force(self, force_n: Tensor) -> None:
        """External force (N, 3) N at the base's centre of mass, held until changed (push pulses)."""

    def ground_heights(self, points_xy: Tensor, ids: Tensor | None = None) -> Tensor:
        """Ground height (M, K) m under world points (M, K, 2) for robots ids (default all), by rays
        that see only the ground; NaN where a ray hits nothing."""

    def set_actuator_scales(self, ids: Tensor, kp_scale: Tensor, kd_scale: Tensor, strength: Tensor) -> None:
        """Per-robot factors (M, 10) on the PD gains and the motor strength: tau = s (kp' e - kd' qdot)."""

    def set_friction_and_mass(self, friction_scale: Tensor, added_base_mass_kg: Tensor) -> None:
        """Per-robot ground-friction factor (N,) and mass added to the base (N,) kg, for the whole run."""

    def model_fault(self, world: int) -> str | None:
        """What is wrong with world's own model where a field of it randomised per robot (friction,
        masses, PD gains) is not finite, by name; None where they all are. A state that goes
        non-finite again right after every reset is such a fault, which no reset mends."""

    def close(self) -> None:
        """Release the engine's resources (worlds, connections, files); the backend is unusable after."""
