"""The report's entries: each a column of its tables (a policy, with LS's regulator switched on at
test time or not, the experiments it runs and its robot), and the folder its files go to."""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

from footfall.experiments import BEYOND_PAPER, EXPERIMENTS
from footfall.policies import ROBOT_PAIRS
from footfall.robot.scaling import REFERENCE_ROBOT

class Entry(NamedTuple):
    """A column of the report's tables."""

    label: str  # its name in the text
    policy: str  # the shipped policy it runs by default, and its folder's name
    regulator: bool  # LS's regulator switched on at test time
    experiments: tuple[str, ...]
    robot: str = REFERENCE_ROBOT


# LIPM runs none of BEYOND_PAPER: it plans no turns, and `turn` refuses a LIPM policy. `turn` runs its
# defaults, ls_plans' trained -1.5 to 1.5 rad/s (shaded in its figure), all but 0 beyond ls's
PAPER_ENTRIES = (
    Entry("LIPM", "lipm", False, tuple(EXPERIMENTS)),
    Entry("LS", "ls", False, tuple(EXPERIMENTS) + BEYOND_PAPER),
    Entry("LS + regulator", "ls", True, ("velocity", "steps", "duration")),
    Entry("LS trained with regulator", "ls_regulator", False, ("velocity", "steps", "duration")),
    Entry("LS trained on rough ground", "ls_rough", False, ("velocity", "rough")),
    Entry("LS trained on gap courses", "ls_gaps", False, ("velocity", "gaps")),
    Entry("LS trained with pushes on rough ground", "ls_robust", False, ("velocity", "steps", "push", "rough")),
    Entry("LS trained on footstep plans", "ls_plans", False, ("velocity", "steps") + BEYOND_PAPER),
)
"""BRUCE's columns: the paper's pair, the LS comparisons, and LS and the policy fine-tuned on
footstep plans with turning on the experiments beyond the paper."""

ROBOT_EXPERIMENTS = ("velocity", "steps", "duration", "cot", "push")
"""What another robot's pair runs: the paper's flat-ground experiments, in the robot's scaled protocols."""

ROBOT_ENTRIES = tuple(Entry(f"{robot} {planner.upper()}", policy, False, ROBOT_EXPERIMENTS, robot)
                      for robot, pair in ROBOT_PAIRS.items() for planner, policy in sorted(pair.items()))
"""Each other robot's shipped pair: a section of the report per robot."""

ENTRIES = PAPER_ENTRIES + ROBOT_ENTRIES


def robots_of(entries=ENTRIES) -> tuple[str, ...]:
    """The robots of the entries, BRUCE first."""
    return tuple(dict.fromkeys(e.robot for e in entries))


def of_robot(robot: str, entries=ENTRIES) -> tuple[Entry, ...]:
    return tuple(e for e in entries if e.robot == robot)


SIMS = ("pybullet", "mujoco")
SIM_NAMES = {"pybullet": "PyBullet", "mujoco": "MuJoCo"}


def dir_name(policy: str, regulator: bool, sim: str) -> str:
    """An entry's folder in the report, per simulator."""
    return f"{policy}{'_test_regulator' if regulator else ''}_{sim}"


def column(policy: str, regulator: bool) -> str:
    """An entry's short name, its column in the tables."""
    return f"{policy}{' + regulator' if regulator else ''}"


def figure(key: str, regulator: bool, sim: str, name: str) -> str:
    """An entry's figure of one experiment, relative to the report's README."""
    return f"{dir_name(key, regulator, sim)}/{name}.png"


def read_runs(out: Path) -> dict[tuple[str, str, str], dict]:
    """Every experiment JSON in the report folder out, finished or not, keyed (label, sim, experiment)."""
    runs = {}
    for label, key, regulator, experiments, _ in ENTRIES:
        for sim in SIMS:
            for name in experiments:
                path = Path(out) / dir_name(key, regulator, sim) / f"{name}.json"
                if path.is_file():
                    runs[(label, sim, name)] = json.loads(path.read_text())
    return runs
