"""`footfall report`: every experiment for the shipped policies in both simulators, as one README.

Writes OUT/<policy>_<sim>/EXPERIMENT.{json,png} and OUT/README.md with one table per experiment
(velocity, steps, duration, cot, push, tiles, rough, gaps: ours in PyBullet and MuJoCo beside the
paper's figure, for LIPM and LS), the figures, and a reading of where we agree with the paper. The
LS policy is also run with its Raibert-type regulator switched on, since the paper credits LS's
velocity tracking to it, and the LS policies trained with the regulator and on rough ground.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

from footfall.controller.policy import load_policy
from footfall.errors import PolicyError, UsageError
from footfall.experiments import EXPERIMENTS, push
from footfall.experiments.run import run_experiment
from footfall.experiments.section import Row, Section, fmt, lookup, protocol_line
from footfall.policies import resolve
from footfall.validation import check_output_dir


# (column label, policy, LS regulator switched on at test time, experiments)
ENTRIES = (
    ("LIPM", "lipm", False, tuple(EXPERIMENTS)),
    ("LS", "ls", False, tuple(EXPERIMENTS)),
    ("LS + regulator", "ls", True, ("velocity", "steps", "duration")),
    ("LS trained with regulator", "ls_regulator", False, ("velocity", "steps", "duration")),
    ("LS trained on rough ground", "ls_rough", False, ("velocity", "rough")),
    ("LS trained on gap courses", "ls_gaps", False, ("velocity", "gaps")),
    ("LS trained with pushes on rough ground", "ls_robust", False, ("velocity", "steps", "push", "rough")),
)
SIMS = ("pybullet", "mujoco")



def _dir_name(policy: str, regulator: bool, sim: str) -> str:
    return f"{policy}{'_test_regulator' if regulator else ''}_{sim}"


STUDY_FILES = ("README.md", "study.json", "study.png")


def _read_study(study: str | Path) -> dict:
    path = Path(study) / "study.json"
    if not path.is_file():
        raise UsageError(f"--study {study}: no study.json there; `footfall study --out {study}` writes it "
                         "once every seed is trained and evaluated")
    return json.loads(path.read_text())


def run_report(out: str | Path, quick: bool = False, workers: int | None = None, log=print,
               policies: dict[str, str] | None = None, resume: bool = False,
               study: str | Path | None = None) -> Path:
    """policies maps an entry's key ('lipm', 'ls', 'ls_rough', ...) to a policy reference (default:
    the shipped ones). resume keeps the finished experiments already in out (same protocol, policy
    file and planner), so a report cut short goes on where it stopped. study: a finished `footfall
    study` directory, whose tables (means over seeds with intervals) and readings join the report
    in out/study."""
    out = check_output_dir(out, "--out")
    study_data = _read_study(study) if study is not None else None
    policies = {key: key for _, key, _, _ in ENTRIES} | (policies or {})
    for key, ref in policies.items():  # every policy loads before the first experiment runs
        try:
            load_policy(resolve(ref))
        except PolicyError as err:
            raise PolicyError(f"--{key.replace('_', '-')} {ref}: {err}") from None
    t0 = time.perf_counter()
    runs: dict[tuple[str, str, str], dict] = {}
    for label, key, regulator, experiments in ENTRIES:
        for sim in SIMS:
            for name in experiments:
                module = EXPERIMENTS[name]
                cfg = module.Config(**(module.QUICK if quick else {}))
                data = run_experiment(name, policies[key], sim, cfg, out / _dir_name(key, regulator, sim), workers,
                                      planner_overrides={"ls": {"regulator": True}} if regulator else None,
                                      reuse=resume)
                if data["interrupted"]:
                    raise KeyboardInterrupt
                runs[(label, sim, name)] = data
    plot_rough_comparison(runs, out / "rough_comparison.png")
    if study_data is not None:
        (out / "study").mkdir(exist_ok=True)
        for name in STUDY_FILES:
            if (Path(study) / name).is_file():
                shutil.copyfile(Path(study) / name, out / "study" / name)
    experiment_s = sum(d.get("wall_clock_s", 0.0) for d in runs.values())  # resumed ones included
    (out / "README.md").write_text(render_markdown(runs, quick, experiment_s, out, study_data))
    log(f"wrote {out / 'README.md'} in {time.perf_counter() - t0:.0f} s")
    return out / "README.md"


# --- the README -------------------------------------------------------------------------------

def _cols(runs, name: str) -> list[tuple[str, str, str | None]]:
    """Columns (label, sim or 'paper', planner key): every entry that ran the experiment, in both
    simulators, and the paper's figure beside LIPM and LS."""
    cols = []
    for label, _, _, _ in ENTRIES:
        if any(k[0] == label and k[2] == name for k in runs):
            cols += [(label, sim, None) for sim in SIMS]
            if label in ("LIPM", "LS"):
                cols.append((label, "paper", label.lower()))
    return cols


def _table(runs, name: str, rows: list[Row]) -> str:
    cols = _cols(runs, name)
    head = "| metric | " + " | ".join(f"{label} {'(paper)' if sim == 'paper' else sim}" for label, sim, _ in cols) + " |"
    lines = [head, "|---" * (len(cols) + 1) + "|"]
    module = EXPERIMENTS[name]
    for row in rows:
        cells = []
        for label, sim, key in cols:
            if sim == "paper":
                cells.append(row.paper_cell(module.PAPER.get(key, {})))
            else:
                data = runs.get((label, sim, name))
                cells.append(row.cell([data["summary"]]) if data and data["summary"] else "-")
        lines.append(f"| {row.metric} | " + " | ".join(cells) + " |")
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
        out.append(f"- **{what}**: {ours} is better here ({fmt(lipm, '.3f')} LIPM vs {fmt(ls, '.3f')} LS in PyBullet); "
                   f"this {verdict} the paper, where {paper_winner} is better.")
    lipm, ls = (_get(runs, label, sim, "rough", "mean_success_rate") for label in ("LIPM", "LS"))
    if lipm is not None and ls is not None:
        ratio = f"{ls / lipm:.2f}x" if lipm > 0 else "infinitely many times"
        out.append(f"- **rough terrain, blind**: mean success {lipm:.2f} LIPM vs {ls:.2f} LS in PyBullet, LS {ratio} "
                   f"LIPM's (the paper: about 1.6x).")
    rough_ls = _get(runs, "LS trained on rough ground", sim, "rough", "mean_success_rate")
    if rough_ls is not None and ls is not None:
        out.append(f"- **training on rough ground** (beyond the paper) moves LS's mean success from {ls:.2f} to "
                   f"{rough_ls:.2f} (PyBullet).")
    out += _robust_reading(runs, sim)
    for label in ("LIPM", "LS", "LS trained on gap courses"):
        rows = _get(runs, label, sim, "gaps", "per_width")
        if rows:
            out.append(f"- **gaps, {label}**: with the height map it crosses {_widest(rows, 0.5)} at least half "
                       f"the time and {_widest(rows, 0.8)} at least 8 times in 10; 30 cm "
                       f"{fmt(rows[-1].get('success_map'), '.1f')} (PyBullet; the paper: LS up to 30 cm).")
    for label in ("LIPM", "LS"):
        falls = [_get(runs, label, s, "duration", "falls") for s in SIMS]
        if None not in falls:
            out.append(f"- **step duration, {label}**: {falls[0]} falls in PyBullet and {falls[1]} in MuJoCo over "
                       f"T_d = 0.20-0.40 s (the paper: none).")
    plain = _get(runs, "LS", sim, "velocity", "mae_mps")
    for label, how in (("LS + regulator", "switching it on at test time"),
                       ("LS trained with regulator", "fine-tuning with it on")):
        reg = _get(runs, label, sim, "velocity", "mae_mps")
        if reg is not None and plain is not None:
            effect = "improves" if reg < plain else "worsens"
            out.append(f"- **the Raibert-type regulator**: {how} {effect} LS's velocity MAE ({fmt(plain)} without, "
                       f"{fmt(reg)} with, PyBullet). The paper credits LS's tracking to it.")
    return out


def _widest(per_width: list[dict], rate: float) -> str:
    """The widest gap crossed with the height map at least `rate` of the time, and every narrower one too."""
    widest = None
    for r in per_width:
        if (r.get("success_map") or 0) < rate:
            break
        widest = r["width_m"]
    return "no width" if widest is None else f"up to {100 * widest:g} cm"


def _robust_reading(runs, sim: str) -> list[str]:
    """The push and rough-ground training against the paper's LS (issue 13's goals), beside flat-ground LS."""
    robust = "LS trained with pushes on rough ground"
    parts = []
    for k in (f"{i:g}" for i in push.Config().max_impulses_ns):
        a, b = (_get(runs, label, sim, "push", "per_impulse", k, "success_rate") for label in ("LS", robust))
        if b is not None:
            parts.append(f"push recovery at {k} N s {fmt(a, '.2f')} -> {fmt(b, '.2f')} (the paper's LS "
                         f"{push.PAPER['ls'][k]:.2f})")
    level = 0.02
    a, b = (lookup(_get(runs, label, sim, "rough", "per_level") or [], "amplitude_m", level, "success_rate")
            for label in ("LS", robust))
    if b is not None:
        parts.append(f"blind +-{100 * level:g} cm success {fmt(a, '.2f')} -> {fmt(b, '.2f')}")
    for what, name, key, spec in (("velocity MAE", "velocity", "mae_mps", ".4f"), ("footstep MAE", "steps", "mae_m", ".4f")):
        a, b = (_get(runs, label, sim, name, key) for label in ("LS", robust))
        if b is not None:
            parts.append(f"{what} {fmt(a, spec)} -> {fmt(b, spec)}")
    if not parts:
        return []
    return ["- **training with pushes on rough ground** (beyond the paper) moves LS's " + "; ".join(parts) + " (PyBullet)."]


def _training_notes(runs) -> list[str]:
    """How the two policies of the paper were trained, from their metadata."""
    lines = ["- the LS policy is trained with its Raibert-type regulator off (in our reading it makes tracking",
             "  worse); `LS + regulator` is that policy with the regulator switched on at test time;"]
    meta = {label: next((d["policy_meta"] for (lab, _, _), d in runs.items() if lab == label), None)
            for label in ("LIPM", "LS")}
    if all(m and "from_scratch" in m for m in meta.values()):
        how = "; ".join(f"{label} {'from scratch' if m['from_scratch'] else 'fine-tuned'}, "
                        f"{m['lineage_samples'] / 1e6:.1f} M samples" for label, m in meta.items())
        lines.append(f"- training: {how}; one seed each, so a difference smaller than seed-to-seed spread is "
                     "no direction;")
        m = meta["LS"]
        if m.get("push_velocity_mps") is not None:
            lines.append(f"- pushes: BRUCE weighs 4.6 kg, so 7 N s is a 1.5 m/s change of the whole robot's velocity; "
                         f"training adds U[-{m['push_velocity_mps']:g}, {m['push_velocity_mps']:g}] m/s to the base "
                         f"every {m['push_interval_s']:g} s;")
    return lines


def _study_section(study: dict | None) -> list[str]:
    if study is None:
        return ["The figures below are one seed per policy and rank nothing on their own; `footfall study` "
                "trains each configuration with several seeds and `footfall report --study DIR` puts its "
                "intervals here.", ""]
    configs = study["configurations"]
    seeds = len(next(iter(configs.values()))["seeds"])
    return ["## Seeds and intervals (`footfall study`)", "",
            f"{', '.join(configs)}: {seeds} seeds each, {study['iterations']} iterations from scratch, "
            f"evaluated in {study['sim']}, at commit {study['git_commit']}. Every metric as the mean over seeds with "
            "its 95 % interval: [study/README.md](study/README.md); every seed's numbers: study/study.json. "
            "A direction is read only where the intervals separate:", "",
            *study.get("readings", []), "",
            "The rest of this report is one seed per policy (the shipped ones) and ranks nothing on its own.", ""]


def render_markdown(runs: dict, quick: bool, seconds: float, out_dir: str | Path = ".",
                    study: dict | None = None) -> str:
    any_run = next(iter(runs.values()))
    parts = [
        "# footfall evaluation report" + (" (quick)" if quick else ""),
        "",
        f"Generated by `footfall report{' --quick' if quick else ''}` at commit {any_run['git_commit']} "
        f"in {seconds / 60:.1f} min of experiments. Columns: our policies in PyBullet (sim-to-sim, as the paper) and in "
        "MuJoCo (the training simulator), beside the paper's figure. Raw data, protocols and seeds: the "
        "JSON files next to each figure; rerunning the command with as many worker processes gives the same "
        "numbers.",
        "",
        *_study_section(study),
        "## Reading of the shipped policies",
        "",
        *_reading(runs),
        "",
        "Read these with what differs from the paper's setup (see the project README):",
        "",
        *_training_notes(runs),
        "- cost of transport: `J/(kg m)` is energy / (mass x distance); the paper's 0.2-0.4, from",
        "  Torricelli et al., match our dimensionless energy / (m g d) better, and the electrical figure",
        "  rests on an assumed winding resistance;",
        "- gaps: a foot is 8.5 cm long (the toe 5 cm ahead of the ankle, the heel 3.5 cm behind), so a",
        "  step of l ankle to ankle clears l - 0.085 m; the gap-aware footsteps place the toe at the edge",
        "  and cross with up to 0.385 m, BRUCE's straight-leg stride, which clears 0.30 m (README, \"What",
        "  one step can span\");",
        "",
    ]
    for name, module in EXPERIMENTS.items():
        cfg = module.Config(**(module.QUICK if quick else {}))
        parts += _section(runs, name, module.report_section(cfg), cfg)
    return "\n".join(parts) + "\n"


def _section(runs, name: str, section: Section, cfg) -> list[str]:
    lines = [f"## {section.title}", f"Protocol: {protocol_line(cfg)}." + (f" {section.note}" if section.note else ""), ""]
    if section.rows:
        lines += [_table(runs, name, section.rows), ""]
    if section.figures == "pair":
        lines += [_images(runs, name), ""]
    elif section.figures == "every":
        lines += [f"{label} in {sim}:\n\n![{name}]({_dir_name(key, reg, sim)}/{name}.png)\n"
                  for label, key, reg, exps in ENTRIES if name in exps for sim in SIMS]
    if section.extra:
        lines += [section.extra, ""]
    return lines


def plot_rough_comparison(runs: dict, path: Path) -> Path | None:
    """Figure 7: success per roughness level, LIPM beside LS, in both simulators."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    colors = {"LIPM": "tab:orange", "LS": "tab:blue", "LS trained on rough ground": "tab:green",
              "LS trained with pushes on rough ground": "tab:purple"}
    series = [(label, sim) for label in colors for sim in SIMS if (label, sim, "rough") in runs]
    if not series:
        return None
    levels = [r["amplitude_m"] for r in runs[(series[0][0], series[0][1], "rough")]["summary"]["per_level"]]
    fig, ax = plt.subplots(figsize=(7, 3.8), constrained_layout=True)
    width = 0.8 / len(series)
    for k, (label, sim) in enumerate(series):
        rates = [r["success_rate"] for r in runs[(label, sim, "rough")]["summary"]["per_level"]]
        ax.bar(np.arange(len(levels)) + (k - (len(series) - 1) / 2) * width, rates, width,
               color=colors[label], hatch="" if sim == "pybullet" else "//",
               edgecolor="white", label=f"{label} ({sim})")
    ax.set_xticks(range(len(levels)), [f"+-{100 * a:g}" for a in levels])
    ax.set(xlabel="roughness amplitude [cm]", ylabel="success rate", ylim=(0, 1.05), title="blind walking on rough ground")
    ax.legend(fontsize=8, ncol=2)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _images(runs, name: str) -> str:
    cells = [f"![{label} {sim}]({_dir_name(key, reg, sim)}/{name}.png)"
             for label, key, reg, exps in ENTRIES if label in ("LIPM", "LS") and name in exps
             for sim in ("pybullet",) if (label, sim, name) in runs]
    return " ".join(cells)
