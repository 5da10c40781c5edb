"""The paper's metrics, as plain functions of recorded trajectories (numpy in, floats out)."""

from __future__ import annotations

import numpy as np

def velocity_tracking(step_vx_mps: np.ndarray, command_mps: float) -> dict:
    """Per-step mean forward velocities (S,) against the command: MAE and the velocities' std, m/s."""
    v = np.asarray(step_vx_mps, dtype=float)
    if v.size == 0:
        return {"steps": 0, "mae_mps": None, "std_mps": None, "mean_mps": None}
    return {"steps": int(v.size), "mae_mps": float(np.abs(v - command_mps).mean()),
            "std_mps": float(v.std()), "mean_mps": float(v.mean())}


def joint_energy(torque_nm: np.ndarray, joint_vel_rps: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """From traces (T, N, J) of joint torque and speed: (sum_j integral |tau_j w_j| dt in J,
    sum_j integral tau_j^2 dt in N^2 m^2 s), each (N,). Negative work counts: nothing is recovered."""
    tau, w = np.asarray(torque_nm, float), np.asarray(joint_vel_rps, float)
    return np.abs(tau * w).sum(axis=(0, 2)) * dt_s, (tau ** 2).sum(axis=(0, 2)) * dt_s


def cost_of_transport(mech_work_j: float, torque_sq_integral: float, mass_kg: float, distance_m: float,
                      winding_resistance_ohm: float, torque_constant_nm_per_a: float) -> dict:
    """Mechanical and electrical cost of transport, J/(kg m) (Torricelli et al. 2015, as the paper).

    mechanical = sum_j integral |tau_j w_j| dt / (m d);
    electrical = (mechanical work + copper losses sum_j integral R (tau_j / k_t)^2 dt) / (m d).
    `torque_sq_integral` is sum_j integral tau_j^2 dt; R is per actuator, an assumption (the data sheet: not
    published).
    """
    if distance_m <= 0:
        return {"mechanical_j_per_kg_m": None, "electrical_j_per_kg_m": None}
    copper_j = winding_resistance_ohm * torque_sq_integral / torque_constant_nm_per_a ** 2
    return {"mechanical_j_per_kg_m": float(mech_work_j / (mass_kg * distance_m)),
            "electrical_j_per_kg_m": float((mech_work_j + copper_j) / (mass_kg * distance_m)),
            "copper_loss_j": float(copper_j), "mechanical_work_j": float(mech_work_j)}


def impulses_in_disk(rng: np.random.Generator, count: int, max_impulse_ns: float) -> np.ndarray:
    """(count, 2) impulse vectors, N s, uniform over the disk of radius max_impulse_ns."""
    radius = max_impulse_ns * np.sqrt(rng.uniform(size=count))
    angle = rng.uniform(0, 2 * np.pi, size=count)
    return np.stack([radius * np.cos(angle), radius * np.sin(angle)], -1)


def success_rate(fell: np.ndarray) -> float:
    fell = np.asarray(fell, bool)
    return float(1.0 - fell.mean()) if fell.size else float("nan")
