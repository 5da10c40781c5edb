"""The report's entries: each a column of its tables (a policy, with LS's regulator switched on at
test time or not, and the experiments it runs), and the folder its files go to."""

from __future__ import annotations

import json
from pathlib import Path

from footfall.experiments import EXPERIMENTS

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
    for label, key, regulator, experiments in ENTRIES:
        for sim in SIMS:
            for name in experiments:
                path = Path(out) / dir_name(key, regulator, sim) / f"{name}.json"
                if path.is_file():
                    runs[(label, sim, name)] = json.loads(path.read_text())
    return runs
