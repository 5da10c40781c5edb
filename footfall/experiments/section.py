"""How an experiment appears in the report: its section, declared by the experiment's own module
(`report_section(cfg) -> Section`), so that the report is a loop over experiments. A row reads one
number from a run's summary; a cell shows it for one run, or the mean and 95 % interval over the
seeds of a study."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

# Student's t, two-sided 95 %, by degrees of freedom (1-30); beyond, the normal's 1.96.
_T95 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
        2.045, 2.042)


def protocol_line(cfg) -> str:
    """An experiment's protocol as one line: field = value, ..."""
    return ", ".join(f"{k} = {v}" for k, v in dataclasses.asdict(cfg).items())


def fmt(x, spec: str = ".4f") -> str:
    """A table cell: the number formatted, "-" when there is none."""
    return "-" if x is None else format(x, spec)


def mean_interval(values: Sequence[float]) -> tuple[float, float]:
    """(mean, half-width of its 95 % confidence interval) over seeds, Student's t; the half-width is
    nan for a single value, where there is no interval."""
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, math.nan
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    t = _T95[n - 2] if n - 1 <= len(_T95) else 1.96
    return mean, t * std / math.sqrt(n)


def lookup(items: list[dict], key: str, target: float, field: str):
    """items[i][field] for the item whose key equals target (a float from a protocol), else None."""
    return next((r.get(field) for r in items if abs(r[key] - target) < 1e-9), None)


@dataclass(frozen=True)
class Row:
    metric: str
    value: Callable[[dict], float | bool | None]
    """The number from one run's summary; None: the run has none."""
    spec: str = ".4f"
    """Format of the number; "yes/no" for a flag (several seeds: how many are true)."""
    paper: Callable[[dict], float | None] | None = None
    """The number from the module's PAPER figures for that planner; None: the paper gives none."""
    paper_spec: str | None = None
    better: str = ""
    """"lower" or "higher" when a reading may rank two configurations by this row; "": it does not."""

    def cell(self, summaries: Sequence[dict]) -> str:
        """One run's number, or over several seeds the mean +- the 95 % interval's half-width."""
        values = [v for v in (self.value(s) for s in summaries) if v is not None]
        if not values:
            return "-"
        if self.spec == "yes/no":
            return ("yes" if values[0] else "no") if len(values) == 1 else f"{sum(map(bool, values))}/{len(values)}"
        if len(values) == 1:
            return format(values[0], self.spec)
        mean, half = mean_interval([float(v) for v in values])
        return f"{format(mean, self.spec)} +- {format(half, self.spec)}"

    def paper_cell(self, figures: dict) -> str:
        return "-" if self.paper is None else fmt(self.paper(figures), self.paper_spec or self.spec)


@dataclass(frozen=True)
class Section:
    title: str
    rows: list[Row] = field(default_factory=list)
    note: str = ""
    """Markdown after the protocol line."""
    figures: str = "pair"
    """"pair": the experiment's figure for LIPM and LS in PyBullet; "every": every entry's in both
    simulators (motion tiles); "": none."""
    extra: str = ""
    """Markdown after the figures (a cross-entry figure the report draws)."""
