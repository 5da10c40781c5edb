"""Expose every field of a (nested) config dataclass as a command-line flag.

`add_fields(parser, TaskConfig(), prefix="")` adds `--num-envs`, `--rewards.contact-schedule`,
`--randomization.friction LO HI`, ...; `apply_fields(args, cfg)` returns the config with the
given flags replaced. Nested dataclasses get a dotted prefix; tuples take several values. A dict
of configs (TaskConfig.planners) gives each its key as the prefix: `--ls.hold-position`.
"""

from __future__ import annotations

import argparse
import dataclasses
import typing

from footfall.validation import finite, flag_name


def _dest(prefix: str, name: str) -> str:
    return "cfg__" + (prefix + name).replace(".", "__")


def parse_bool(text: str) -> bool:
    if text.lower() in ("1", "true", "yes", "on"):
        return True
    if text.lower() in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def add_fields(parser: argparse.ArgumentParser, cfg, prefix: str = "", skip: tuple[str, ...] = (),
               default_text: str | None = None) -> None:
    """default_text replaces each flag's "default: <value>" help (e.g. for overrides of a policy's own);
    a config's `HELP` ClassVar, field name to text, goes before it (a bound and its reason)."""
    hints = typing.get_type_hints(type(cfg))
    notes = getattr(type(cfg), "HELP", {})
    for f in dataclasses.fields(cfg):
        if f.name in skip:
            continue
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value):
            add_fields(parser, value, prefix + f.name + ".", default_text=default_text)
            continue
        if isinstance(value, dict):
            for key, inner in value.items():
                add_fields(parser, inner, prefix + key + ".", default_text=default_text)
            continue
        hint = hints[f.name]
        if value is None:  # the robot's: the field's own type is the one beside None
            hint = next(t for t in typing.get_args(hint) if t is not type(None))
        kwargs: dict = {"dest": _dest(prefix, f.name), "default": None, "metavar": "X"}
        if isinstance(value, bool):
            kwargs.update(type=parse_bool, metavar="BOOL")
        elif typing.get_origin(hint) is tuple or isinstance(value, tuple):
            args = typing.get_args(hint)
            inner = args[0] if args else float
            inner = finite if inner is float else inner
            size = len(args) if value is None else len(value)
            fixed = Ellipsis not in args
            kwargs.update(type=inner, nargs=size if fixed else "+", metavar=("X",) * size if fixed else "X")
        else:
            kind = hint if value is None else type(value)
            kwargs.update(type=finite if kind is float else kind)
        shown = " ".join(map(str, value)) if isinstance(value, tuple) else value
        if value is None or value == ():
            shown = _robot_default(f)
        text = default_text or f"default: {shown}"
        parser.add_argument(flag_name(prefix, f.name), help=f"{notes[f.name]}; {text}" if f.name in notes else text,
                            **kwargs)


def _robot_default(f: dataclasses.Field) -> str:
    """How the help states a default that is the robot's (robot/scaling.py's `scaled` and `described`)."""
    if "scaled" in f.metadata:
        reference, kind = f.metadata["scaled"]
        shown = " ".join(map(str, reference)) if isinstance(reference, tuple) else reference
        return f"{shown} for BRUCE, scaled as a {kind} for another robot (docs/robots.md)"
    if "described" in f.metadata:
        return f"the robot description's {f.metadata['described']}"
    return "the robot description's"


def _value(given):
    """An argparse value as a config holds it: several values as a tuple."""
    return tuple(given) if isinstance(given, list) else given


def given_fields(args: argparse.Namespace, cfg, prefix: str = "") -> dict:
    """The (flat) fields of cfg given on the command line, name -> value."""
    out = {}
    for f in dataclasses.fields(cfg):
        given = getattr(args, _dest(prefix, f.name), None)
        if given is not None:
            out[f.name] = _value(given)
    return out


def apply_fields(args: argparse.Namespace, cfg, prefix: str = ""):
    changes = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value):
            changes[f.name] = apply_fields(args, value, prefix + f.name + ".")
            continue
        if isinstance(value, dict):
            changes[f.name] = {key: apply_fields(args, inner, prefix + key + ".") for key, inner in value.items()}
            continue
        given = getattr(args, _dest(prefix, f.name), None)
        if given is not None:
            changes[f.name] = _value(given)
    return dataclasses.replace(cfg, **changes)
