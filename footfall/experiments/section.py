"""How an experiment appears in the report: its section, declared by the experiment's own module
(`report_section(cfg) -> Section`), so that the report is a loop over experiments."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable


def fmt(x, spec: str = ".4f") -> str:
    """A table cell: the number formatted, "-" when there is none."""
    return "-" if x is None else format(x, spec)


@dataclass(frozen=True)
class Row:
    metric: str
    ours: Callable[[dict], str]
    """The cell from one run's summary."""
    paper: Callable[[dict], str] | None = None
    """The cell from the module's PAPER figures for that planner; None: the paper gives none."""


@dataclass(frozen=True)
class Section:
    title: str
    rows: list[Row] = field(default_factory=list)
    columns: tuple[str, ...] = ("LIPM", "LS")
    """Report entries shown (report.ENTRIES labels), each in both simulators."""
    note: str = ""
    """Markdown after the protocol line."""
    figures: str = "pair"
    """"pair": the experiment's figure for LIPM and LS in PyBullet; "every": every entry's in both
    simulators (motion tiles); "": none."""
    extra: str = ""
    """Markdown after the figures (a cross-entry figure the report draws)."""
