"""Footstep planners: the paper's LS planner and the LIPM baseline, behind one interface."""

from __future__ import annotations

from .base import PlannerInput, StepPlanner
from .lipm import LIPMConfig, LIPMPlanner
from .ls import LinearStepPlanner, LSConfig

PLANNERS = ("ls", "lipm")

_REGISTRY = {"ls": (LinearStepPlanner, LSConfig), "lipm": (LIPMPlanner, LIPMConfig)}


def make_planner(name: str, cfg: LSConfig | LIPMConfig | None = None) -> StepPlanner:
    """Planner by name ("ls" or "lipm"); cfg defaults to the planner's config defaults."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown planner {name!r}; choose from ls, lipm")
    planner_cls, cfg_cls = _REGISTRY[name]
    if cfg is not None and not isinstance(cfg, cfg_cls):
        raise TypeError(f"planner {name!r} takes a {cfg_cls.__name__}, got {type(cfg).__name__}")
    return planner_cls(cfg)


def planner_reading(name: str) -> str:
    """The interpretation a planner's code implements; a policy trained on another is refused."""
    return _REGISTRY[name][0].reading


def planner_config_class(name: str) -> type:
    """The typed config of a planner: LSConfig or LIPMConfig."""
    return _REGISTRY[name][1]


__all__ = [
    "planner_config_class",
    "planner_reading",
    "PLANNERS",
    "LIPMConfig",
    "LIPMPlanner",
    "LSConfig",
    "LinearStepPlanner",
    "PlannerInput",
    "StepPlanner",
    "make_planner",
]
