"""`footfall study`: configurations trained from scratch with k seeds on one budget, the paper's
experiments run on every seed, and a README of estimates with 95 % intervals that stay in each
metric's domain (footfall.experiments.intervals).

Layout: STUDY/NAME/seed_S/ is a `footfall train` run directory (checkpoint.pt, progress.jsonl,
train.log) with the experiments in STUDY/NAME/seed_S/eval_SIM/EXPERIMENT.json; STUDY/study.json
holds every seed's numbers and STUDY/README.md the tables. Everything is resumable: a run that
reached the budget is skipped, an interrupted one resumes from its checkpoint, an experiment whose
JSON matches the protocol and the checkpoint is not run again. So a study can be carried out in
several stretches; run the same command again.

A configuration is a planner and the `footfall train` flags on top of the defaults. The reading
answers the paper's questions first (LS against LIPM; LS with its regulator against without) and
states a direction only where two intervals separate. README.md and study.png render from
study.json alone (`footfall study --out STUDY --render`).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import os
import shlex
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from footfall.errors import FootfallError, UsageError
from footfall.experiments import EXPERIMENTS, protocol_for
from footfall.experiments.intervals import METHODS
from footfall.experiments.run import run_experiment
from footfall.experiments.section import COUNT, YES_NO, Row, protocol_line
from footfall.io import git_commit, read_jsonl, save_figure_atomic, save_json_atomic, write_text_atomic
from footfall.machine import usable_cores
from footfall.robot.spec import load_robot
from footfall.training.ppo_config import PPOConfig
from footfall.validation import check_output_dir

# name -> `footfall train` flags (the planner among them); `--define NAME=FLAGS` adds more.
CONFIGURATIONS = {
    "ls": "--planner ls",
    "ls_regulator": "--planner ls --ls.regulator true",
    "lipm": "--planner lipm",
    "ls_regulator_hip": "--planner ls --ls.regulator true --ls.regulator-reading hip",
    "ls_regulator_com": "--planner ls --ls.regulator true --ls.regulator-reading com",
}
DEFAULT_CONFIGURATIONS = tuple(CONFIGURATIONS)  # the paper's comparison and the regulator's three readings
NUMERIC_EXPERIMENTS = ("velocity", "steps", "duration", "cot", "push", "rough", "gaps")


@dataclass
class StudyConfig:
    configurations: dict[str, str] = dataclasses.field(
        default_factory=lambda: {k: CONFIGURATIONS[k] for k in DEFAULT_CONFIGURATIONS})
    seeds: int = 3
    iterations: int = PPOConfig.max_iterations
    """PPO iterations per run, the same budget for every configuration: `footfall train`'s default
    (24,576 samples each at the default 1024 environments x 24 steps)."""
    sim: str = "pybullet"
    experiments: tuple[str, ...] = NUMERIC_EXPERIMENTS
    quick: bool = False
    parallel: int = 1
    """Training runs at once, the cores shared out among them."""
    workers: int | None = None
    """Evaluation worker processes (default: every core)."""


def run_dir(root: Path, name: str, seed: int) -> Path:
    return root / name / f"seed_{seed}"


def parse_definition(text: str) -> tuple[str, str]:
    """'NAME=FLAGS' -> (NAME, FLAGS); the name becomes a folder, so letters, digits, '_' and '-'."""
    name, sep, flags = text.partition("=")
    if not sep or not name or not all(c.isalnum() or c in "_-" for c in name):
        raise UsageError(f"--define {text!r}: expected NAME=FLAGS, e.g. ls_kp=\"--planner ls --ls.kp 0.5 0.5\"")
    return name, flags.strip()


def read_json(path: Path) -> dict:
    return json.loads(path.read_text())


# Flags the study sets itself for every run.
_STUDY_FLAGS = ("--seed", "--iterations", "--run-dir", "--num-threads", "--resume", "--init-from", "--procs")


def check_definition(name: str, flags: str):
    """Parse a configuration's flags as `footfall train` would, and check the config domains,
    so that a typo fails before the first run rather than in the middle of the study. Returns its
    TaskConfig."""
    from footfall.training.flags import add_train_arguments, configs_from_args

    class Raising(argparse.ArgumentParser):
        def error(self, message):
            raise UsageError(message)

    words = shlex.split(flags)
    for word in words:
        if word.split("=")[0] in _STUDY_FLAGS:
            raise UsageError(f"configuration {name!r}: {word.split('=')[0]} is set by the study itself")
    parser = Raising(prog="footfall train")
    add_train_arguments(parser)
    try:
        task, _ = configs_from_args(parser.parse_args(words))
    except FootfallError as err:
        raise UsageError(f"configuration {name!r}: {err}") from None
    return task


STABILITY_STEP_DURATIONS_S = (0.2, 0.25, 0.3, 0.4)
STABILITY_CMD_MPS = 0.5


def stability(task) -> dict:
    """The configuration's planner on the two walker models of `planners.stability`, at 0.5 m/s from
    0.05 m/s too fast: per step duration the per-step factor on a speed error (< 1 converges) and the
    speed after 40 steps, m/s."""
    import torch

    from footfall.planners import make_planner
    from footfall.planners.stability import step_contraction, walk

    planner = make_planner(task.planner, task.planner_config())
    t = torch.tensor(STABILITY_STEP_DURATIONS_S)
    out = {}
    for model in ("lipm", "kinematic"):
        vx = walk(planner, model, t, STABILITY_CMD_MPS)
        out[model] = {"factor": step_contraction(vx).tolist(), "speed_mps": vx[:, -2:].mean(-1).tolist()}
    return out


def _trained_iterations(ckpt: Path) -> int:
    from footfall.controller.policy import read_checkpoint

    return int(read_checkpoint(ckpt)["meta"]["iterations"]) if ckpt.is_file() else 0


# --- training ----------------------------------------------------------------------------------

def train_all(cfg: StudyConfig, root: Path, log=print) -> None:
    """Train every (configuration, seed) up to the budget, `parallel` runs at a time, each a
    `footfall train` process (its own log). Ctrl-C stops them all; each saves its checkpoint."""
    pending = []
    for name, flags in cfg.configurations.items():
        for seed in range(cfg.seeds):
            d = run_dir(root, name, seed)
            done = _trained_iterations(d / "checkpoint.pt")
            if done >= cfg.iterations:
                continue
            pending.append((name, seed, d, done, flags))
    if not pending:
        log(f"training: all {len(cfg.configurations) * cfg.seeds} runs at {cfg.iterations} iterations")
        return
    threads = max(1, usable_cores() // cfg.parallel)
    running: list[tuple[subprocess.Popen, str, Path]] = []
    failed: list[str] = []
    t0 = last_status = time.perf_counter()
    try:
        while pending or running:
            while pending and len(running) < cfg.parallel:
                name, seed, d, done, flags = pending.pop(0)
                d.mkdir(parents=True, exist_ok=True)
                cmd = [sys.executable, "-m", "footfall.cli", "train", *shlex.split(flags), "--seed", str(seed),
                       "--iterations", str(cfg.iterations - done), "--run-dir", str(d),
                       "--num-threads", str(threads)] + (["--resume"] if done else [])
                env = dict(os.environ, OMP_NUM_THREADS=str(threads))
                with open(d / "train.log", "a") as out:
                    proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env)
                running.append((proc, f"{name} seed {seed}", d))
                log(f"training {name} seed {seed}: {'resumed at ' + str(done) if done else 'from scratch'}, "
                    f"to {cfg.iterations} iterations ({d / 'train.log'})")
            time.sleep(2.0)
            if time.perf_counter() - last_status > 60.0 and running:
                last_status = time.perf_counter()
                log("  " + "; ".join(f"{label}: iteration {_last_iteration(d)}/{cfg.iterations}"
                                     for _, label, d in running))
            for item in list(running):
                proc, label, d = item
                if proc.poll() is None:
                    continue
                running.remove(item)
                if proc.returncode:
                    failed.append(f"{label} (exit {proc.returncode}, {d / 'train.log'})")
                log(f"training {label}: {'failed' if proc.returncode else 'done'} after "
                    f"{(time.perf_counter() - t0) / 60:.1f} min of the study")
    except KeyboardInterrupt:
        for proc, _, _ in running:
            proc.send_signal(signal.SIGTERM)
        for proc, _, _ in running:
            proc.wait()
        raise
    if failed:
        raise FootfallError("training failed: " + "; ".join(failed))


def _last_iteration(d: Path) -> int:
    """The last iteration in a run's progress log (0 before the first)."""
    path = d / "progress.jsonl"
    rows = read_jsonl(path) if path.is_file() else []
    return int(rows[-1].get("iteration", 0)) if rows else 0


# --- evaluation --------------------------------------------------------------------------------

def _experiment_config(cfg: StudyConfig, name: str):
    module = EXPERIMENTS[name]
    # the study trains BRUCE (its configurations are `footfall train` flags without --robot)
    return protocol_for(name, load_robot("bruce"), module.Config(**(module.QUICK if cfg.quick else {})))


def evaluate_all(cfg: StudyConfig, root: Path, log=print) -> None:
    """Every experiment on every trained seed; a finished JSON of the same checkpoint and protocol is kept."""
    for name, seed in itertools.product(cfg.configurations, range(cfg.seeds)):
        d = run_dir(root, name, seed)
        for exp in cfg.experiments:
            data = run_experiment(exp, str(d / "checkpoint.pt"), cfg.sim, _experiment_config(cfg, exp),
                                  d / f"eval_{cfg.sim}", cfg.workers, reuse=True)
            if data["interrupted"]:
                raise KeyboardInterrupt
        log(f"evaluated {name} seed {seed}")


# --- the tables ----------------------------------------------------------------------------------

def collect(cfg: StudyConfig, root: Path, tasks: dict) -> dict:
    """study.json's content: per configuration its flags, its planner's stability analysis (from
    `tasks`, the TaskConfig per configuration) and per seed its training record (samples, minutes,
    the walking bar's first pass) and every experiment's summary."""
    from footfall.controller.policy import read_checkpoint

    out = {"git_commit": git_commit(), "sim": cfg.sim, "iterations": cfg.iterations, "quick": cfg.quick,
           "configurations": {}, "training_min": 0.0, "evaluation_min": 0.0}
    for name, flags in cfg.configurations.items():
        seeds = {}
        for seed in range(cfg.seeds):
            d = run_dir(root, name, seed)
            meta = read_checkpoint(d / "checkpoint.pt")["meta"]
            bar = meta.get("walking_bar")
            record = {"samples": meta["samples"], "training_min": meta["wall_clock_s"] / 60,
                      "bar_samples": bar["samples"] if bar else None,
                      "bar_training_min": bar["wall_clock_s"] / 60 if bar else None, "summaries": {}}
            out["training_min"] += (meta["wall_clock_s"] + meta.get("check_wall_clock_s", 0.0)) / 60
            for exp in cfg.experiments:
                path = d / f"eval_{cfg.sim}" / f"{exp}.json"
                data = read_json(path) if path.is_file() else {}
                record["summaries"][exp] = data.get("summary")
                out["evaluation_min"] += data.get("wall_clock_s", 0.0) / 60
            seeds[str(seed)] = record
        out["configurations"][name] = {"flags": flags, "seeds": seeds,
                                       "stability": stability(tasks[name])}
    return out


TRAINING_ROWS = [
    Row("samples to the walking bar [M]", lambda r: None if r["bar_samples"] is None else r["bar_samples"] / 1e6,
        ".2f", better="lower"),
    Row("training minutes to the walking bar", lambda r: r["bar_training_min"], ".1f"),
    Row("seeds that passed the walking bar", lambda r: r["bar_samples"] is not None, domain=YES_NO),
]

# The paper's questions, asked of the built-in configurations: (a, b, question, with the paper's
# figures). The paper's LS runs its regulator, so its figures only stand beside the planner pair.
QUESTIONS = (
    ("ls", "lipm", "LS against LIPM, the paper's comparison", True),
    ("ls_regulator", "ls", "LS with its Raibert-type regulator against without (the paper credits LS's tracking "
                           "to the regulator)", False),
)


class StudySection(NamedTuple):
    title: str
    rows: list[Row]
    per_config: dict[str, list[dict]]
    """Per configuration, its seeds' summaries."""
    protocol: str
    paper: dict[str, dict]
    """The experiment module's PAPER figures by planner ({} for training)."""


def _short(title: str) -> str:
    return title.split(" (")[0]


def separated(row: Row, a: list[dict], b: list[dict]) -> int:
    """+1 if a is better than b by row with their 95 % intervals apart, -1 if worse, 0 if they
    overlap (or either has fewer than two seeds, or no spread)."""
    ia, ib = row.interval(a), row.interval(b)
    if ia is None or ib is None:
        return 0
    above = ia.separates(ib)
    return -above if row.better == "lower" else above


def _question(sections: list[StudySection], a: str, b: str, with_paper: bool) -> tuple[str, list[str]]:
    """One question's answer: a sentence naming the metrics with a direction, and a table of every
    ranked metric with both configurations' intervals, the direction where they separate (and the
    paper's figures)."""
    head = ["metric", a, b, "direction"] + (["paper LS / LIPM"] if with_paper else [])
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    found, ranked = [], 0
    for sec in sections:
        for row in (r for r in sec.rows if r.better):
            ranked += 1
            sign = separated(row, sec.per_config[a], sec.per_config[b])
            best = a if sign > 0 else b
            metric = f"{_short(sec.title)}: {row.metric}"
            if sign:
                found.append(f"{metric}, {best} {row.better}")
            cells = [metric, row.cell(sec.per_config[a]), row.cell(sec.per_config[b]),
                     f"**{best}** {row.better}" if sign else "overlap"]
            lines.append("| " + " | ".join(cells + ([row.paper_pair(sec.paper) or "-"] if with_paper else [])) + " |")
    summary = (f"A direction on {len(found)} of {ranked} metrics ({'; '.join(found)}); on the rest the intervals "
               "overlap." if found else f"No direction on any of the {ranked} metrics: the intervals overlap.")
    return summary, lines


def _asked(names: list[str]):
    """The QUESTIONS whose two configurations the study has."""
    return [q for q in QUESTIONS if q[0] in names and q[1] in names]


def answers(data: dict) -> list[str]:
    """The paper's questions answered in one sentence each, for `footfall report --study`."""
    sections = _sections(config_from_data(data), data)
    return [f"- **{question}**: {_question(sections, a, b, paper)[0]}"
            for a, b, question, paper in _asked(list(data["configurations"]))]


def readings(sections: list[StudySection]) -> list[str]:
    """The paper's questions first (QUESTIONS, for the configurations the study has), then every
    other pair of configurations whose intervals separate on a ranked row, as one table."""
    names = list(sections[0].per_config) if sections else []
    out, asked = [], set()
    for a, b, question, with_paper in _asked(names):
        asked.add(frozenset((a, b)))
        summary, table = _question(sections, a, b, with_paper)
        out += [f"### {question}", "", summary, "", *table, ""]
    rest, open_pairs = [], 0
    for sec in sections:
        for row in (r for r in sec.rows if r.better):
            for a, b in itertools.combinations(names, 2):
                if frozenset((a, b)) in asked:
                    continue
                sign = separated(row, sec.per_config[a], sec.per_config[b])
                if sign == 0:
                    open_pairs += 1
                    continue
                best, worst = (a, b) if sign > 0 else (b, a)
                rest.append(f"| {_short(sec.title)}: {row.metric} | **{best}** {row.better} | {worst} | "
                            f"{row.cell(sec.per_config[best])} vs {row.cell(sec.per_config[worst])} |")
    if rest or open_pairs:
        out += ["### Every other pair of configurations", "",
                f"Where the intervals separate; on the other {open_pairs} comparisons they overlap. Among this many "
                "95 % intervals a few separate by chance alone.", ""]
        if rest:
            out += ["| metric | direction | than | intervals |", "|---|---|---|---|", *rest, ""]
    return out


def _sections(cfg: StudyConfig, data: dict) -> list[StudySection]:
    """Training, then the experiments in cfg's order, each with every configuration's seed summaries."""
    configs = data["configurations"]
    training = {name: list(c["seeds"].values()) for name, c in configs.items()}
    sections = [StudySection("Training", TRAINING_ROWS, training,
                             "samples and the training clock at the first checkpoint that passed the walking bar "
                             "(footfall train --check-every)", {})]
    for exp in cfg.experiments:
        protocol = _experiment_config(cfg, exp)
        section = EXPERIMENTS[exp].report_section(protocol)
        per_config = {name: [s["summaries"][exp] for s in c["seeds"].values() if s["summaries"].get(exp)]
                      for name, c in configs.items()}
        sections.append(StudySection(section.title, section.rows, per_config, protocol_line(protocol),
                                     EXPERIMENTS[exp].PAPER))
    return sections


def _table(sec: StudySection) -> list[str]:
    """The section's rows, one column per configuration, the interval's method, and the paper's
    figures where it gives any."""
    with_paper = any(row.paper_pair(sec.paper) for row in sec.rows)
    names = list(sec.per_config)
    head = ["metric", "interval", *names] + (["paper LS / LIPM"] if with_paper else [])
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for row in sec.rows:
        cells = [row.metric, row.method, *(row.cell(sec.per_config[n]) for n in names)]
        lines.append("| " + " | ".join(cells + ([row.paper_pair(sec.paper) or "-"] if with_paper else [])) + " |")
    return lines


def config_from_data(data: dict) -> StudyConfig:
    """The StudyConfig a study.json was written with, as far as its tables need it."""
    seeds = [s for c in data["configurations"].values() for s in c["seeds"].values()]
    ran = {exp for s in seeds for exp in s["summaries"]}
    return StudyConfig(configurations={name: c["flags"] for name, c in data["configurations"].items()},
                       seeds=max(len(c["seeds"]) for c in data["configurations"].values()),
                       iterations=data["iterations"], sim=data["sim"],
                       experiments=tuple(e for e in NUMERIC_EXPERIMENTS if e in ran), quick=data["quick"])


def render(cfg: StudyConfig, data: dict) -> str:
    configs = data["configurations"]
    sections = _sections(cfg, data)
    lines = [
        "# footfall study", "",
        f"Generated by `footfall study` at commit {data['git_commit']}: {len(configs)} configurations, "
        f"{cfg.seeds} seeds each, {cfg.iterations} iterations each from scratch, evaluated in {cfg.sim}"
        f"{' (quick protocols)' if cfg.quick else ''}. In all it took {data['training_min']:.0f} min of training "
        "(each run's own clock; runs side by side share the cores) and "
        f"{data['evaluation_min']:.0f} min of evaluation; every seed's numbers are in study.json.", "",
        "Cells: over the seeds, the estimate and its 95 % interval [low, high], by what the metric is (each "
        "table's interval column):", "",
        *[f"- {method}: {text};" for method, text in METHODS.items()],
        "- proportions show the events out of the pooled trials where they count runs (falls, yes/no per seed); "
        "a continuous metric on which every seed gave the same number shows \"(every seed)\": no interval, and "
        "no direction from it.", "",
        "A direction (one configuration better than another) is stated only where the two intervals do not overlap.",
        "",
        "| configuration | `footfall train` flags |", "|---|---|",
        *[f"| {name} | `{c['flags']}` |" for name, c in configs.items()], "",
        "## Reading", "", *readings(sections),
    ]
    for sec in sections:
        lines += [f"## {sec.title}", "", f"Protocol: {sec.protocol}.", "", *_table(sec), ""]
    velocity = next(((next(r for r in sec.rows if r.metric == "MAE [m/s]"), sec.per_config)
                     for sec in sections if sec.title.startswith("Velocity")), None)
    lines += _stability_table(configs, velocity)
    lines += ["![every seed](study.png)", "",
              "*Every ranked metric: one dot per seed, and the estimate with its 95 % interval beside them; a "
              "count k/n under a configuration where only k of its n seeds have the number. Look for intervals "
              "that do not overlap.*", ""]
    return "\n".join(lines)


def _stability_table(configs: dict, velocity: tuple[Row, dict[str, list[dict]]] | None) -> list[str]:
    """Each configuration's step-to-step analysis beside its measured velocity tracking (the
    velocity experiment's MAE row and its per-configuration summaries, if it was run)."""
    durations = " / ".join(f"{t:.2f}" for t in STABILITY_STEP_DURATIONS_S)

    def factors(xs):
        return " / ".join(f"{x:.2g}" if math.isfinite(x) else "overflow" for x in xs)

    def speeds(xs, factor):
        # a walker whose speed error grows from step to step has no speed to speak of after 40 steps
        return " / ".join(f"{x:.2g}" if f < 1 else "diverges" for x, f in zip(xs, factor))

    lines = ["## Stability analysis beside the measured tracking", "",
             "What each configuration's planner asks of a walker that lands exactly on its targets "
             "(`footfall.planners.stability`): the per-step factor on a speed error "
             f"(< 1: it dies out) at T_d = {durations} s, {STABILITY_CMD_MPS} m/s from 0.05 m/s too fast, on a "
             "point-foot LIPM (speed set by the foot against the CoM) and on a kinematic walker (speed = step "
             "length / T_d, a policy that tracks footsteps and nothing else), and the speed the kinematic walker "
             "settles at after 40 steps (\"diverges\" where its factor is 1 or more). Beside it the trained "
             "policies' measured velocity MAE.", "",
             "| configuration | LIPM walker: factor per step | kinematic walker: factor per step | "
             "kinematic walker: speed after 40 steps [m/s] | measured velocity MAE [m/s] |", "|---|---|---|---|---|"]
    for name, c in configs.items():
        st = c["stability"]
        measured = "-" if velocity is None else velocity[0].cell(velocity[1].get(name, []))
        lines.append(f"| {name} | {factors(st['lipm']['factor'])} | {factors(st['kinematic']['factor'])} | "
                     f"{speeds(st['kinematic']['speed_mps'], st['kinematic']['factor'])} | {measured} |")
    return lines + [""]


def plot(cfg: StudyConfig, data: dict, path: Path) -> Path:
    """Every ranked row: one dot per seed, the estimate and its interval, per configuration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(row, sec.per_config) for sec in _sections(cfg, data) for row in sec.rows if row.better]
    cols = 4
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.4 * rows), constrained_layout=True, squeeze=False)
    for ax, (row, per_config) in zip(axes.flat, panels):
        for k, (name, summaries) in enumerate(per_config.items()):
            values = [v for v in (row.on_scale(s) for s in summaries) if v is not None]
            ax.plot([k] * len(values), values, "o", alpha=0.5, color=f"C{k}")
            if len(values) < len(summaries):  # seeds without a value: never passed the bar, or not evaluated
                ax.annotate(f"{len(values)}/{len(summaries)}", (k, 0.02), xycoords=("data", "axes fraction"),
                            ha="center", fontsize=7, color=f"C{k}")
            interval = row.interval(summaries)
            if interval is not None:
                est = interval.estimate
                ax.errorbar(k + 0.15, est, yerr=[[est - interval.low], [interval.high - est]], fmt="s",
                            color=f"C{k}", capsize=3)
        ax.set_xticks(range(len(per_config)), list(per_config), fontsize=7, rotation=20)
        ax.set_title(row.metric + (" (rate of the trials)" if row.domain == COUNT else ""), fontsize=8)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    save_figure_atomic(fig, path, dpi=100)
    plt.close(fig)
    return path


def write_tables(root: Path, data: dict | None = None) -> Path:
    """README.md and study.png of the study in root from its study.json (or from data, which is
    saved there first): no training and no evaluation."""
    if data is None:
        path = root / "study.json"
        if not path.is_file():
            raise UsageError(f"--out {root}: no study.json there to render")
        data = read_json(path)
    else:
        save_json_atomic(data, root / "study.json")
    cfg = config_from_data(data)
    plot(cfg, data, root / "study.png")
    write_text_atomic(root / "README.md", render(cfg, data))
    return root / "README.md"


def run_study(cfg: StudyConfig, out: str | Path, log=print) -> Path:
    tasks = {name: check_definition(name, flags) for name, flags in cfg.configurations.items()}
    unknown = [e for e in cfg.experiments if e not in NUMERIC_EXPERIMENTS]
    if unknown:
        raise UsageError(f"--experiments {' '.join(unknown)}: choose from {', '.join(NUMERIC_EXPERIMENTS)}")
    root = check_output_dir(out, "--out")
    root.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    train_all(cfg, root, log)
    evaluate_all(cfg, root, log)
    data = collect(cfg, root, tasks)
    data["stretch_wall_clock_s"] = round(time.perf_counter() - t0, 1)
    readme = write_tables(root, data)
    log(f"wrote {readme} ({(time.perf_counter() - t0) / 60:.1f} min this stretch)")
    return readme
