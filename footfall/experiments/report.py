"""`footfall report`: every experiment for the shipped policies in both simulators, as one README.

Writes OUT/<policy>_<sim>/EXPERIMENT.{json,png} and OUT/README.md with two tables per experiment
(velocity, steps, duration, cot, push, tiles, rough, gaps: the policies in PyBullet, then in MuJoCo,
beside the paper's figures for LIPM and LS), the figures with captions, and our numbers beside the
paper's. The LS policy is also run with its Raibert-type regulator switched on, since the paper
credits LS's velocity tracking to it, and the LS policies trained with the regulator, on rough
ground, on gap courses and with pushes. `render_report` writes the README again from the JSON
files alone. A folder holding a committed report is only written with force: its JSON files are
the data the committed README is drawn from.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import time
from pathlib import Path

from footfall.controller.policy import load_policy
from footfall.errors import PolicyError, UsageError
from footfall.experiments import EXPERIMENTS, protocol_for, push, study as study_tables
from footfall.experiments.run import run_experiment
from footfall.experiments.section import Row, Section, fmt, lookup, protocol_line
from footfall.policies import resolve
from footfall.io import save_figure_atomic, write_text_atomic
from footfall.robot.spec import load_robot
from footfall.validation import check_output_dir

# (label, policy, LS regulator switched on at test time, experiments)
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
SIM_NAMES = {"pybullet": "PyBullet", "mujoco": "MuJoCo"}


def _dir_name(policy: str, regulator: bool, sim: str) -> str:
    return f"{policy}{'_test_regulator' if regulator else ''}_{sim}"


def _column(policy: str, regulator: bool) -> str:
    """An entry's short name, its column in the tables."""
    return f"{policy}{' + regulator' if regulator else ''}"


def committed_report(out: Path) -> bool:
    """Whether out holds a report that git tracks: its README.md is committed."""
    readme = out / "README.md"
    if not readme.is_file():
        return False
    try:
        done = subprocess.run(["git", "ls-files", "--error-unmatch", readme.name], cwd=out, capture_output=True,
                              timeout=10)
    except (OSError, subprocess.SubprocessError):  # no git: nothing is committed
        return False
    return done.returncode == 0


def _writable_out(out: str | Path, force: bool) -> Path:
    out = check_output_dir(out, "--out")
    if committed_report(out) and not force:
        raise UsageError(f"--out {out}: holds a committed report (its README.md is tracked by git); --force "
                         "overwrites it, or choose another --out")
    return out


def _read_study(study: str | Path) -> dict:
    path = Path(study) / "study.json"
    if not path.is_file():
        raise UsageError(f"--study {study}: no study.json there; `footfall study --out {study}` writes it "
                         "once every seed is trained and evaluated")
    return json.loads(path.read_text())


def _attach_study(study: str | Path, out: Path) -> None:
    """OUT/study: the study's study.json, with its README.md and study.png drawn from it here."""
    target = out / "study"
    target.mkdir(exist_ok=True)
    if (Path(study) / "study.json").resolve() != (target / "study.json").resolve():
        shutil.copyfile(Path(study) / "study.json", target / "study.json")
    study_tables.write_tables(target)


def run_report(out: str | Path, quick: bool = False, workers: int | None = None, log=print,
               policies: dict[str, str] | None = None, resume: bool = False,
               study: str | Path | None = None, force: bool = False) -> Path:
    """policies maps an entry's key ('lipm', 'ls', 'ls_rough', ...) to a policy reference (default:
    the shipped ones). resume keeps the finished experiments already in out (same protocol, policy
    file and planner), so a report cut short goes on where it stopped. study: a finished `footfall
    study` directory, whose tables (estimates over seeds with intervals) and answers join the report
    in out/study. force: write into out even if it holds a committed report."""
    out = _writable_out(out, force)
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
    path = _write(out, runs, quick, study, study_data)
    log(f"wrote {path} in {time.perf_counter() - t0:.0f} s")
    return path


def render_report(out: str | Path, study: str | Path | None = None, force: bool = False, log=print) -> Path:
    """OUT/README.md and rough_comparison.png again from the experiments' JSON files in out (and
    the study's study.json: study, or out/study where it has one): nothing runs."""
    out = _writable_out(out, force)
    runs = stored_runs(out)
    if study is None and (out / "study" / "study.json").is_file():
        study = out / "study"
    path = _write(out, runs, ran_quick(runs), study, _read_study(study) if study is not None else None)
    log(f"wrote {path}")
    return path


def stored_runs(out: Path) -> dict[tuple[str, str, str], dict]:
    """Every entry's finished experiments as their JSON files in out hold them, keyed (label, sim, name)."""
    runs, missing = {}, []
    for label, key, regulator, experiments in ENTRIES:
        for sim in SIMS:
            for name in experiments:
                path = out / _dir_name(key, regulator, sim) / f"{name}.json"
                data = json.loads(path.read_text()) if path.is_file() else None
                if data is None or data.get("summary") is None:
                    missing.append(str(path))
                else:
                    runs[(label, sim, name)] = data
    if missing:
        raise UsageError(f"--out {out}: {len(missing)} experiments have no finished JSON (first: {missing[0]}); "
                         "`footfall report --resume` runs them")
    return runs


def ran_quick(runs: dict) -> bool:
    """Whether the runs' protocols are the experiments' QUICK ones (where QUICK changes anything)."""
    def protocol(name, quick):
        module = EXPERIMENTS[name]
        return json.loads(json.dumps(dataclasses.asdict(module.Config(**(module.QUICK if quick else {})))))
    return all(d["protocol"] == protocol(name, True) for (_, _, name), d in runs.items() if EXPERIMENTS[name].QUICK)


def _write(out: Path, runs: dict, quick: bool, study: str | Path | None, study_data: dict | None) -> Path:
    plot_rough_comparison(runs, out / "rough_comparison.png")
    if study_data is not None:
        _attach_study(study, out)
    experiment_s = sum(d.get("wall_clock_s", 0.0) for d in runs.values())  # resumed ones included
    write_text_atomic(out / "README.md", render_markdown(runs, quick, experiment_s, out, study_data))
    return out / "README.md"


# --- the README -------------------------------------------------------------------------------

def _cols(runs, name: str, sim: str) -> list[tuple[str, str]]:
    """(label, column) of every entry that ran the experiment in that simulator."""
    return [(label, _column(key, reg)) for label, key, reg, _ in ENTRIES if (label, sim, name) in runs]


def _table(runs, name: str, rows: list[Row], sim: str) -> str:
    """One simulator's table: a column per policy, and the paper's figures where it gives any."""
    cols = _cols(runs, name, sim)
    paper = EXPERIMENTS[name].PAPER
    with_paper = any(row.paper_pair(paper) for row in rows)
    head = ["metric", *(c for _, c in cols)] + (["paper LS / LIPM"] if with_paper else [])
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for row in rows:
        cells = [row.metric]
        for label, _ in cols:
            summary = runs[(label, sim, name)]["summary"]
            cells.append(row.cell([summary]) if summary else "-")
        lines.append("| " + " | ".join(cells + ([row.paper_pair(paper) or "-"] if with_paper else [])) + " |")
    return "\n".join(lines)


def _get(runs, label, sim, name, *path):
    data = runs.get((label, sim, name))
    value = data["summary"] if data else None
    for p in path:
        value = None if value is None else value.get(p)
    return value


def _reading(runs) -> list[str]:
    """Our numbers beside the paper's, per experiment (PyBullet), without ranking: one seed per policy."""
    sim, out = "pybullet", []
    checks = [
        ("velocity tracking (MAE at 0.5 m/s) [m/s]", "velocity", ("mae_mps",), ".4f", ".4f",
         lambda planner: EXPERIMENTS["velocity"].PAPER[planner]["mae_mps"]),
        ("footstep tracking (MAE at 0.6 m/s) [m]", "steps", ("mae_m",), ".4f", ".3f",
         lambda planner: EXPERIMENTS["steps"].PAPER[planner]["mae_m"]),
        ("electrical cost of transport E / (m g d)", "cot", ("electrical_dimensionless",), ".3f", ".2f",
         lambda planner: EXPERIMENTS["cot"].PAPER[planner]["electrical_dimensionless"]),
    ]
    for impulse in push.Config().max_impulses_ns:
        k = f"{impulse:g}"
        checks.append((f"push recovery at {k} N s", "push", ("per_impulse", k, "success_rate"), ".2f", ".2f",
                       lambda planner, k=k: push.PAPER[planner][k]))
    for what, name, path, spec, paper_spec, paper in checks:
        lipm, ls = (_get(runs, label, sim, name, *path) for label in ("LIPM", "LS"))
        if lipm is None or ls is None:
            continue
        out.append(f"- **{what}**: LIPM {fmt(lipm, spec)}, LS {fmt(ls, spec)} in PyBullet; the paper: LIPM "
                   f"{fmt(paper('lipm'), paper_spec)}, LS {fmt(paper('ls'), paper_spec)}.")
    lipm, ls = (_get(runs, label, sim, "rough", "mean_success_rate") for label in ("LIPM", "LS"))
    if lipm is not None and ls is not None:
        ratio = f"{ls / lipm:.2f}x" if lipm > 0 else "infinitely many times"
        out.append(f"- **rough terrain, blind**: mean success LIPM {lipm:.2f}, LS {ls:.2f} in PyBullet, LS {ratio} "
                   f"LIPM's (the paper: about 1.6x).")
    rough_ls = _get(runs, "LS trained on rough ground", sim, "rough", "mean_success_rate")
    if rough_ls is not None and ls is not None:
        out.append(f"- **training on rough ground** (beyond the paper): LS's mean success {ls:.2f} before, "
                   f"{rough_ls:.2f} after (PyBullet).")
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
    for label, how in (("LS + regulator", "switched on at test time"),
                       ("LS trained with regulator", "on in fine-tuning")):
        reg = _get(runs, label, sim, "velocity", "mae_mps")
        if reg is not None and plain is not None:
            out.append(f"- **the Raibert-type regulator**, {how}: LS's velocity MAE {fmt(plain)} without, "
                       f"{fmt(reg)} with (PyBullet). The paper credits LS's tracking to it.")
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
    """The policy trained with pushes on rough ground against the paper's LS figures, beside flat-ground LS."""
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
    return ["- **training with pushes on rough ground** (beyond the paper), LS -> that policy: " + "; ".join(parts)
            + " (PyBullet)."]


def _training_notes(runs) -> list[str]:
    """How the two policies of the paper were trained, from their metadata."""
    lines = ["- the LS policy is trained with its Raibert-type regulator off (the study compares LS trained",
             "  with and without it); `ls + regulator` is that policy with the regulator switched on at test time;"]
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
    single_seed = ("The rest of this report is one seed per policy (the shipped ones) and ranks nothing on its own: "
                   "it puts numbers beside each other and beside the paper's.")
    if study is None:
        return [single_seed + " `footfall study` trains each configuration with several seeds and `footfall report "
                "--study DIR` puts its intervals here.", ""]
    configs = study["configurations"]
    seeds = len(next(iter(configs.values()))["seeds"])
    return ["## Seeds and intervals (`footfall study`)", "",
            f"{', '.join(configs)}: {seeds} seeds each, {study['iterations']} iterations from scratch, "
            f"evaluated in {study['sim']}, at commit {study['git_commit']}. Every metric with its 95 % interval over "
            "the seeds (Wilson for proportions, Student's t on the log for positive quantities), the answers to "
            "the paper's questions and every other pair: [study/README.md](study/README.md); every seed's "
            "numbers: [study/study.json](study/study.json). A direction is stated only where two intervals "
            "separate:", "",
            *study_tables.answers(study), "",
            single_seed, ""]


def _legend() -> list[str]:
    """What each column of the tables is."""
    return ["| column | policy |", "|---|---|",
            *[f"| {_column(key, reg)} | {label}" + (f" (`footfall/policies/{key}`)" if not reg else
                                                     ": the ls policy, its regulator switched on at test time")
              + " |" for label, key, reg, _ in ENTRIES], ""]


def render_markdown(runs: dict, quick: bool, seconds: float, out_dir: str | Path = ".",
                    study: dict | None = None) -> str:
    any_run = next(iter(runs.values()))
    parts = [
        "# footfall evaluation report" + (" (quick)" if quick else ""),
        "",
        f"Generated by `footfall report{' --quick' if quick else ''}` at commit {any_run['git_commit']} "
        f"in {seconds / 60:.1f} min of experiments. Each experiment has two tables: our policies in PyBullet "
        "(sim-to-sim, as the paper), then in MuJoCo (the training simulator), beside the paper's figures. Raw "
        "data, protocols and seeds: the JSON files next to each figure; rerunning the command with as many "
        "worker processes gives the same numbers. The columns:",
        "",
        *_legend(),
        *_study_section(study),
        "## Our numbers beside the paper's (shipped policies)",
        "",
        *_reading(runs),
        "",
        "Read these with what differs from the paper's setup:",
        "",
        *_training_notes(runs),
        "- cost of transport: `J/(kg m)` is energy / (mass x distance); the paper's 0.2-0.4, from",
        "  Torricelli et al., are on the scale of our dimensionless energy / (m g d), not of J/(kg m), and",
        "  the electrical figure rests on an assumed winding resistance;",
        "- gaps: a foot is 8.5 cm long (the toe 5 cm ahead of the ankle, the heel 3.5 cm behind), so a",
        "  step of l ankle to ankle clears l - 0.085 m; the gap-aware footsteps place the toe at the edge",
        "  and cross with up to 0.385 m, BRUCE's straight-leg stride, which clears 0.30 m;",
        "",
    ]
    bruce = load_robot("bruce")  # the report's policies are the shipped BRUCE policies
    for name, module in EXPERIMENTS.items():
        cfg = protocol_for(name, bruce, module.Config(**(module.QUICK if quick else {})))
        parts += _section(runs, name, module.report_section(cfg), cfg)
    return "\n".join(parts) + "\n"


def _section(runs, name: str, section: Section, cfg) -> list[str]:
    note = f" {section.note}" if section.note else ""
    lines = [f"## {section.title}", "", f"Protocol: {protocol_line(cfg)}.{note}", ""]
    if section.rows:
        for sim in SIMS:
            if _cols(runs, name, sim):
                lines += [f"{SIM_NAMES[sim]}:", "", _table(runs, name, section.rows, sim), ""]
    if section.figures == "pair":
        lines += _pair(runs, name, section.caption)
    elif section.figures == "every":
        for label, key, reg, _ in ENTRIES:
            for sim in SIMS:
                if (label, sim, name) in runs:
                    lines += [f"![{name}, {label}, {SIM_NAMES[sim]}]({_figure(key, reg, sim, name)})", "",
                              f"*{label} in {SIM_NAMES[sim]}: {section.caption}*", ""]
    if section.figures != "every":
        lines += [_every_figure(runs, name, section.caption if section.figures != "pair" else ""), ""]
    if section.extra:
        lines += [section.extra, ""]
    return lines


def _figure(key: str, regulator: bool, sim: str, name: str) -> str:
    return f"{_dir_name(key, regulator, sim)}/{name}.png"


def _pair(runs, name: str, caption: str) -> list[str]:
    """The paper's pair in PyBullet, side by side, with the caption."""
    shown = [(label, key) for label, key, reg, exps in ENTRIES if label in ("LIPM", "LS") and not reg
             and (label, "pybullet", name) in runs]
    if not shown:
        return []
    images = " ".join(f"![{label}, PyBullet]({_figure(key, False, 'pybullet', name)})" for label, key in shown)
    return [images, "", f"*{' (left) and '.join(label for label, _ in shown)}{' (right)' if len(shown) > 1 else ''} "
                        f"in PyBullet. {caption}*", ""]


def _every_figure(runs, name: str, caption: str) -> str:
    """Links to the experiment's figure of every policy in both simulators."""
    per_sim = []
    for sim in SIMS:
        links = [f"[{_column(key, reg)}]({_figure(key, reg, sim, name)})" for label, key, reg, _ in ENTRIES
                 if (runs.get((label, sim, name)) or {}).get("summary") is not None]
        if links:
            per_sim.append(f"{SIM_NAMES[sim]} " + ", ".join(links))
    what = f" ({caption[0].lower() + caption[1:].rstrip('.')})" if caption else ""
    return f"Every policy's figure{what}: " + "; ".join(per_sim) + "."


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
    save_figure_atomic(fig, path, dpi=110)
    plt.close(fig)
    return path
