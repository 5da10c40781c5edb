"""A study's configurations (named `footfall train` flags, checked as `footfall train` parses them)
and its settings."""

from __future__ import annotations

import argparse
import dataclasses
import shlex
from dataclasses import dataclass
from pathlib import Path

from footfall.errors import FootfallError, UsageError
from footfall.experiments import protocol_for
from footfall.robot.spec import RobotSpec, load_robot
from footfall.training.ppo_config import PPOConfig

# name -> `footfall train` flags (the planner among them); `--define NAME=FLAGS` adds more.
CONFIGURATIONS = {
    # as the paper runs them: LS with its Raibert-type regulator (the paper's gains, LSConfig's
    # defaults, within its kp_max_steps cap), neither planner closing a position loop at a zero command
    "ls_paper": "--planner ls --ls.regulator true --ls.hold-position false",
    "lipm_paper": "--planner lipm --lipm.hold-position false",
    "ls": "--planner ls",
    "lipm": "--planner lipm",
    "ls_regulator": "--planner ls --ls.regulator true",
    "ls_regulator_hip": "--planner ls --ls.regulator true --ls.regulator-reading hip",
    "ls_regulator_com": "--planner ls --ls.regulator true --ls.regulator-reading com",
}
# the paper's pair as it runs them, today's pair, and today's LS with its regulator on
DEFAULT_CONFIGURATIONS = ("ls_paper", "lipm_paper", "ls", "lipm", "ls_regulator")
NUMERIC_EXPERIMENTS = ("velocity", "steps", "duration", "cot", "push", "rough", "gaps")


@dataclass
class StudyConfig:
    configurations: dict[str, str] = dataclasses.field(
        default_factory=lambda: {k: CONFIGURATIONS[k] for k in DEFAULT_CONFIGURATIONS})
    seed_ids: tuple[int, ...] = tuple(range(10))
    """The seeds of every configuration: ten, the field's practice for claims between RL methods
    (Henderson et al. 2018; Agarwal et al. 2021)."""
    iterations: int = PPOConfig.max_iterations
    """PPO iterations per run, the same budget for every configuration: `footfall train`'s default
    (24,576 samples each at the default 1024 environments x 24 steps)."""
    evaluate_at: tuple[int, ...] = ()
    """Earlier budgets at which every run is evaluated too, on its way to `iterations`."""
    continue_from: Path | None = None
    """A study whose runs (same configurations and seeds) this one continues: their training
    state is copied in, and their evaluations count at their own budget."""
    keep_training_state: bool = False
    """Finished runs keep their critic and optimiser, to go on later (a larger --iterations, or
    another study's --continue-from); by default a finished run keeps its policy alone."""
    sim: str = "pybullet"
    experiments: tuple[str, ...] = NUMERIC_EXPERIMENTS
    quick: bool = False
    parallel: int = 1
    """Training runs at once, the cores shared out among them."""
    workers: int | None = None
    """Evaluation worker processes (default: every core)."""

    @property
    def seeds(self) -> int:
        return len(self.seed_ids)

    @property
    def budgets(self) -> tuple[int, ...]:
        """Every budget evaluated, the last one the study's `iterations`."""
        return tuple(sorted(set(self.evaluate_at) | {self.iterations}))


def check_budgets(cfg: StudyConfig) -> None:
    """--evaluate-at: budgets below --iterations (the last budget, always evaluated), each given once."""
    for k, b in enumerate(cfg.evaluate_at):
        if not 0 < b < cfg.iterations:
            raise UsageError(f"--evaluate-at {b}: must be above 0 and below --iterations {cfg.iterations}, "
                             "which is always evaluated")
        if b in cfg.evaluate_at[:k]:
            raise UsageError(f"--evaluate-at {b}: given twice")


def run_dir(root: Path, name: str, seed: int) -> Path:
    return root / name / f"seed_{seed}"


def budget_dir(root: Path, name: str, seed: int, iterations: int, final: int) -> Path:
    """Where a run's policy at a budget is evaluated: the run directory at the study's last budget,
    its `iteration_B` folder (the policy as it was at B) at an earlier one."""
    d = run_dir(root, name, seed)
    return d if iterations == final else d / f"iteration_{iterations}"


def parse_definition(text: str) -> tuple[str, str]:
    """'NAME=FLAGS' -> (NAME, FLAGS); the name becomes a folder, so letters, digits, '_' and '-'."""
    name, sep, flags = text.partition("=")
    if not sep or not name or not all(c.isalnum() or c in "_-" for c in name):
        raise UsageError(f"--define {text!r}: expected NAME=FLAGS, e.g. ls_kp=\"--planner ls --ls.kp 0.5 0.5\"")
    return name, flags.strip()


# Flags the study sets itself for every run.
_STUDY_FLAGS = ("--seed", "--iterations", "--run-dir", "--num-threads", "--resume", "--init-from", "--procs",
                "--ppo.mixed-precision")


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


def study_robot(cfg: StudyConfig) -> RobotSpec:
    """The robot the study's configurations train (`--robot`, default BRUCE): one, as its tables
    compare configurations on one robot."""
    robots = {check_definition(name, flags).robot for name, flags in cfg.configurations.items()}
    if len(robots) > 1:
        raise UsageError(f"the configurations train {len(robots)} robots ({', '.join(sorted(robots))}): "
                         f"a study compares configurations of one robot")
    return load_robot(robots.pop() if robots else "bruce")


def experiment_config(cfg: StudyConfig, name: str, robot: RobotSpec):
    """Experiment `name`'s protocol in this study for its robot (the QUICK one with --quick)."""
    return protocol_for(name, robot, quick=cfg.quick)


def config_from_data(data: dict) -> StudyConfig:
    """The StudyConfig a study.json was written with, as far as its tables need it."""
    seeds = [s for c in data["configurations"].values() for s in c["seeds"].values()]
    ran = {exp for s in seeds for exp in s["summaries"]}
    seed_ids = sorted({int(k) for c in data["configurations"].values() for k in c["seeds"]})
    return StudyConfig(configurations={name: c["flags"] for name, c in data["configurations"].items()},
                       seed_ids=tuple(seed_ids), iterations=data["iterations"],
                       evaluate_at=tuple(b for b in data.get("budgets", ()) if b != data["iterations"]), sim=data["sim"],
                       experiments=tuple(e for e in NUMERIC_EXPERIMENTS if e in ran), quick=data["quick"])
