"""A study's runs, in one pass: every (configuration, seed) trained to each budget, every experiment
on each at each budget, their numbers gathered into study.json, and README.md and study.png drawn
from it."""

from __future__ import annotations

import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from footfall.errors import FootfallError, UsageError
from footfall.experiments.run import run_experiment
from footfall.experiments.study.config import (NUMERIC_EXPERIMENTS, StudyConfig, budget_dir, check_budgets,
                                               check_definition, config_from_data, experiment_config, run_dir,
                                               study_robot)
from footfall.experiments.study.markdown import render
from footfall.experiments.study.plots import plot
from footfall.experiments.study.stability import stability
from footfall.io import git_commit, read_jsonl, save_json_atomic, write_text_atomic
from footfall.machine import cpu_name, usable_cores
from footfall.training.run_files import (CHECKPOINT, PROGRESS, file_sha256, is_lean, keep_lean, lean_copy,
                                         progress_path, restamp_evaluations)
from footfall.validation import check_output_dir


def read_json(path: Path) -> dict:
    return json.loads(path.read_text())


def _checkpoint(path: Path) -> dict | None:
    from footfall.controller.policy import read_checkpoint

    return read_checkpoint(path) if path.is_file() else None


def _iterations(ckpt: dict | None) -> int:
    return int(ckpt["meta"]["iterations"]) if ckpt else 0


def runs(cfg: StudyConfig, root: Path) -> list[tuple[str, int, Path]]:
    """Every (configuration, seed, run directory), seed by seed: a study cut short has its
    configurations on the same seeds."""
    return [(name, seed, run_dir(root, name, seed)) for seed in cfg.seed_ids for name in cfg.configurations]


# --- before anything is written ------------------------------------------------------------------

def check_runs(cfg: StudyConfig, root: Path) -> None:
    """Refuse budgets a run is past already (where it kept no policy at that budget), and a
    --continue-from study without the runs or their training state."""
    for name, seed, d in runs(cfg, root):
        ours = _checkpoint(d / CHECKPOINT)
        source = None
        if ours is None and cfg.continue_from is not None:
            source = _checkpoint(run_dir(Path(cfg.continue_from), name, seed) / CHECKPOINT)
            if source is None:
                raise UsageError(f"--continue-from {cfg.continue_from}: it has no run {name} seed {seed}")
        ckpt = ours or source
        done = _iterations(ckpt)
        if done > cfg.iterations:
            raise UsageError(f"--iterations {cfg.iterations}: below {name} seed {seed}'s own {done} iterations")
        for b in cfg.budgets:
            if b < done and not (budget_dir(root, name, seed, b, cfg.iterations) / CHECKPOINT).is_file():
                raise UsageError(f"--evaluate-at {b}: below {name} seed {seed}'s own {done} iterations "
                                 f"(it kept no policy at {b})")
        if ckpt is not None and done < cfg.iterations and is_lean(ckpt):
            where = d if ours else run_dir(Path(cfg.continue_from), name, seed)
            raise UsageError(f"{name} seed {seed} ({where}) was kept lean at {done} iterations: no training state to "
                             f"go on to {cfg.iterations}")


def adopt(cfg: StudyConfig, root: Path, log=print) -> None:
    """Copy in the runs of --continue-from that this study has not got yet: the training state to go on
    from, and, at a budget of ours, the policy as it was with its evaluations."""
    source_root = Path(cfg.continue_from)
    for name, seed, d in runs(cfg, root):
        if (d / CHECKPOINT).is_file():
            continue
        src = run_dir(source_root, name, seed)
        done = _iterations(_checkpoint(src / CHECKPOINT))
        d.mkdir(parents=True, exist_ok=True)
        if done in cfg.budgets and done < cfg.iterations:
            at = budget_dir(root, name, seed, done, cfg.iterations)
            at.mkdir(parents=True, exist_ok=True)
            lean = lean_copy(src / CHECKPOINT, at / CHECKPOINT)
            for folder in src.glob("eval_*"):
                shutil.copytree(folder, at / folder.name, dirs_exist_ok=True,
                                ignore=shutil.ignore_patterns("*.png"))
            restamp_evaluations(at, file_sha256(src / CHECKPOINT), file_sha256(lean))
        shutil.copy2(src / CHECKPOINT, d / CHECKPOINT)
        progress = progress_path(src)
        if progress is not None and progress.name == PROGRESS:
            shutil.copy2(progress, d / PROGRESS)  # the same bytes: one stored copy in a repository
        elif progress is not None:
            (d / PROGRESS).write_text("".join(json.dumps(r) + "\n" for r in read_jsonl(progress)))
        log(f"continuing {name} seed {seed} from {src} at {done} iterations")


# --- training ----------------------------------------------------------------------------------

def train_all(cfg: StudyConfig, root: Path, budget: int, log=print) -> None:
    """Train every run up to `budget`, `parallel` runs at a time, each a `footfall train` process (its
    own log). Ctrl-C stops them all; each saves its checkpoint."""
    pending = []
    for name, seed, d in runs(cfg, root):
        done = _iterations(_checkpoint(d / CHECKPOINT))
        if done < budget:
            pending.append((name, seed, d, done))
    if not pending:
        log(f"training: all {len(cfg.configurations) * cfg.seeds} runs at {budget} iterations")
        return
    threads = max(1, usable_cores() // cfg.parallel)
    running: list[tuple[subprocess.Popen, str, Path]] = []
    failed: list[str] = []
    t0 = last_status = time.perf_counter()
    try:
        while pending or running:
            while pending and len(running) < cfg.parallel:
                name, seed, d, done = pending.pop(0)
                d.mkdir(parents=True, exist_ok=True)
                # fp32 whatever CPU a session lands on: a seed trained with a bf16 update would differ in
                # more than its seed ("auto" is fp32 on an AVX2 CPU, where every committed seed was trained)
                cmd = [sys.executable, "-m", "footfall.cli", "train", *shlex.split(cfg.configurations[name]),
                       "--seed", str(seed), "--iterations", str(budget - done), "--run-dir", str(d),
                       "--num-threads", str(threads), "--ppo.mixed-precision", "false"] + (["--resume"] if done else [])
                env = dict(os.environ, OMP_NUM_THREADS=str(threads))
                with open(d / "train.log", "a") as out:
                    proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env)
                running.append((proc, f"{name} seed {seed}", d))
                log(f"training {name} seed {seed}: {'resumed at ' + str(done) if done else 'from scratch'}, "
                    f"to {budget} iterations ({d / 'train.log'})")
            time.sleep(2.0)
            if time.perf_counter() - last_status > 60.0 and running:
                last_status = time.perf_counter()
                log("  " + "; ".join(f"{label}: iteration {_last_iteration(d)}/{budget}" for _, label, d in running))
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
    path = progress_path(d)
    rows = read_jsonl(path) if path is not None else []
    return int(rows[-1].get("iteration", 0)) if rows else 0


def keep_budget(cfg: StudyConfig, root: Path, budget: int) -> None:
    """Each run's policy as it is at `budget`, kept for its evaluation there (the run goes on); at the
    study's last budget the run is finished and kept lean (training/run_files.py), unless the study
    keeps its training state."""
    for name, seed, d in runs(cfg, root):
        if budget == cfg.iterations:
            if not cfg.keep_training_state:
                keep_lean(d)
            continue
        at = budget_dir(root, name, seed, budget, cfg.iterations)
        if not (at / CHECKPOINT).is_file():
            at.mkdir(parents=True, exist_ok=True)
            lean_copy(d / CHECKPOINT, at / CHECKPOINT)


# --- evaluation --------------------------------------------------------------------------------

def evaluate_all(cfg: StudyConfig, root: Path, budget: int, log=print) -> None:
    """Every experiment on every run's policy at `budget`; a finished JSON of the same checkpoint and
    protocol is kept."""
    robot = study_robot(cfg)
    for name, seed, _ in runs(cfg, root):
        d = budget_dir(root, name, seed, budget, cfg.iterations)
        for exp in cfg.experiments:
            data = run_experiment(exp, str(d / CHECKPOINT), cfg.sim, experiment_config(cfg, exp, robot),
                                  d / f"eval_{cfg.sim}", cfg.workers, reuse=True)
            if data["interrupted"]:
                raise KeyboardInterrupt
        log(f"evaluated {name} seed {seed} at {budget} iterations")


# --- study.json and what is drawn from it --------------------------------------------------------

def _summaries(cfg: StudyConfig, d: Path) -> tuple[dict, float]:
    """Each experiment's summary in a policy's folder, and the minutes they took."""
    out, minutes = {}, 0.0
    for exp in cfg.experiments:
        path = d / f"eval_{cfg.sim}" / f"{exp}.json"
        data = read_json(path) if path.is_file() else {}
        out[exp] = data.get("summary")
        minutes += data.get("wall_clock_s", 0.0) / 60
    return out, minutes


def collect(cfg: StudyConfig, root: Path, tasks: dict) -> dict:
    """study.json's content: per configuration its flags, its planner's stability analysis (from
    `tasks`, the TaskConfig per configuration) and per seed its training record (samples, minutes,
    the walking bar's first pass), every experiment's summary at the last budget and, where the
    study evaluates earlier budgets, at each of those (`at_iterations`)."""
    out = {"git_commit": git_commit(), "sim": cfg.sim, "iterations": cfg.iterations, "budgets": list(cfg.budgets),
           "quick": cfg.quick, "configurations": {}, "training_min": 0.0, "evaluation_min": 0.0, "cpu": cpu_name()}
    if cfg.continue_from is not None:
        out["continued_from"] = str(cfg.continue_from)
    for name, flags in cfg.configurations.items():
        seeds = {}
        for seed in cfg.seed_ids:
            d = run_dir(root, name, seed)
            meta = _checkpoint(d / CHECKPOINT)["meta"]
            bar = meta.get("walking_bar")
            record = {"samples": meta["samples"], "training_min": meta["wall_clock_s"] / 60,
                      "bar_samples": bar["samples"] if bar else None,
                      "bar_training_min": bar["wall_clock_s"] / 60 if bar else None,
                      "trained_at": meta.get("git_commit"),
                      "cpu_capability": (meta.get("precision") or {}).get("capability")}
            out["training_min"] += (meta["wall_clock_s"] + meta.get("check_wall_clock_s", 0.0)) / 60
            record["summaries"], minutes = _summaries(cfg, d)
            out["evaluation_min"] += minutes
            if len(cfg.budgets) > 1:
                record["at_iterations"] = {}
                for b in cfg.budgets[:-1]:
                    record["at_iterations"][str(b)], minutes = _summaries(
                        cfg, budget_dir(root, name, seed, b, cfg.iterations))
                    out["evaluation_min"] += minutes
            seeds[str(seed)] = record
        out["configurations"][name] = {"flags": flags, "seeds": seeds, "stability": stability(tasks[name])}
    return out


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
    write_text_atomic(root / "README.md", render(cfg, data, root))
    return root / "README.md"


def run_study(cfg: StudyConfig, out: str | Path, log=print) -> Path:
    """Train, evaluate (budget by budget), collect, and draw the tables: resumable at every step."""
    tasks = {name: check_definition(name, flags) for name, flags in cfg.configurations.items()}
    unknown = [e for e in cfg.experiments if e not in NUMERIC_EXPERIMENTS]
    if unknown:
        raise UsageError(f"--experiments {' '.join(unknown)}: choose from {', '.join(NUMERIC_EXPERIMENTS)}")
    check_budgets(cfg)
    root = check_output_dir(out, "--out")
    check_runs(cfg, root)
    root.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if cfg.continue_from is not None:
        adopt(cfg, root, log)
    for budget in cfg.budgets:
        train_all(cfg, root, budget, log)
        keep_budget(cfg, root, budget)
        evaluate_all(cfg, root, budget, log)
    data = collect(cfg, root, tasks)
    data["stretch_wall_clock_s"] = round(time.perf_counter() - t0, 1)
    readme = write_tables(root, data)
    log(f"wrote {readme} ({(time.perf_counter() - t0) / 60:.1f} min this stretch)")
    return readme
