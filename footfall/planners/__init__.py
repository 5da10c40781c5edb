"""Footstep planners behind one interface, and the one registry of them.

`PLANNERS` maps a planner's name to its class, its typed config and its walking-bar limit. The
training task (one config per planner, `--NAME.*` flags), `footfall train --planner`, `footfall
eval` (its `--NAME.*` overrides), the walking bar and the policy loader all read it, so a planner
registered here (or with `register_planner` before the command line is built) is trained,
evaluated and checked like the paper's two.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from .base import PlannerInput, StepPlanner
from .lipm import LIPMConfig, LIPMPlanner
from .ls import LinearStepPlanner, LSConfig


@dataclass(frozen=True)
class RegisteredPlanner:
    planner_class: type[StepPlanner]
    """Built as `planner_class(config)`; its `reading` is recorded with every policy trained on it."""
    config_class: type
    """A dataclass with `DOMAINS` (every field a flag, checked) and `for_robot(robot)` (the robot's
    values where a field is left None: robot/scaling.py)."""
    bar_velocity_mae_mps: float
    """The walking bar's per-step velocity MAE limit at 0.5 m/s for BRUCE (evaluation/walking_bar.py)."""
    training_defaults: dict = field(default_factory=dict)
    """Fields the training task sets away from the config's own defaults."""

    def training_config(self):
        """The config `footfall train` starts from."""
        return self.config_class(**self.training_defaults)


PLANNERS: dict[str, RegisteredPlanner] = {}


def register_planner(name: str, planner_class: type[StepPlanner], config_class: type, bar_velocity_mae_mps: float,
                     **training_defaults) -> None:
    """Add a planner under `name` (its flags are `--NAME.*`); a name already taken is a ValueError."""
    if name in PLANNERS:
        raise ValueError(f"a planner named {name!r} is registered already")
    if not dataclasses.is_dataclass(config_class) or not hasattr(config_class, "for_robot"):
        raise TypeError(f"planner {name!r}: its config must be a dataclass with for_robot(robot)")
    PLANNERS[name] = RegisteredPlanner(planner_class, config_class, bar_velocity_mae_mps, dict(training_defaults))


# The walking bar's velocity limits: LS 0.05 m/s, LIPM 0.10 m/s (the paper measured 0.0136 and 0.0767).
# LS trains with its Raibert-type regulator off, as every shipped LS policy: measured from the stance
# foot it amplifies a footstep undershoot (docs/notes/2026-12-12-raibert-regulator.md).
register_planner("ls", LinearStepPlanner, LSConfig, 0.05, regulator=False)
register_planner("lipm", LIPMPlanner, LIPMConfig, 0.10)


def registered(name: str) -> RegisteredPlanner:
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}; choose from {', '.join(PLANNERS)}")
    return PLANNERS[name]


def make_planner(name: str, cfg) -> StepPlanner:
    """Planner by name, of its config class's `cfg` filled for the robot (`cfg.for_robot(robot)`)."""
    entry = registered(name)
    if not isinstance(cfg, entry.config_class):
        raise TypeError(f"planner {name!r} takes a {entry.config_class.__name__}, got {type(cfg).__name__}")
    return entry.planner_class(cfg)


def planner_reading(name: str) -> str:
    """The interpretation a planner's code implements; a policy trained on another is refused."""
    return registered(name).planner_class.reading


def planner_config_class(name: str) -> type:
    """The typed config of a planner (LSConfig, LIPMConfig, ...)."""
    return registered(name).config_class


__all__ = [
    "planner_config_class",
    "planner_reading",
    "PLANNERS",
    "LIPMConfig",
    "LIPMPlanner",
    "LSConfig",
    "LinearStepPlanner",
    "PlannerInput",
    "RegisteredPlanner",
    "StepPlanner",
    "make_planner",
    "register_planner",
    "registered",
]
