"""`turn`: yaw-rate tracking and falls against the commanded yaw rate (beyond the paper).

For each yaw rate omega of `omegas_radps` and each forward speed of `speeds_mps`, a robot walks
`settle_s` and then `seconds` under (v_x, 0) and omega, each footstep's heading advancing omega T_d
(planners/ls.py). Measured after settling, from the base's yaw unwrapped: the mean yaw rate (the
yaw turned over the time), its absolute error to omega, and falls (a robot that fell has no
measurement). The summary gives each speed's mean error over the yaw rates measured, and that as a
fraction of the commanded range (the largest omega less the smallest). The simulators are
deterministic, so each (speed, omega) is one trial.

The experiment probes beyond the trained range on purpose: a policy trained without turning (every
shipped one but `ls_plans`, `--controller.ranges.yaw-rate-radps 0 0`) runs at every yaw rate, each
marked trained or not, and the JSON records the policy's ranges (`trained_ranges`), so that a
policy trained to turn can be set beside it (the report: `ls` beside `ls_plans`).
`--beyond-trained-range false` refuses the untrained yaw rates instead, as every other command is
refused. LIPM plans no turns: a LIPM policy is refused.

Defaults for BRUCE: -1.5 to 1.5 rad/s in 7 steps, the range `ls_plans` was trained on (at T_d =
0.25 s, 1.5 rad/s turns a footstep by 0.375 rad, well inside the hip yaw's +-1.57 rad), at 0 and
0.2 m/s; 1 s of settling and 5 s measured,
both whole strides, so the window ends where it began in the gait cycle. Rates and speeds scale
with the robot (robot/scaling.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from footfall.evaluation.trials import RunSpec, Trial
from footfall.experiments.section import COUNT, POSITIVE, Row, Section
from footfall.robot.scaling import RATE, SPEED, TIME, scaled
from footfall.robot.spec import RobotSpec
from footfall.validation import NON_NEGATIVE, at_least, within

NAME = "turn"
QUICK = {"omegas_radps": (-0.5, 0.0, 0.5), "speeds_mps": (0.2,), "seconds": 3.0}
PAPER: dict = {}
PANELS = 2
BEYOND_TRAINED_RANGE = True  # run.py records the policy's trained ranges and hands them to summarize


@dataclass
class Config:
    omegas_radps: tuple[float, ...] | None = scaled((-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5), RATE)
    speeds_mps: tuple[float, ...] | None = scaled((0.0, 0.2), SPEED)
    step_duration_s: float | None = scaled(0.25, TIME)
    seconds: float = 5.0
    settle_s: float = 1.0
    beyond_trained_range: bool = True

    DOMAINS: ClassVar = {"omegas_radps": (within(-4.0, 4.0),), "speeds_mps": (within(-2.0, 2.0),),
                         "step_duration_s": (at_least(1e-3),), "seconds": (at_least(0.1),),
                         "settle_s": (NON_NEGATIVE,)}
    HELP: ClassVar = {
        "omegas_radps": "commanded yaw rates, rad/s, > 0 to the left, each in [-4, 4]",
        "speeds_mps": "forward speeds v_x each yaw rate is walked at, m/s",
        "step_duration_s": "T_d, s",
        "seconds": "measured after settling, s, at least 0.1",
        "settle_s": "walked under the commands before the measurement, s",
        "beyond_trained_range": "run yaw rates outside the policy's trained range, marked in the summary, "
                                "instead of refusing them",
    }


def validate(cfg: Config, robot: RobotSpec) -> None:
    for flag, values in (("--omegas-radps", cfg.omegas_radps), ("--speeds-mps", cfg.speeds_mps)):
        if not values:
            raise ValueError(f"{flag} needs at least one value")
        if len({round(v, 9) for v in values}) != len(values):
            raise ValueError(f"{flag}: each value once")


def _key(omega: float) -> str:
    return f"{omega:g}"


def trials(cfg: Config) -> dict:
    return {_key(omega): ([Trial(v, 0.0, cfg.step_duration_s) for v in cfg.speeds_mps],
                          RunSpec(cfg.seconds, cfg.settle_s, keep_steps=False, yaw_rate_radps=omega,
                                  untrained_yaw_rate=cfg.beyond_trained_range, keep_yaw=True))
            for omega in cfg.omegas_radps}


def mean_yaw_rate(yaw_rad, dt_s: float) -> float | None:
    """The mean yaw rate, rad/s, of a trace of yaws wrapped to (-pi, pi] a period dt_s apart: the yaw
    turned, unwrapped, over the time; None for fewer than two samples. Unwrapping holds while the
    yaw turns less than pi a period."""
    yaw = np.unwrap(np.asarray(yaw_rad, dtype=float))
    if len(yaw) < 2:
        return None
    return float((yaw[-1] - yaw[0]) / ((len(yaw) - 1) * dt_s))


def _trained(omega: float, trained: dict | None) -> bool | None:
    if trained is None:
        return None
    lo, hi = trained["yaw_rate_radps"] or (0.0, 0.0)
    return bool(lo - 1e-9 <= omega <= hi + 1e-9)


def summarize(cfg: Config, results: dict, robot: RobotSpec, trained: dict | None = None) -> dict:
    """trained: the policy's command ranges (run.py gives them), each yaw rate marked in or out of them."""
    rows = []
    for omega in cfg.omegas_radps:
        for v, run in zip(cfg.speeds_mps, results[_key(omega)]):
            if run is None:
                continue
            measured = None if run["fell"] else mean_yaw_rate(run["base_yaw_rad"], run["dt_s"])
            rows.append({"speed_mps": v, "omega_radps": omega, "trained": _trained(omega, trained),
                         "measured_radps": None if measured is None else round(measured, 5),
                         "error_radps": None if measured is None else round(abs(measured - omega), 5),
                         "fell": run["fell"], "fall_time_s": run["fall_time_s"]})
    span = max(cfg.omegas_radps) - min(cfg.omegas_radps)

    def errors(of):
        e = [r["error_radps"] for r in of if r["error_radps"] is not None]
        mean = float(np.mean(e)) if e else None
        return {"mean_error_radps": mean, "error_fraction_of_range": mean / span if mean is not None and span > 0
                else None, "measured": len(e), "falls": sum(r["fell"] for r in of), "trials": len(of)}
    per_speed = [{"speed_mps": v, **errors([r for r in rows if r["speed_mps"] == v])} for v in cfg.speeds_mps]
    return {"per_omega": rows, "per_speed": per_speed, **errors(rows), "range_radps": span,
            "trained_yaw_rate_radps": None if trained is None else trained["yaw_rate_radps"]}


def plot(data: dict, axes) -> None:
    ax, ax2 = axes
    s, cfg = data["summary"], data["protocol"]
    omegas = np.array(cfg["omegas_radps"])
    lo, hi = omegas.min(), omegas.max()
    ax.plot([lo, hi], [lo, hi], color="0.6", lw=1, label="commanded")
    trained = s.get("trained_yaw_rate_radps")
    if trained is not None and trained[1] > trained[0]:
        ax.axvspan(*trained, color="tab:green", alpha=0.1, label="trained range")
    for k, v in enumerate(cfg["speeds_mps"]):
        rows = [r for r in s["per_omega"] if r["speed_mps"] == v]
        ok = [r for r in rows if r["measured_radps"] is not None]
        ax.plot([r["omega_radps"] for r in ok], [r["measured_radps"] for r in ok], "o-", color=f"C{k}",
                label=f"measured, {v:g} m/s")
        fell = [r["omega_radps"] for r in rows if r["fell"]]
        ax.scatter(fell, fell, marker="x", s=70, color="tab:red", zorder=3,
                   label="fell (at its command)" if fell and k == 0 else None)
    title = f"{s['falls']} of {s['trials']} fell"
    if s["mean_error_radps"] is not None:
        title += f"; the other {s['measured']}: mean |error| {s['mean_error_radps']:.3f} rad/s"
    if s["error_fraction_of_range"] is not None:
        title += f",\n{100 * s['error_fraction_of_range']:.1f} % of the commanded range"
    ax.set(xlabel="commanded yaw rate [rad/s]", ylabel="measured mean yaw rate [rad/s]", title=title)
    ax.legend(fontsize=7)
    # the base's yaw over time at the fastest speed, each yaw rate's against omega t
    fastest = int(np.argmax(cfg["speeds_mps"]))
    for k, omega in enumerate(omegas):
        run = data["results"][_key(float(omega))][fastest]
        if run is None:
            continue
        yaw = np.unwrap(run["base_yaw_rad"])
        t = np.arange(len(yaw)) * run["dt_s"]
        if run["fell"]:  # a fallen robot is no longer simulated: its trace ends there
            yaw, t = yaw[t <= run["fall_time_s"]], t[t <= run["fall_time_s"]]
        color = f"C{k % 10}"
        ax2.plot(t, yaw - yaw[0], color=color, lw=1.2, label=f"{omega:g} rad/s" + (", fell" if run["fell"] else ""))
        ax2.plot(t, omega * t, color=color, lw=0.8, ls="--")
    ax2.set(xlabel="time after settling [s]", ylabel="base yaw turned [rad]",
            title=f"{cfg['speeds_mps'][fastest]:g} m/s: measured (solid), commanded (dashed)")
    ax2.legend(fontsize=6, ncol=2)


def report_section(cfg: Config) -> Section:
    def speed_rows(v):
        def of(s):
            return next((r for r in s["per_speed"] if abs(r["speed_mps"] - v) < 1e-9), {})
        return [Row(f"mean yaw-rate error at {v:g} m/s [rad/s]", lambda s: of(s).get("mean_error_radps"), ".3f",
                    better="lower", domain=POSITIVE),
                Row(f"as a fraction of the range, {v:g} m/s", lambda s: of(s).get("error_fraction_of_range"), ".3f",
                    better="lower", domain=POSITIVE),
                Row(f"falls at {v:g} m/s", lambda s: of(s).get("falls"), "d", better="lower", domain=COUNT,
                    trials=lambda s: len(cfg.omegas_radps))]
    return Section("Turning at a commanded yaw rate", [row for v in cfg.speeds_mps for row in speed_rows(v)],
                   note="The mean yaw rate after settling, from the base's yaw, against the command; the yaw rates "
                        "may lie beyond the policy's trained range (shaded in its figure where it has one; `ls_plans` "
                        "is the shipped policy trained to turn).",
                   caption="Left: measured against commanded yaw rate per speed, falls marked; right: the yaw turned "
                           "over time at the fastest speed against omega t.")
