"""Policies shipped with footfall: `footfall/policies/<planner>/policy.pt` (weights, normaliser and
metadata in one checkpoint file; see footfall.controller.policy)."""

from __future__ import annotations

from pathlib import Path

from footfall.errors import PolicyError

BRUCE_POLICIES = ("ls", "lipm", "ls_regulator", "ls_rough", "ls_gaps", "ls_robust", "ls_plans")
"""The paper's pair; LS fine-tuned with its Raibert-type regulator switched on, on rough ground,
on gap courses, with growing pushes on rough ground, and on footstep plans with turning (the last
four beyond the paper), for the report's comparisons."""
ROBOT_PAIRS: dict[str, dict[str, str]] = {
    "berkeley_humanoid": {"ls": "berkeley_humanoid_ls", "lipm": "berkeley_humanoid_lipm"}}
"""Another robot's pair, {robot: {planner: policy}}, each trained from scratch with the defaults."""
PAPER_PAIR = {"ls": "ls", "lipm": "lipm"}
"""BRUCE's pair, the paper's."""
SHIPPED = BRUCE_POLICIES + tuple(name for pair in ROBOT_PAIRS.values() for name in pair.values())
_DIR = Path(__file__).parent


def resolve(name_or_path: str) -> Path:
    """A shipped policy's file by planner name, or the path given."""
    if name_or_path in SHIPPED:
        path = _DIR / name_or_path / "policy.pt"
        if not path.is_file():
            raise PolicyError(f"no shipped {name_or_path!r} policy in this checkout; train one with "
                              f"`footfall train` and pass its checkpoint")
        return path
    return Path(name_or_path)


def pair_of(robot: str) -> dict[str, str]:
    """The robot's shipped policies trained from scratch, {planner: policy}; {} for a robot with none."""
    return PAPER_PAIR if robot == "bruce" else ROBOT_PAIRS.get(robot, {})
