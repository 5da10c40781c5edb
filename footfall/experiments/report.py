"""`footfall report`: every experiment for the shipped policies in both simulators, as one README.

Writes OUT/<policy>_<sim>/EXPERIMENT.{json,png} and OUT/README.md with one table per experiment
(ours in PyBullet and MuJoCo beside the paper's figure, for LIPM and LS), the figures, and a
reading of where we agree with the paper. The LS policy is also run with its Raibert-type regulator
switched on, since the paper credits LS's velocity tracking to it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from footfall.experiments import cot, duration, push, steps, tiles, velocity
from footfall.experiments.eval import EXPERIMENTS, run_experiment

# (column label, policy, ls_regulator override, experiments)
ENTRIES = (
    ("LIPM", "lipm", None, tuple(EXPERIMENTS)),
    ("LS", "ls", None, tuple(EXPERIMENTS)),
    ("LS + regulator", "ls", True, ("velocity", "steps", "duration")),
)
SIMS = ("pybullet", "mujoco")

# --quick: the same experiments, smaller (a first look in a few minutes)
QUICK = {
    "velocity": {"steps": 30, "profile_seconds": 15.0},
    "steps": {},
    "duration": {"seconds": 8.0},
    "cot": {"steps": 40},
    "push": {"pushes": 40},
    "tiles": {},
}


def _dir_name(policy: str, regulator: bool | None, sim: str) -> str:
    return f"{policy}{'_regulator' if regulator else ''}_{sim}"


def run_report(out: str | Path, quick: bool = False, workers: int | None = None, log=print,
               policies: dict[str, str] | None = None) -> Path:
    """policies maps 'lipm'/'ls' to a policy reference (default: the shipped ones)."""
    out = Path(out)
    policies = policies or {"lipm": "lipm", "ls": "ls"}
    t0 = time.perf_counter()
    runs: dict[tuple[str, str, str], dict] = {}
    for label, key, regulator, experiments in ENTRIES:
        for sim in SIMS:
            for name in experiments:
                module = EXPERIMENTS[name]
                cfg = module.Config(**(QUICK[name] if quick else {}))
                data = run_experiment(name, policies[key], sim, cfg, out / _dir_name(key, regulator, sim), workers,
                                      ls_regulator=regulator)
                if data["interrupted"]:
                    raise KeyboardInterrupt
                runs[(label, sim, name)] = data
    (out / "README.md").write_text(render_markdown(runs, quick, time.perf_counter() - t0))
    log(f"wrote {out / 'README.md'} in {time.perf_counter() - t0:.0f} s")
    return out / "README.md"


# --- the README -------------------------------------------------------------------------------

def _f(x, spec=".4f") -> str:
    return "-" if x is None else format(x, spec)


def _cols(runs, name: str, labels=("LIPM", "LS")) -> list[tuple[str, str, str | None]]:
    """Columns (label, sim or 'paper', planner key)."""
    cols = []
    for label in labels:
        if any(k[0] == label and k[2] == name for k in runs):
            cols += [(label, sim, None) for sim in SIMS]
            if label in ("LIPM", "LS"):
                cols.append((label, "paper", label.lower()))
    return cols


def _table(runs, name: str, rows: list[tuple[str, callable, callable]], labels=("LIPM", "LS")) -> str:
    """rows: (metric name, ours(summary) -> str, paper(paper dict) -> str)."""
    cols = _cols(runs, name, labels)
    head = "| metric | " + " | ".join(f"{label} {'(paper)' if sim == 'paper' else sim}" for label, sim, _ in cols) + " |"
    lines = [head, "|---" * (len(cols) + 1) + "|"]
    module = EXPERIMENTS[name]
    for metric, ours, paper in rows:
        cells = []
        for label, sim, key in cols:
            if sim == "paper":
                cells.append(paper(module.PAPER.get(key, {})) if paper else "-")
            else:
                data = runs.get((label, sim, name))
                cells.append(ours(data["summary"]) if data and data["summary"] else "-")
        lines.append(f"| {metric} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _get(runs, label, sim, name, *path):
    data = runs.get((label, sim, name))
    value = data["summary"] if data else None
    for p in path:
        value = None if value is None else value.get(p)
    return value


def _better(a, b, lower=True) -> str | None:
    if a is None or b is None:
        return None
    return "LIPM" if (a < b) == lower else "LS"


def _reading(runs) -> list[str]:
    """Sentences comparing our ranking of the planners with the paper's, per experiment (PyBullet)."""
    sim, out = "pybullet", []
    checks = [
        ("velocity tracking (MAE at 0.5 m/s)", _get(runs, "LIPM", sim, "velocity", "mae_mps"),
         _get(runs, "LS", sim, "velocity", "mae_mps"), True, "LS"),
        ("footstep tracking (MAE at 0.6 m/s)", _get(runs, "LIPM", sim, "steps", "mae_m"),
         _get(runs, "LS", sim, "steps", "mae_m"), True, "LS"),
        ("electrical cost of transport", _get(runs, "LIPM", sim, "cot", "electrical_j_per_kg_m"),
         _get(runs, "LS", sim, "cot", "electrical_j_per_kg_m"), True, "LS"),
    ]
    for key in push.Config().max_impulses_ns:
        k = f"{key:g}"
        checks.append((f"push recovery at {k} N s", _get(runs, "LIPM", sim, "push", "per_impulse", k, "success_rate"),
                       _get(runs, "LS", sim, "push", "per_impulse", k, "success_rate"), False, "LS"))
    for what, lipm, ls, lower, paper_winner in checks:
        ours = _better(lipm, ls, lower)
        if ours is None:
            continue
        verdict = "agrees with" if ours == paper_winner else "differs from"
        out.append(f"- **{what}**: {ours} is better here ({_f(lipm, '.3f')} LIPM vs {_f(ls, '.3f')} LS in PyBullet); "
                   f"this {verdict} the paper, where {paper_winner} is better.")
    for label in ("LIPM", "LS"):
        falls = [_get(runs, label, s, "duration", "falls") for s in SIMS]
        if None not in falls:
            out.append(f"- **step duration, {label}**: {falls[0]} falls in PyBullet and {falls[1]} in MuJoCo over "
                       f"T_d = 0.20-0.40 s (the paper: none).")
    reg, plain = _get(runs, "LS + regulator", sim, "velocity", "mae_mps"), _get(runs, "LS", sim, "velocity", "mae_mps")
    if reg is not None and plain is not None:
        effect = "improves" if reg < plain else "worsens"
        out.append(f"- **the Raibert-type regulator**: switching it on at test time {effect} LS's velocity MAE "
                   f"({_f(plain)} without, {_f(reg)} with, PyBullet). The paper credits LS's tracking to it.")
    return out


def render_markdown(runs: dict, quick: bool, seconds: float) -> str:
    any_run = next(iter(runs.values()))
    push_keys = [f"{i:g}" for i in push.Config().max_impulses_ns]
    parts = [
        "# footfall evaluation report" + (" (quick)" if quick else ""),
        "",
        f"Generated by `footfall report{' --quick' if quick else ''}` at commit {any_run['git_commit']} "
        f"in {seconds / 60:.1f} min. Columns: our policies in PyBullet (sim-to-sim, as the paper) and in "
        "MuJoCo (the training simulator), beside the paper's figure. Raw data, protocols and seeds: the "
        "JSON files next to each figure; rerunning the command gives the same numbers.",
        "",
        "## Reading",
        "",
        *_reading(runs),
        "",
        "## Velocity tracking (table 2, figure 4)",
        f"Protocol: {_protocol(velocity.Config(**(QUICK['velocity'] if quick else {})))}.",
        "",
        _table(runs, "velocity", [
            ("MAE [m/s]", lambda s: _f(s["mae_mps"]), lambda p: _f(p.get("mae_mps"))),
            ("std [m/s]", lambda s: _f(s["std_mps"]), lambda p: _f(p.get("std_mps"))),
            ("mean v_x [m/s]", lambda s: _f(s["mean_mps"], ".3f"), None),
            ("fell", lambda s: "yes" if s["fell"] else "no", None),
        ], labels=("LIPM", "LS", "LS + regulator")),
        "",
        _images(runs, "velocity"),
        "",
        "## Footstep tracking (table 3)",
        f"Protocol: {_protocol(steps.Config())}.",
        "",
        _table(runs, "steps", [
            ("footstep MAE [m]", lambda s: _f(s["mae_m"]), lambda p: _f(p.get("mae_m"), ".3f")),
            ("largest error [m]", lambda s: _f(s["max_m"]), None),
        ], labels=("LIPM", "LS", "LS + regulator")),
        "",
        _images(runs, "steps"),
        "",
        "## Step duration",
        f"Protocol: {_protocol(duration.Config(**(QUICK['duration'] if quick else {})))}.",
        "",
        _table(runs, "duration", [
            ("falls", lambda s: str(s["falls"]), lambda p: str(p.get("falls", "-"))),
            ("worst velocity MAE [m/s]", lambda s: _f(s["worst_mae_mps"]), None),
        ] + [(f"MAE at T_d = {t:.2f} s", (lambda t: lambda s: _f(_row(s, t)))(t), None)
             for t in duration.Config().step_durations_s], labels=("LIPM", "LS", "LS + regulator")),
        "",
        _images(runs, "duration"),
        "",
        "## Cost of transport (table 4)",
        f"Protocol: {_protocol(cot.Config(**(QUICK['cot'] if quick else {})))}. The winding resistance is "
        "assumed (BEAR's is not published); the mechanical figure does not depend on it.",
        "",
        _table(runs, "cot", [
            ("electrical [J/(kg m)]", lambda s: _f(s["electrical_j_per_kg_m"], ".3f"),
             lambda p: _f(p.get("electrical_j_per_kg_m"), ".2f")),
            ("mechanical [J/(kg m)]", lambda s: _f(s["mechanical_j_per_kg_m"], ".3f"),
             lambda p: _f(p.get("mechanical_j_per_kg_m"), ".2f")),
            ("mean speed [m/s]", lambda s: _f(s["mean_speed_mps"], ".3f"), None),
        ]),
        "",
        "## Push recovery (table 5, figure 5)",
        f"Protocol: {_protocol(push.Config(**(QUICK['push'] if quick else {})))}.",
        "",
        _table(runs, "push", [
            (f"success at {k} N s", (lambda k: lambda s: _f(s["per_impulse"][k]["success_rate"], ".2f"))(k),
             (lambda k: lambda p: _f(p.get(k), ".2f"))(k)) for k in push_keys
        ]),
        "",
        _images(runs, "push"),
        "",
        "## Motion tiles (figure 3)",
        f"Protocol: {_protocol(tiles.Config())}. Right targets red, left blue.",
        "",
        *[f"{label} in {sim}:\n\n![tiles]({_dir_name(key, reg, sim)}/tiles.png)\n"
          for label, key, reg, exps in ENTRIES if "tiles" in exps for sim in SIMS],
    ]
    return "\n".join(parts) + "\n"


def _row(summary, t_d):
    for r in summary["per_duration"]:
        if abs(r["step_duration_s"] - t_d) < 1e-9:
            return r["mae_mps"]
    return None


def _protocol(cfg) -> str:
    return ", ".join(f"{k} = {v}" for k, v in dataclasses.asdict(cfg).items())


def _images(runs, name: str) -> str:
    cells = [f"![{label} {sim}]({_dir_name(key, reg, sim)}/{name}.png)"
             for label, key, reg, exps in ENTRIES if name in exps and reg is None for sim in ("pybullet",)
             if (label, sim, name) in runs]
    return " ".join(cells)


def _main(args: argparse.Namespace) -> int:
    policies = {"lipm": args.lipm, "ls": args.ls}
    try:
        path = run_report(args.out, args.quick, args.workers, policies=policies)
    except KeyboardInterrupt:
        print("interrupted: experiments finished so far are in their JSON files")
        return 130
    print(json.dumps({"report": str(path)}))
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("report", help="run every experiment for both policies in both simulators; write a README",
                       description="Runs velocity, steps, duration, cot, push and tiles for the LIPM and LS policies "
                                   "in PyBullet and MuJoCo (and LS with its regulator on), and writes OUT/README.md.")
    p.add_argument("--out", default="report", help="output directory (default: report)")
    p.add_argument("--quick", action="store_true", help="smaller protocols: a first look in a few minutes")
    p.add_argument("--workers", type=int, default=None, help="worker processes for PyBullet (default: all cores)")
    p.add_argument("--ls", default="ls", help="LS policy (default: the shipped one)")
    p.add_argument("--lipm", default="lipm", help="LIPM policy (default: the shipped one)")
    p.set_defaults(func=_main)
