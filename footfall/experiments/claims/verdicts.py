"""Each of the paper's claims against a study's pairs of configurations.

A claim is a row of an experiment's report section (footfall.experiments.section.Row) and the
paper's figures for LS and LIPM from the experiment module's PAPER. The paper's direction is read
off its two figures and the row's `better`. Per pair the verdict is:

- "holds": the two 95 % intervals separate in the paper's direction;
- "reversed": they separate the other way;
- "does not hold": they overlap where the paper claims a difference (no difference found), or,
  where the paper gives both planners the same figure (no falls), an interval excludes it;
- "not comparable", and why: the paper gives no figure for one planner, the study did not run the
  experiment or ran its quick protocol, fewer than two seeds have the number, or every seed gave
  the same number (no interval).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from footfall.experiments import EXPERIMENTS
from footfall.experiments.section import COUNT, Row
from footfall.experiments.study.comparison import StudySection, sections
from footfall.experiments.study.config import config_from_data

HOLDS, REVERSED, DOES_NOT_HOLD, NOT_COMPARABLE = "holds", "reversed", "does not hold", "not comparable"
SAME = "same"
"""The paper's direction where it gives both planners one figure."""

# (LS configuration, LIPM configuration, what the pair is)
PAIRS = (
    ("ls_paper", "lipm_paper", "as the paper runs them"),
    ("ls", "lipm", "the defaults"),
)


@dataclass(frozen=True)
class Claim:
    key: str
    name: str
    """Short, for the summary."""
    text: str
    """What the paper reports, for the table."""
    experiment: str
    metric: str
    """The row of the experiment's report section (`Row.metric`); a prefix where the protocol
    names it (the assumed winding resistance): the first row with a paper figure that starts so."""
    ratio: str = ""
    """Where the paper states LS's figure only as a multiple of LIPM's: its key in PAPER["ls"]."""


CLAIMS = (
    Claim("velocity_mae", "velocity MAE", "velocity MAE at 0.5 m/s [m/s] (table 2)", "velocity", "MAE [m/s]"),
    Claim("velocity_std", "velocity std", "velocity standard deviation at 0.5 m/s [m/s] (table 2)", "velocity",
          "std [m/s]"),
    Claim("footstep_error", "footstep error", "footstep error at 0.6 m/s [m] (table 3)", "steps", "footstep MAE [m]"),
    Claim("duration_falls", "step-duration range", "walks T_d = 0.20-0.40 s without a fall: falls", "duration",
          "falls"),
    Claim("cot_mechanical", "mechanical CoT", "mechanical cost of transport E / (m g d) (table 4)", "cot",
          "mechanical E / (m g d)"),
    Claim("cot_electrical", "electrical CoT", "electrical cost of transport E / (m g d) (table 4)", "cot",
          "electrical E / (m g d)"),
    Claim("push_7", "push at 7 N s", "push recovery at 7 N s (table 5)", "push", "success at 7 N s"),
    Claim("push_5", "push at 5 N s", "push recovery at 5 N s (table 5)", "push", "success at 5 N s"),
    Claim("rough_blind", "blind rough ground", "blind rough-ground success (figure 7)", "rough", "mean success",
          ratio="mean_success_ratio_to_lipm"),
    Claim("gap_width", "gap width", "widest gap crossed with the height map [m] (figure 8)", "gaps",
          "widest crossed in half the trials, map [m]"),
)

# claim key -> the note under docs/notes/ that diagnoses why it does not hold (linked from the table)
_NOTE = "docs/notes/2026-12-22-claims-diagnoses.md"
DIAGNOSES: dict[str, str] = {
    "velocity_mae": f"{_NOTE}#velocity-mae",
    "velocity_std": f"{_NOTE}#velocity-standard-deviation",
    "footstep_error": f"{_NOTE}#footstep-error",
    "cot_mechanical": f"{_NOTE}#cost-of-transport",
    "cot_electrical": f"{_NOTE}#cost-of-transport",
    "push_7": f"{_NOTE}#push-recovery",
    "push_5": f"{_NOTE}#push-recovery",
    "rough_blind": f"{_NOTE}#blind-rough-ground",
}


@dataclass(frozen=True)
class Verdict:
    word: str
    why: str = ""

    def __str__(self) -> str:
        return f"{self.word}: {self.why}" if self.why else self.word


@dataclass(frozen=True)
class PairResult:
    ls: str
    lipm: str
    """The pair's cells: estimate and 95 % interval over the seeds."""
    verdict: Verdict


@dataclass(frozen=True)
class ClaimResult:
    claim: Claim
    paper_ls: str
    paper_lipm: str
    pairs: dict[str, PairResult]
    """By the pair's description (PAIRS), for the pairs the study has."""


def pairs_in(data: dict) -> list[tuple[str, str, str]]:
    """The PAIRS whose two configurations the study has."""
    return [p for p in PAIRS if p[0] in data["configurations"] and p[1] in data["configurations"]]


def claim_row(claim: Claim, section: StudySection) -> Row:
    rows = [r for r in section.rows if r.metric == claim.metric]
    rows = rows or [r for r in section.rows if r.metric.startswith(claim.metric) and r.paper is not None]
    if not rows:
        raise KeyError(f"claim {claim.key!r}: no row {claim.metric!r} in {section.title!r}")
    return rows[0]


def _paper(claim: Claim, row: Row, paper: dict[str, dict]) -> tuple[str, str, str | None]:
    """The paper's LS and LIPM cells and the direction it claims ("ls", "lipm", SAME; None where
    it gives no figure for one planner)."""
    spec = row.paper_spec or row.spec
    if claim.ratio:
        ratio = paper["ls"].get(claim.ratio)
        if ratio is None:
            return "-", "-", None
        return f"about {ratio:g}x LIPM's", "-", "ls" if (ratio > 1) == (row.better == "higher") else "lipm"
    ls, lipm = (None if row.paper is None else row.paper(paper.get(p, {})) for p in ("ls", "lipm"))
    cells = tuple("-" if v is None else format(v, spec) for v in (ls, lipm))
    if ls is None or lipm is None:
        return *cells, None
    if ls == lipm:
        return *cells, SAME
    return *cells, "ls" if (ls < lipm) == (row.better == "lower") else "lipm"


def _missing(claim: Claim, paper_cells: tuple[str, str], direction: str | None, cfg) -> str:
    """Why the claim cannot be put to any pair of this study ("" where it can)."""
    if direction is None:
        lacking = [p for p, cell in zip(("LS", "LIPM"), paper_cells) if cell == "-"]
        return f"the paper gives no {' and no '.join(lacking)} figure"
    if claim.experiment not in cfg.experiments:
        return f"the study did not run {claim.experiment}"
    if cfg.quick:
        return "the study ran the quick protocols, not the paper's"
    return ""


def _verdict(row: Row, direction: str, paper_value, names: tuple[str, str], per: dict[str, list[dict]]) -> Verdict:
    """One pair's verdict on one claim (module docstring)."""
    intervals = {name: row.interval(per[name]) for name in names}
    for name, interval in intervals.items():
        if interval is None:
            return Verdict(NOT_COMPARABLE, f"fewer than two seeds of {name} have the number")
        if not interval.spread:
            return Verdict(NOT_COMPARABLE, f"every seed of {name} gave the same number: no interval")
    if direction == SAME:
        # a count of events is compared on its interval's scale, a rate: the paper's zero stays zero
        value = 0.0 if row.domain == COUNT and paper_value == 0 else None if row.domain == COUNT else paper_value
        if value is None:
            return Verdict(NOT_COMPARABLE, "the paper's count is out of trials it does not give")
        outside = [n for n, i in intervals.items() if not i.low - 1e-9 <= value <= i.high + 1e-9]
        if outside:
            return Verdict(DOES_NOT_HOLD, f"the interval of {' and of '.join(outside)} excludes the paper's "
                                          f"{paper_value:g}")
        return Verdict(HOLDS)
    ls, lipm = (intervals[n] for n in names)
    above = ls.separates(lipm)
    sign = -above if row.better == "lower" else above  # +1: LS better
    if sign == 0:
        return Verdict(DOES_NOT_HOLD, "no difference found")
    return Verdict(HOLDS if (sign > 0) == (direction == "ls") else REVERSED)


def claims(data: dict) -> list[ClaimResult]:
    """Every claim of CLAIMS put to every pair of PAIRS the study in `data` (a study.json's
    content) has."""
    cfg = config_from_data(data)
    experiments = tuple(dict.fromkeys(c.experiment for c in CLAIMS))
    by_experiment = {sec.experiment: sec
                     for sec in sections(dataclasses.replace(cfg, experiments=experiments), data)}
    out = []
    for claim in CLAIMS:
        section = by_experiment[claim.experiment]
        row = claim_row(claim, section)
        paper = EXPERIMENTS[claim.experiment].PAPER
        paper_ls, paper_lipm, direction = _paper(claim, row, paper)
        why = _missing(claim, (paper_ls, paper_lipm), direction, cfg)
        pairs = {}
        for ls, lipm, what in pairs_in(data):
            verdict = (Verdict(NOT_COMPARABLE, why) if why else
                       _verdict(row, direction, row.paper(paper["ls"]) if row.paper else None, (ls, lipm),
                                section.per_config))
            pairs[what] = PairResult(row.cell(section.per_config[ls]), row.cell(section.per_config[lipm]), verdict)
        out.append(ClaimResult(claim, paper_ls, paper_lipm, pairs))
    return out
