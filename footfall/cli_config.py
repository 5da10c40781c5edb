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
        kwargs: dict = {"dest": _dest(prefix, f.name), "default": None, "metavar": "X"}
        if isinstance(value, bool):
            kwargs.update(type=parse_bool, metavar="BOOL")
        elif isinstance(value, tuple):
            inner = typing.get_args(hint)[0] if typing.get_args(hint) else float
            inner = finite if inner is float else inner
            fixed = Ellipsis not in typing.get_args(hint)
            kwargs.update(type=inner, nargs=len(value) if fixed else "+", metavar=("X",) * len(value) if fixed else "X")
        elif value is None:  # "the robot's": the field's own type is the one beside None
            inner = next(t for t in typing.get_args(hint) if t is not type(None))
            kwargs.update(type=finite if inner is float else inner)
        else:
            kwargs.update(type=finite if isinstance(value, float) else type(value))
        shown = " ".join(map(str, value)) if isinstance(value, tuple) else value
        if value is None or value == ():
            shown = "the robot description's"
        text = default_text or f"default: {shown}"
        parser.add_argument(flag_name(prefix, f.name), help=f"{notes[f.name]}; {text}" if f.name in notes else text,
                            **kwargs)


def given_fields(args: argparse.Namespace, cfg, prefix: str = "") -> dict:
    """The (flat) fields of cfg given on the command line, name -> value."""
    out = {}
    for f in dataclasses.fields(cfg):
        given = getattr(args, _dest(prefix, f.name), None)
        if given is not None:
            out[f.name] = tuple(given) if isinstance(getattr(cfg, f.name), tuple) else given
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
            changes[f.name] = tuple(given) if isinstance(value, tuple) else given
    return dataclasses.replace(cfg, **changes)
