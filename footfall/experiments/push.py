"""`push`: recovery from random horizontal pushes while stepping in place (table 5, fig. 5)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from footfall.experiments.section import RATE, Row, Section
from footfall.evaluation.metrics import impulses_in_disk, success_rate
from footfall.evaluation.trials import RunSpec, Trial
from footfall.robot.scaling import IMPULSE, TIME, scaled
from footfall.robot.spec import RobotSpec
from footfall.validation import check_fits_in_memory

NAME = "push"
QUICK = {"pushes": 30}  # footfall report --quick: a first look in a few minutes
PAPER = {"lipm": {"7": 0.43, "5": 0.68}, "ls": {"7": 0.55, "5": 0.81}}  # table 5: success rate per max impulse, N s
PARTIAL = True  # summarize() copes with trials missing after Ctrl-C
_BYTES_PER_TRIAL = 1000  # measured: 670 B for a trial and its record, before its result


@dataclass
class Config:
    max_impulses_ns: tuple[float, ...] | None = scaled((7.0, 5.0), IMPULSE)
    pushes: int = 500  # per maximum impulse
    pulse_s: float = 0.1  # force pulse duration; force = impulse / pulse
    recover_s: float = 3.0  # success: no fall this long after the push starts
    step_duration_s: float | None = scaled(0.25, TIME)
    settle_s: float = 1.5
    seed: int = 0

    HELP: ClassVar = {"max_impulses_ns": "N s, each at most the robot's mass times its description's "
                                         "largest push velocity (BRUCE: 5 m/s of 4.65 kg, 23.2 N s, 3.4x what "
                                         "its longest step catches); beyond it a robot can only fall"}


def panels(protocol: dict) -> int:
    return len(protocol["max_impulses_ns"])


def validate(cfg: Config, robot: RobotSpec) -> None:
    if cfg.pushes < 1:
        raise ValueError(f"--pushes must be at least 1, got {cfg.pushes}")
    if not cfg.max_impulses_ns or min(cfg.max_impulses_ns) < 0:
        raise ValueError("maximum impulses must be non-negative")
    if max(cfg.max_impulses_ns) > robot.max_push_impulse_ns:
        raise ValueError(f"--max-impulses-ns {max(cfg.max_impulses_ns):g}: at most {robot.max_push_impulse_ns:.1f} N s, "
                         f"a {robot.max_push_velocity_mps:g} m/s change of {robot.name}'s velocity (see --help)")
    if cfg.pulse_s <= 0 or cfg.recover_s <= cfg.pulse_s:
        raise ValueError("need --pulse-s > 0 and --recover-s > --pulse-s")
    check_fits_in_memory("--pushes", cfg.pushes, cfg.pushes * len(cfg.max_impulses_ns) * _BYTES_PER_TRIAL)


def _key(impulse: float) -> str:
    return f"{impulse:g}"


def trials(cfg: Config) -> dict:
    groups = {}
    for i, max_impulse in enumerate(cfg.max_impulses_ns):
        rng = np.random.default_rng([cfg.seed, i])
        impulses = impulses_in_disk(rng, cfg.pushes, max_impulse)
        phase_s = rng.uniform(0, 2 * cfg.step_duration_s, size=cfg.pushes)  # anywhere in the gait cycle
        groups[_key(max_impulse)] = (
            [Trial(0.0, 0.0, cfg.step_duration_s, float(t), (float(ix), float(iy))) for t, (ix, iy) in zip(phase_s, impulses)],
            RunSpec(2 * cfg.step_duration_s + cfg.recover_s, cfg.settle_s, cfg.pulse_s, keep_steps=False))
    return groups


def summarize(cfg: Config, results: dict, robot: RobotSpec) -> dict:
    rates = {}
    for key, runs in results.items():
        fell = [r["fell"] for r in runs if r is not None]
        rates[key] = {"success_rate": success_rate(fell), "trials": len(fell), "fell": int(sum(fell))}
    return {"per_impulse": rates}


def plot(data: dict, axes) -> None:
    for ax, (key, runs) in zip(axes, data["results"].items()):
        trials = data["trials"][key]
        pts = np.array([t["impulse_ns"] for t, r in zip(trials, runs) if r is not None]).reshape(-1, 2)
        fell = np.array([r["fell"] for r in runs if r is not None], bool)
        ax.scatter(*pts[~fell].T, s=6, color="tab:green", label=f"recovered ({int((~fell).sum())})")
        ax.scatter(*pts[fell].T, s=6, color="tab:red", label=f"fell ({int(fell.sum())})")
        ax.set(xlabel="I_x [N s]", ylabel="I_y [N s]", title=f"max impulse {key} N s")
        ax.set_aspect("equal")
        ax.legend(fontsize=7, loc="upper right")


def report_section(cfg: Config) -> Section:
    def rate(key):
        return Row(f"success at {key} N s", lambda s: s["per_impulse"][key]["success_rate"], ".2f",
                   paper=lambda p: p.get(key), better="higher", domain=RATE,
                   trials=lambda s: s["per_impulse"][key]["trials"])
    return Section("Push recovery (table 5, figure 5)", [rate(_key(i)) for i in cfg.max_impulses_ns],
                   caption="Every push at its impulse (x, y), green where the robot recovered, red where it fell: "
                           "the green disk around the origin is what it withstands, from every direction.")
