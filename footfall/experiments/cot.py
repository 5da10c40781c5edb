"""`cot`: mechanical and electrical cost of transport at 0.6 m/s over 100 steps (table 4).

Which of ours compares with the paper's: its figures (0.19-0.41, labelled J/(kg m), from Torricelli
et al.) fit the dimensionless E / (m g d). Read as J/(kg m), 0.35 at 0.6 m/s would be
0.35 x 4.65 kg x 0.6 m/s = 1 W for BRUCE, less than a tenth of what its joints do mechanically
(`mechanical_power_w`). The electrical figure adds the copper loss R (tau / k_t)^2 of every
actuator, linear in a winding resistance R that BEAR's data sheet does not give: the summary
holds it for a range of R. The mass is the robot description's; k_t and R default to it too."""

from __future__ import annotations

from dataclasses import dataclass

from footfall.robot.scaling import SPEED, TIME, described, scaled
from footfall.robot.spec import RobotSpec
from footfall.experiments.section import SIGNED, Row, Section, lookup
from footfall.evaluation.metrics import cost_of_transport
from footfall.evaluation.trials import RunSpec, Trial

GRAVITY = 9.81  # m/s^2
NAME = "cot"
QUICK = {"steps": 30}  # footfall report --quick: a first look in a few minutes
# The paper's table 4, labelled J/(kg m); the figures fit E / (m g d) (module docstring).
PAPER = {"lipm": {"electrical_dimensionless": 0.41, "mechanical_dimensionless": 0.20},
         "ls": {"electrical_dimensionless": 0.35, "mechanical_dimensionless": 0.19}}
PANELS = 2


@dataclass
class Config:
    vx_mps: float | None = scaled(0.6, SPEED)
    step_duration_s: float | None = scaled(0.25, TIME)
    steps: int = 100
    settle_s: float = 2.0
    winding_resistance_ohm: float | None = described("winding_resistance_ohm")
    """Per actuator (BRUCE's 0.2 is assumed: not in its data sheet)."""
    torque_constant_nm_per_a: float | None = described("torque_constant_nm_per_a")
    """BEAR: 0.35 N m per A at the joint."""
    winding_resistance_sweep_ohm: tuple[float, ...] = (0.0, 0.1, 0.2, 0.4, 0.8)
    """The electrical figure at each of these resistances too (the same walk: copper loss is linear in R)."""


def validate(cfg: Config, robot: RobotSpec) -> None:
    if cfg.steps < 1 or cfg.winding_resistance_ohm < 0 or cfg.torque_constant_nm_per_a <= 0:
        raise ValueError("need --steps >= 1, --winding-resistance-ohm >= 0 and --torque-constant-nm-per-a > 0")
    if min(cfg.winding_resistance_sweep_ohm, default=0.0) < 0:
        raise ValueError("--winding-resistance-sweep-ohm values must be >= 0")


def trials(cfg: Config) -> dict:
    return {"walk": ([Trial(cfg.vx_mps, 0.0, cfg.step_duration_s)], RunSpec(cfg.steps * cfg.step_duration_s, cfg.settle_s))}


def summarize(cfg: Config, results: dict, robot: RobotSpec) -> dict:
    run = results["walk"][0]
    k_t = cfg.torque_constant_nm_per_a
    out = cost_of_transport(run["mech_work_j"], run["torque_sq_integral"], robot.total_mass_kg, run["distance_m"],
                            cfg.winding_resistance_ohm, k_t)
    seconds = cfg.steps * cfg.step_duration_s
    # Torricelli et al. (the paper's reference) divide by m g d as well: the same figures without units
    dimensionless = {k.replace("_j_per_kg_m", "_dimensionless"): (v / GRAVITY if v is not None else None)
                     for k, v in out.items() if k.endswith("_j_per_kg_m")}
    sweep = []
    for sweep_ohm in cfg.winding_resistance_sweep_ohm:
        e = cost_of_transport(run["mech_work_j"], run["torque_sq_integral"], robot.total_mass_kg, run["distance_m"],
                              sweep_ohm, k_t)["electrical_j_per_kg_m"]
        sweep.append({"winding_resistance_ohm": sweep_ohm, "electrical_j_per_kg_m": e,
                      "electrical_dimensionless": None if e is None else e / GRAVITY})
    return {**out, **dimensionless, "electrical_by_winding_resistance": sweep,
            "mechanical_power_w": out["mechanical_work_j"] / seconds,
            "electrical_power_w": (out["mechanical_work_j"] + out["copper_loss_j"]) / seconds,
            "distance_m": run["distance_m"], "mean_speed_mps": run["distance_m"] / seconds, "fell": run["fell"]}


def plot(data: dict, axes) -> None:
    bars, sweep = axes
    s = data["summary"]
    values = [s.get("mechanical_dimensionless") or 0.0, s.get("electrical_dimensionless") or 0.0]
    bars.bar(["mechanical", "electrical"], values, color=["tab:gray", "tab:orange"])
    bars.set(ylabel="cost of transport E / (m g d)",
             title=f"{data['protocol']['vx_mps']} m/s, R = {data['protocol']['winding_resistance_ohm']} ohm")
    rows = s.get("electrical_by_winding_resistance") or []
    sweep.plot([r["winding_resistance_ohm"] for r in rows], [r["electrical_dimensionless"] for r in rows], "o-",
               color="tab:orange", label="electrical (ours)")
    sweep.axhline(s.get("mechanical_dimensionless") or 0.0, color="tab:gray", label="mechanical (ours)")
    paper = PAPER.get(data["planner"], {})
    if paper:
        sweep.axhline(paper["electrical_dimensionless"], color="k", ls="--", label="the paper's electrical")
    sweep.set(xlabel="assumed winding resistance [ohm]", ylabel="E / (m g d)", title="electrical cost vs R")
    sweep.legend(fontsize=8)


def _ohm(r_ohm: float | None) -> str:
    return "the robot's" if r_ohm is None else f"{r_ohm:g} ohm"


def report_section(cfg: Config) -> Section:
    def at_resistance(r_ohm):
        return Row(f"electrical E / (m g d), R = {r_ohm:g} ohm",
                   lambda s: lookup(s.get("electrical_by_winding_resistance", []), "winding_resistance_ohm", r_ohm,
                                    "electrical_dimensionless"), ".3f")
    return Section("Cost of transport (table 4)", [
        Row("mechanical E / (m g d)", lambda s: s["mechanical_dimensionless"], ".3f",
            paper=lambda p: p.get("mechanical_dimensionless"), paper_spec=".2f", better="lower"),
        Row(f"electrical E / (m g d), R = {_ohm(cfg.winding_resistance_ohm)}", lambda s: s["electrical_dimensionless"],
            ".3f", paper=lambda p: p.get("electrical_dimensionless"), paper_spec=".2f", better="lower"),
        *[at_resistance(r) for r in cfg.winding_resistance_sweep_ohm if r != cfg.winding_resistance_ohm],
        Row("mechanical [J/(kg m)]", lambda s: s["mechanical_j_per_kg_m"], ".3f"),
        Row("electrical [J/(kg m)]", lambda s: s["electrical_j_per_kg_m"], ".3f"),
        Row("mechanical power [W]", lambda s: s.get("mechanical_power_w"), ".1f"),
        Row("mean speed [m/s]", lambda s: s["mean_speed_mps"], ".3f", domain=SIGNED),
    ], note="The paper's figures (labelled J/(kg m)) compare with our dimensionless rows: read as J/(kg m), "
            "its 0.35 at 0.6 m/s would be 0.35 x 4.65 kg x 0.6 m/s = 1 W for BRUCE, a tenth of the mechanical "
            "power its joints deliver. The electrical figure adds each actuator's copper loss R (tau / k_t)^2, "
            "linear in the winding resistance R, which BEAR's data sheet does not give: the rows show it for a "
            "range of R; the mechanical figure does not depend on it.", figures="pair",
            caption="Left: the mechanical and electrical cost at the assumed resistance; right: the electrical "
                    "cost against that resistance, the paper's figure dashed: where the line crosses it is the "
                    "resistance at which ours would match.")
