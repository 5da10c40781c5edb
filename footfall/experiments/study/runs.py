"""A study's runs: every (configuration, seed) trained to the budget, every experiment on each,
their numbers gathered into study.json, and README.md and study.png drawn from it."""

from __future__ import annotations

import itertools
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

from footfall.errors import FootfallError, UsageError
from footfall.experiments.run import run_experiment
from footfall.experiments.study.config import (NUMERIC_EXPERIMENTS, StudyConfig, check_definition, config_from_data,
                                               experiment_config, run_dir, study_robot)
from footfall.experiments.study.markdown import render
from footfall.experiments.study.plots import plot
from footfall.experiments.study.stability import stability
from footfall.io import git_commit, read_jsonl, save_json_atomic, write_text_atomic
from footfall.machine import cpu_name, usable_cores
from footfall.validation import check_output_dir


def read_json(path: Path) -> dict:
    return json.loads(path.read_text())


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

def evaluate_all(cfg: StudyConfig, root: Path, log=print) -> None:
    """Every experiment on every trained seed; a finished JSON of the same checkpoint and protocol is kept."""
    robot = study_robot(cfg)
    for name, seed in itertools.product(cfg.configurations, range(cfg.seeds)):
        d = run_dir(root, name, seed)
        for exp in cfg.experiments:
            data = run_experiment(exp, str(d / "checkpoint.pt"), cfg.sim, experiment_config(cfg, exp, robot),
                                  d / f"eval_{cfg.sim}", cfg.workers, reuse=True)
            if data["interrupted"]:
                raise KeyboardInterrupt
        log(f"evaluated {name} seed {seed}")


# --- study.json and what is drawn from it --------------------------------------------------------

def collect(cfg: StudyConfig, root: Path, tasks: dict) -> dict:
    """study.json's content: per configuration its flags, its planner's stability analysis (from
    `tasks`, the TaskConfig per configuration) and per seed its training record (samples, minutes,
    the walking bar's first pass) and every experiment's summary."""
    from footfall.controller.policy import read_checkpoint

    out = {"git_commit": git_commit(), "sim": cfg.sim, "iterations": cfg.iterations, "quick": cfg.quick,
           "configurations": {}, "training_min": 0.0, "evaluation_min": 0.0, "cpu": cpu_name()}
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
