"""Each of the paper's claims against a study's pairs of configurations.

A claim is a row of an experiment's report section (footfall.experiments.section.Row) and the
paper's figures for LS and LIPM from the experiment module's PAPER. Per pair, LS's seeds are tested
against LIPM's (Row.compare; footfall.experiments.statistics): the ratio LS / LIPM of positive
quantities, Welch's t on the per-seed logarithms, or the difference LS - LIPM of rates, Welch's t
on the per-seed rates; each with its unadjusted 95 % interval and p value. Holm's correction
adjusts the p values over the claims the pair tests. The verdict:

- "holds" / "reversed": the Holm-adjusted p is below 0.05 (so the interval excludes no
  difference), in the direction of the paper's figures / the other;
- "equivalent": not that, and the interval lies inside the margin of no practical difference, a
  ratio within 0.8-1.25 or a difference of rates within +-0.05;
- "undecided at n seeds": neither; it says how many seeds per configuration the seeds' pooled
  spread would need to find the paper's own effect with 80 % power in a two-sided test at alpha
  0.05 / m, m the claims in Holm's family, so that it is found after Holm's correction whatever the
  other claims' p values (statistics.seeds_needed; the effect is the log of the paper's
  ratio LS / LIPM, or its difference of rates; where the paper gives LS's rate only as a multiple
  of LIPM's, the difference that multiple makes at our LIPM's rate);
- where the paper gives both planners the same figure (no falls) it claims no difference but a
  figure: "holds" where neither configuration's own 95 % interval excludes it, "does not hold"
  where one does; no test of LS against LIPM, so outside Holm's family;
- "not comparable", and why: the paper gives no figure for one planner, the study did not run the
  experiment or ran its quick protocol, or the seeds give no test (statistics.NoTest).

Holm holds the chance of any wrong "holds" or "reversed" among a pair's tested claims to 5 % (the
family-wise error rate). "equivalent" is each claim's own two one-sided tests at 2.5 % (its 95 %
interval inside the margin), not adjusted.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from footfall.experiments import EXPERIMENTS
from footfall.experiments.section import COUNT, POSITIVE, Row
from footfall.experiments.statistics import WELCH_LOG, Difference, NoTest, holm, p_text, seeds_needed
from footfall.experiments.study.comparison import StudySection, sections
from footfall.experiments.study.config import config_from_data

HOLDS, REVERSED, EQUIVALENT, UNDECIDED = "holds", "reversed", "equivalent", "undecided"
DOES_NOT_HOLD, NOT_COMPARABLE = "does not hold", "not comparable"
WORDS = (HOLDS, REVERSED, EQUIVALENT, UNDECIDED, DOES_NOT_HOLD, NOT_COMPARABLE)
ALPHA = 0.05
RATIO_MARGIN = 1.25
"""Equivalent: a ratio within 1 / 1.25 = 0.8 and 1.25."""
RATE_MARGIN = 0.05
"""Equivalent: a difference of rates within +-0.05."""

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
    seeds: str = ""
    """Where UNDECIDED: the seeds per configuration it is undecided at ("3", or "10 and 3")."""

    @property
    def heading(self) -> str:
        return f"{self.word} at {self.seeds} seeds" if self.seeds else self.word

    def __str__(self) -> str:
        return f"{self.heading}: {self.why}" if self.why else self.heading


@dataclass(frozen=True)
class PairResult:
    ls: str
    lipm: str
    """The pair's cells: estimate and 95 % interval over the seeds."""
    test: str
    """LS against LIPM: the ratio or difference, its 95 % interval, p and Holm-adjusted p; "-" untested."""
    verdict: Verdict
    paper_inside: tuple[bool | None, bool | None] = (None, None)
    """For LS and for LIPM: whether the paper's own figure lies in our configuration's 95 % interval
    over the seeds; None where the paper gives no figure of its own or we have no interval."""


@dataclass(frozen=True)
class ClaimResult:
    claim: Claim
    paper_ls: str
    paper_lipm: str
    pairs: dict[str, PairResult]
    """By the pair's description (PAIRS), for the pairs the study has."""


class Figures(NamedTuple):
    """The paper's numbers for a claim."""
    ls: float
    lipm: float | None
    """None: the paper gives LS's figure only as a multiple (`ls`) of LIPM's."""


def pairs_in(data: dict) -> list[tuple[str, str, str]]:
    """The PAIRS whose two configurations the study has."""
    return [p for p in PAIRS if p[0] in data["configurations"] and p[1] in data["configurations"]]


def claim_row(claim: Claim, section: StudySection) -> Row:
    rows = [r for r in section.rows if r.metric == claim.metric]
    rows = rows or [r for r in section.rows if r.metric.startswith(claim.metric) and r.paper is not None]
    if not rows:
        raise KeyError(f"claim {claim.key!r}: no row {claim.metric!r} in {section.title!r}")
    return rows[0]


def _paper(claim: Claim, row: Row, paper: dict[str, dict]) -> tuple[str, str, Figures | None]:
    """The paper's LS and LIPM cells and its figures (None where it gives none for a planner)."""
    if claim.ratio:
        ratio = paper["ls"].get(claim.ratio)
        return ("-", "-", None) if ratio is None else (f"about {ratio:g}x LIPM's", "-", Figures(ratio, None))
    ls, lipm = (None if row.paper is None else row.paper(paper.get(p, {})) for p in ("ls", "lipm"))
    cells = tuple("-" if v is None else format(v, row.paper_spec or row.spec) for v in (ls, lipm))
    return *cells, None if ls is None or lipm is None else Figures(ls, lipm)


def _missing(claim: Claim, row: Row, paper_cells: tuple[str, str], figures: Figures | None, cfg) -> str:
    """Why the claim cannot be put to any pair of this study ("" where it can)."""
    if figures is None:
        lacking = [p for p, cell in zip(("LS", "LIPM"), paper_cells) if cell == "-"]
        return f"the paper gives no {' and no '.join(lacking)} figure"
    if row.domain == COUNT and (figures.ls, figures.lipm) != (0, 0):
        return "the paper's count is out of trials it does not give"  # a count compares as a rate of its trials
    if claim.experiment not in cfg.experiments:
        return f"the study did not run {claim.experiment}"
    if cfg.quick:
        return "the study ran the quick protocols, not the paper's"
    return ""


def _same(row: Row, value: float, per: dict[str, list[dict]], names: tuple[str, str]) -> Verdict:
    """Where the paper gives both planners one figure: whether each configuration's interval holds it."""
    intervals = {name: row.interval(per[name]) for name in names}
    for name, interval in intervals.items():
        if interval is None:
            return Verdict(NOT_COMPARABLE, f"fewer than two seeds of {name} have the number")
        if not interval.spread:
            return Verdict(NOT_COMPARABLE, f"every seed of {name} gave the same number: no interval")
    outside = [n for n, i in intervals.items() if not i.low - 1e-9 <= value <= i.high + 1e-9]
    if outside:
        return Verdict(DOES_NOT_HOLD, f"the interval of {' and of '.join(outside)} excludes the paper's {value:g}")
    return Verdict(HOLDS)


class Effect(NamedTuple):
    """The paper's effect, LS against LIPM."""
    size: float
    """On its test's scale: the log of a ratio, a difference of rates."""
    ls_higher: bool
    text: str


def effect(row: Row, figures: Figures, lipm_rates: list[float]) -> Effect:
    """The paper's effect (module docstring); lipm_rates: our LIPM's seeds, for a multiple of its rate."""
    ls_higher = figures.ls > (1.0 if figures.lipm is None else figures.lipm)
    if row.domain == POSITIVE:
        ratio = figures.ls / figures.lipm if figures.lipm is not None else figures.ls
        return Effect(math.log(ratio), ls_higher, f"{ratio:.2g}x")
    if figures.lipm is None:
        base = float(np.mean(lipm_rates))
        difference = min((figures.ls - 1) * base, 1 - base)
        return Effect(difference, ls_higher, f"{figures.ls:g}x, {difference:+.2f} at our LIPM's rate")
    return Effect(figures.ls - figures.lipm, ls_higher, f"{figures.ls - figures.lipm:+.2f}")


def decide(test: Difference, holm_p: float, paper: Effect, seeds: str, family: int = 1) -> Verdict:
    """The verdict on a claim of a difference (module docstring) from the test of LS against LIPM,
    its Holm-adjusted p, the paper's effect, the seeds tested per configuration and the number of
    claims in Holm's family."""
    if holm_p < ALPHA:
        return Verdict(HOLDS if (test.estimate > test.none) == paper.ls_higher else REVERSED)
    low, high = (1 / RATIO_MARGIN, RATIO_MARGIN) if test.method == WELCH_LOG else (-RATE_MARGIN, RATE_MARGIN)
    if low <= test.low and test.high <= high:
        return Verdict(EQUIVALENT)
    if test.sd is None:
        return Verdict(UNDECIDED, "no seed differs from the others: no spread to size a study from", seeds)
    if paper.size == 0:
        return Verdict(UNDECIDED, f"the paper's {paper.text}: no difference to size a study for", seeds)
    n = seeds_needed(test.sd, paper.size, alpha=ALPHA / family)
    return Verdict(UNDECIDED, f"about {n} seeds each would find the paper's {paper.text} (80 % power, "
                              f"after Holm)", seeds)


def _seeds(row: Row, per: dict[str, list[dict]], names: tuple[str, str]) -> str:
    """The seeds with the number, per configuration: "3", or "10 and 3" where they differ."""
    counts = [sum(row.value(s) is not None for s in per[name]) for name in names]
    return str(counts[0]) if counts[0] == counts[1] else " and ".join(map(str, counts))


def _pair(found: list[tuple], ls: str, lipm: str) -> list[PairResult]:
    """Every claim put to one pair: the tests, Holm over them, the verdicts."""
    names, tests, verdicts = (ls, lipm), {}, {}
    for i, (_, section, row, figures, why) in enumerate(found):
        per = section.per_config
        if why:
            verdicts[i] = Verdict(NOT_COMPARABLE, why)
        elif figures.ls == figures.lipm:
            verdicts[i] = _same(row, figures.ls, per, names)
        else:
            try:
                tests[i] = row.compare(per[ls], per[lipm])
            except NoTest as no:
                verdicts[i] = Verdict(NOT_COMPARABLE, str(no))
    adjusted = dict(zip(tests, holm([t.p for t in tests.values()])))
    for i, test in tests.items():
        _, section, row, figures, _ = found[i]
        per = section.per_config
        lipm_rates = [v for v in (row.on_scale(s) for s in per[lipm]) if v is not None]
        verdicts[i] = decide(test, adjusted[i], effect(row, figures, lipm_rates), _seeds(row, per, names),
                             family=len(tests))
    return [PairResult(row.cell(section.per_config[ls]), row.cell(section.per_config[lipm]),
                       f"{tests[i]}, Holm {p_text(adjusted[i])}" if i in tests else "-", verdicts[i],
                       _inside(row, figures, section.per_config, names))
            for i, (_, section, row, figures, _) in enumerate(found)]


def _inside(row: Row, figures: Figures | None, per: dict[str, list[dict]],
            names: tuple[str, str]) -> tuple[bool | None, bool | None]:
    """Whether each planner's paper figure lies in its configuration's interval (PairResult.paper_inside)."""
    if figures is None or figures.lipm is None:  # none, or LS's only as a multiple of LIPM's
        return None, None
    out = []
    for value, name in zip((figures.ls, figures.lipm), names):
        interval = None if value is None else row.interval(per[name])
        out.append(None if interval is None else bool(interval.low - 1e-9 <= value <= interval.high + 1e-9))
    return out[0], out[1]


def claims(data: dict) -> list[ClaimResult]:
    """Every claim of CLAIMS put to every pair of PAIRS the study in `data` (a study.json's
    content) has."""
    cfg = config_from_data(data)
    experiments = tuple(dict.fromkeys(c.experiment for c in CLAIMS))
    by_experiment = {sec.experiment: sec
                     for sec in sections(dataclasses.replace(cfg, experiments=experiments), data)}
    found, cells = [], []
    for claim in CLAIMS:
        section = by_experiment[claim.experiment]
        row = claim_row(claim, section)
        paper_ls, paper_lipm, figures = _paper(claim, row, EXPERIMENTS[claim.experiment].PAPER)
        found.append((claim, section, row, figures, _missing(claim, row, (paper_ls, paper_lipm), figures, cfg)))
        cells.append((paper_ls, paper_lipm))
    pairs = {what: _pair(found, ls, lipm) for ls, lipm, what in pairs_in(data)}
    return [ClaimResult(claim, *cells[i], {what: results[i] for what, results in pairs.items()})
            for i, (claim, *_) in enumerate(found)]
