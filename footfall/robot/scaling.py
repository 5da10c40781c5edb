"""Froude scaling from BRUCE: the one rule by which every robot-dependent number that a robot's
description does not declare is derived (docs/robots.md, "Another robot's numbers").

Two walkers of different size walk alike at the same Froude number v^2 / (g L), L their leg length
(hip to sole at the nominal pose, `RobotSpec.leg_length_m`). BRUCE, the paper's robot, is the
reference: every default of footfall is BRUCE's. For a robot with legs r = L / L_BRUCE times as long
and m / m_BRUCE times as heavy, each default is BRUCE's taken as a quantity of its kind:

    length x r;  speed x sqrt(r);  time x sqrt(r);  rate (1/s) / sqrt(r);  mass x m / m_BRUCE;
    impulse x (m / m_BRUCE) sqrt(r) (a mass times a speed);  angles and ratios as they are;
    a height of the base: its hip's height above the ground scaled as a length, plus the robot's own
    height of the base above its hip (the part of a body above the hips is not a leg).

For BRUCE r = 1 and the mass ratio 1, and each rule returns BRUCE's number exactly.

A config field whose default is the robot's is declared with `scaled(BRUCE's value, KIND)` or
`described("attribute")` (a value of the robot description, itself declared or scaled): it is None
until `for_robot` fills it, so a value given (a flag, an argument) is never replaced.

A `robot` here is a `RobotSpec` (robot/spec.py), known by the attributes it reads: the description
takes its scale and its scaled values from this rule (`RobotSpec.scale`), not the other way round.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import operator
from dataclasses import dataclass

REFERENCE_ROBOT = "bruce"
"""The robot every default is of: the paper's."""

LENGTH, SPEED, TIME, RATE, MASS, IMPULSE, BASE_HEIGHT = ("length", "speed", "time", "rate", "mass", "impulse",
                                                         "base height")
KINDS = (LENGTH, SPEED, TIME, RATE, MASS, IMPULSE, BASE_HEIGHT)


@dataclass(frozen=True)
class Scale:
    """A robot against BRUCE: what each kind of quantity is multiplied by (module docstring)."""

    length_ratio: float = 1.0
    """r = L / L_BRUCE, L the leg length."""
    mass_ratio: float = 1.0
    """m / m_BRUCE."""
    height_offset_m: float = 0.0
    """The robot's base height above its hip less BRUCE's scaled by r: what a base height adds to
    its hip's scaled height (0 for BRUCE)."""

    @property
    def speed_ratio(self) -> float:
        return math.sqrt(self.length_ratio)

    def __call__(self, kind: str, value):
        """BRUCE's `value` (a number or a tuple of them) as this robot's quantity of `kind`."""
        if isinstance(value, tuple):
            return tuple(self(kind, v) for v in value)
        r = self.length_ratio
        if kind == LENGTH:
            return value * r
        if kind in (SPEED, TIME):
            return value * math.sqrt(r)
        if kind == RATE:
            return value / math.sqrt(r)
        if kind == MASS:
            return value * self.mass_ratio
        if kind == IMPULSE:
            return value * self.mass_ratio * math.sqrt(r)
        if kind == BASE_HEIGHT:
            return value * r + self.height_offset_m
        raise ValueError(f"unknown kind of quantity {kind!r}; one of {', '.join(KINDS)}")


@functools.lru_cache(maxsize=None)
def scale_between(robot, reference) -> Scale:
    """`robot` against `reference` (BRUCE), from their leg lengths (each hip read from its model) and masses."""
    if robot == reference:  # the same numbers as below, without building its model
        return Scale()
    r = robot.leg_length_m / reference.leg_length_m
    hip_z, ref_hip_z = robot.hip_m[0][2], reference.hip_m[0][2]  # the hip's z in the base frame: minus the base above it
    return Scale(r, robot.total_mass_kg / reference.total_mass_kg, r * ref_hip_z - hip_z)


def scaled(reference, kind: str):
    """A config field whose default is BRUCE's `reference` scaled to the robot as a `kind`."""
    if kind not in KINDS:
        raise ValueError(f"unknown kind of quantity {kind!r}; one of {', '.join(KINDS)}")
    return dataclasses.field(default=None, metadata={"scaled": (reference, kind)})


def described(attribute: str):
    """A config field whose default is the robot description's `attribute` (dotted: "steps.l_max_m")."""
    return dataclasses.field(default=None, metadata={"described": attribute})


def scaled_values(config_class: type, robot, values: dict) -> dict:
    """`values` for fields of `config_class` given in BRUCE's numbers, each scaled to the robot as
    its field's kind (a field without one as it is)."""
    kinds = {f.name: f.metadata["scaled"][1] for f in dataclasses.fields(config_class) if "scaled" in f.metadata}
    return {k: robot.scale(kinds[k], v) if k in kinds else v for k, v in values.items()}


def for_robot(cfg, robot):
    """`cfg` (a config dataclass) with each field left None that has a robot's default filled in,
    in nested configs too; a field given keeps its value. The scale is built only when a field
    needs it."""
    changes = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if value is None and "scaled" in f.metadata:
            reference, kind = f.metadata["scaled"]
            changes[f.name] = robot.scale(kind, reference)
        elif value is None and "described" in f.metadata:
            changes[f.name] = operator.attrgetter(f.metadata["described"])(robot)
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            inner = for_robot(value, robot)
            if inner is not value:
                changes[f.name] = inner
    return dataclasses.replace(cfg, **changes) if changes else cfg


class FromRobot:
    """A config dataclass whose fields left None are the robot's: `for_robot` fills them in."""

    def for_robot(self, robot):
        """These settings with the robot's values where none is given."""
        return for_robot(self, robot)


def unresolved(cfg, prefix: str = "") -> list[str]:
    """The fields of `cfg` (nested ones dotted) still left to the robot: None where it has a robot's default."""
    out = []
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if value is None and ("scaled" in f.metadata or "described" in f.metadata):
            out.append(prefix + f.name)
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            out += unresolved(value, f"{prefix}{f.name}.")
    return out


def require_resolved(cfg) -> None:
    """A ValueError naming the first field of `cfg` that is still the robot's: a planner or a
    controller runs on a config filled for its robot (`for_robot`), never on BRUCE's by accident."""
    missing = unresolved(cfg)
    if missing:
        raise ValueError(f"{type(cfg).__name__}.{missing[0]} is the robot's: fill it with for_robot(robot) first")
