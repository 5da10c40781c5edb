"""`cot`: mechanical and electrical cost of transport at 0.6 m/s over 100 steps (table 4)."""

from __future__ import annotations

from dataclasses import dataclass

from footfall.experiments.section import Row, Section, fmt
from footfall.evaluation.metrics import TORQUE_CONSTANT_NM_PER_A, cost_of_transport
from footfall.evaluation.trials import RunSpec, Trial
from footfall.robot import constants as C

GRAVITY = 9.81  # m/s^2
NAME = "cot"
QUICK = {"steps": 30}  # footfall report --quick: a first look in a few minutes
PAPER = {"lipm": {"electrical_j_per_kg_m": 0.41, "mechanical_j_per_kg_m": 0.20},
         "ls": {"electrical_j_per_kg_m": 0.35, "mechanical_j_per_kg_m": 0.19}}
PANELS = 1


@dataclass
class Config:
    vx_mps: float = 0.6
    step_duration_s: float = 0.25
    steps: int = 100
    settle_s: float = 2.0
    winding_resistance_ohm: float = 0.2
    """Per actuator, assumed: BEAR's winding resistance is not in the BRUCE data sheet."""
    torque_constant_nm_per_a: float = TORQUE_CONSTANT_NM_PER_A


def validate(cfg: Config) -> None:
    if cfg.steps < 1 or cfg.winding_resistance_ohm < 0 or cfg.torque_constant_nm_per_a <= 0:
        raise ValueError("need --steps >= 1, --winding-resistance-ohm >= 0 and --torque-constant-nm-per-a > 0")


def trials(cfg: Config) -> dict:
    return {"walk": ([Trial(cfg.vx_mps, 0.0, cfg.step_duration_s)], RunSpec(cfg.steps * cfg.step_duration_s, cfg.settle_s))}


def summarize(cfg: Config, results: dict) -> dict:
    run = results["walk"][0]
    out = cost_of_transport(run["mech_work_j"], run["torque_sq_integral"], C.TOTAL_MASS_KG, run["distance_m"],
                            cfg.winding_resistance_ohm, cfg.torque_constant_nm_per_a)
    seconds = cfg.steps * cfg.step_duration_s
    # Torricelli et al. (the paper's reference) divide by m g d as well: the same figures without units
    dimensionless = {k.replace("_j_per_kg_m", "_dimensionless"): (v / GRAVITY if v is not None else None)
                     for k, v in out.items() if k.endswith("_j_per_kg_m")}
    return {**out, **dimensionless, "distance_m": run["distance_m"], "mean_speed_mps": run["distance_m"] / seconds,
            "fell": run["fell"]}


def plot(data: dict, axes) -> None:
    (ax,) = axes
    s = data["summary"]
    values = [s.get("mechanical_j_per_kg_m") or 0.0, s.get("electrical_j_per_kg_m") or 0.0]
    ax.bar(["mechanical", "electrical"], values, color=["tab:gray", "tab:orange"])
    ax.set(ylabel="cost of transport [J/(kg m)]",
           title=f"{data['protocol']['vx_mps']} m/s, R = {data['protocol']['winding_resistance_ohm']} ohm")


def report_section(cfg: Config) -> Section:
    return Section("Cost of transport (table 4)", [
        Row("electrical [J/(kg m)]", lambda s: fmt(s["electrical_j_per_kg_m"], ".3f"),
            lambda p: fmt(p.get("electrical_j_per_kg_m"), ".2f")),
        Row("mechanical [J/(kg m)]", lambda s: fmt(s["mechanical_j_per_kg_m"], ".3f"),
            lambda p: fmt(p.get("mechanical_j_per_kg_m"), ".2f")),
        Row("electrical, dimensionless E / (m g d)", lambda s: fmt(s["electrical_dimensionless"], ".3f")),
        Row("mechanical, dimensionless E / (m g d)", lambda s: fmt(s["mechanical_dimensionless"], ".3f")),
        Row("mean speed [m/s]", lambda s: fmt(s["mean_speed_mps"], ".3f")),
    ], note="The winding resistance is assumed (BEAR's is not published); the mechanical figure does not "
            "depend on it.", figures="")
