"""The claims table and its five-line summary, in markdown, from a study.json's content."""

from __future__ import annotations

import os
from collections import Counter
from pathlib import Path

from footfall.experiments.claims.verdicts import (ALPHA, DIAGNOSES, HOLDS, NOT_COMPARABLE, PAIRS, RATE_MARGIN,
                                                  RATIO_MARGIN, REVERSED, WORDS, ClaimResult, claims, pairs_in)
from footfall.experiments.study.config import config_from_data

_REPOSITORY = Path(__file__).resolve().parents[3]
"""The checkout's root, where the diagnoses' docs/notes/ live."""


def _diagnosis(key: str, readme_dir: Path) -> str:
    """The link to a claim's diagnosis, DIAGNOSES' "docs/notes/NOTE.md" or "docs/notes/NOTE.md#section"
    relative to readme_dir; its text is the section ("velocity-mae" -> "velocity mae") or the note."""
    target = DIAGNOSES.get(key)
    if not target:
        return ""
    path, _, section = target.partition("#")
    link = Path(os.path.relpath(_REPOSITORY / path, Path(readme_dir).resolve())).as_posix()
    return f"[{section.replace('-', ' ') if section else Path(path).stem}]({link}{'#' + section if section else ''})"


def _verdict_cell(verdict) -> str:
    return f"**{verdict.heading}**" + (f": {verdict.why}" if verdict.why else "")


def provenance(data: dict) -> str:
    """Where a study's runs come from: the commits and the CPUs (torch's capability) they trained at,
    from each run's record; a study gathered over several sessions mixes them. A study.json from
    before runs recorded them says only where it was gathered."""
    seeds = [r for c in data["configurations"].values() for r in c["seeds"].values()]
    if not seeds or any("trained_at" not in r for r in seeds):
        return f"gathered with the code of {data['git_commit']}"

    def counted(key: str, one: str, several: str) -> str:
        counts = Counter(r[key] or "unknown" for r in seeds)
        return (f"{several if len(counts) > 1 else one} "
                + ", ".join(f"{k} ({n} run{'s' if n > 1 else ''})" for k, n in sorted(counts.items())))

    return (f"its runs trained at {counted('trained_at', 'commit', 'commits')} on "
            f"{counted('cpu_capability', 'CPUs of torch capability', 'CPUs of torch capabilities')}, "
            f"gathered at {data['git_commit']}")


def _study_line(data: dict, commit: bool = True) -> str:
    cfg = config_from_data(data)
    # The study's commit reads as its own, apart from the report's "Generated ... at commit" line.
    code = f", {provenance(data)}" if commit else ""
    start = f"continued from {data['continued_from']}" if data.get("continued_from") else "from scratch"
    return (f"`footfall study`: {cfg.seeds} seeds per configuration, {cfg.iterations} iterations each {start}, "
            f"evaluated in {cfg.sim}{code}")


def claims_table(data: dict, readme_dir: str | Path) -> list[str]:
    """The section "The paper's claims": one row per claim with the paper's LS and LIPM figures,
    each pair's estimates with their 95 % intervals, the test of LS against LIPM and the verdict,
    and the diagnosis note (linked relative to readme_dir, the folder of the README it goes into)."""
    pairs = pairs_in(data)
    lines = ["## The paper's claims", "",
             f"Each finding the paper reports for LS against LIPM, put to {_study_line(data)}. Ours: each "
             "configuration's estimate over the seeds and its 95 % interval, for the pair as the paper runs them "
             "(`ls_paper`: LS's regulator on, no position hold; `lipm_paper`: no position hold) and for the "
             "defaults (`ls`, `lipm`: LS's regulator off, both holding position at a zero command), then the test "
             "of LS against LIPM, the seeds being the units: for positive quantities the ratio LS / LIPM of the "
             "geometric means, Welch's t on the per-seed logarithms; for rates the difference LS - LIPM, Welch's "
             "t on the per-seed rates (Newcombe's interval on the pooled trials where no seed of either differs "
             "from the others). Each test shows its unadjusted 95 % interval (Welch-Satterthwaite degrees of "
             "freedom), its p value and that p adjusted by Holm's correction over the claims the pair tests (Holm).",
             "",
             f"Verdicts: **holds** / **reversed**: the Holm-adjusted p is below {ALPHA:g}, so the interval excludes "
             "no difference, in the paper's direction / the other; **equivalent**: not that, and the interval lies "
             f"inside the margin of no practical difference, a ratio within {1 / RATIO_MARGIN:g}-{RATIO_MARGIN:g} "
             f"or a difference of rates within +-{RATE_MARGIN:g}; **undecided at n seeds**: neither, with the seeds "
             "per configuration that the seeds' pooled spread would need to find the paper's own effect (its ratio "
             f"or difference; two-sided t test, 80 % power, alpha {ALPHA:g} / m for the m claims of Holm's family, so "
             "that Holm's correction keeps it whatever the other claims give); where the "
             "paper gives both planners one figure (no falls) it claims that figure, not a difference: **holds** "
             "where neither configuration's own 95 % interval excludes it, **does not hold** where one does; **not "
             "comparable** (and why). False discoveries: Holm's correction holds the chance of any wrong **holds** "
             f"or **reversed** among a pair's tested claims to {100 * ALPHA:g} % (the family-wise error rate); "
             f"**equivalent** is each claim's own two one-sided tests at {50 * ALPHA:g} % (its 95 % interval inside "
             "the margin). The diagnosis column links the note that tests a cause for a claim the study does not "
             "bear out.", ""]
    if not pairs:
        return lines + ["The study has neither pair (" + "; ".join(f"{a} and {b}" for a, b, _ in PAIRS)
                        + "): no claim is put to it.", ""]
    head = ["claim", "paper LS", "paper LIPM"]
    for ls, lipm, what in pairs:
        head += [ls, lipm, f"{ls} against {lipm}", f"verdict, {what}"]
    lines += ["| " + " | ".join(head + ["diagnosis"]) + " |", "|---" * (len(head) + 1) + "|"]
    for result in claims(data):
        cells = [result.claim.text, result.paper_ls, result.paper_lipm]
        for _, _, what in pairs:
            pair = result.pairs[what]
            cells += [pair.ls, pair.lipm, pair.test, _verdict_cell(pair.verdict)]
        lines.append("| " + " | ".join(cells + [_diagnosis(result.claim.key, readme_dir)]) + " |")
    figures = paper_figures_line(data)
    return lines + [""] + ([figures, ""] if figures else [])


def at_budget(data: dict, iterations: int) -> dict:
    """The study as it stood at one of its budgets: each seed's summaries those evaluated there."""
    last = data["iterations"]
    configurations = {
        name: {**c, "seeds": {s: {**r, "summaries": r["summaries"] if iterations == last
                                   else r["at_iterations"][str(iterations)]} for s, r in c["seeds"].items()}}
        for name, c in data["configurations"].items()}
    return {**data, "iterations": iterations, "budgets": [iterations], "configurations": configurations}


def claims_by_budget(data: dict, readme_link: str = "") -> list[str]:
    """The section "The claims at each budget" of a study evaluated at several budgets: per claim and
    pair, the test of LS against LIPM and its verdict at each budget (each budget its own Holm family),
    and a sentence per pair on whether the paper's directions appear with training; readme_link: where
    the study's own README is, for a page that quotes the section."""
    budgets = data.get("budgets") or [data["iterations"]]
    if len(budgets) < 2:
        return []
    pairs = pairs_in(data)
    if not pairs:
        return []
    results = {b: claims(at_budget(data, b)) for b in budgets}
    head = ["claim"] + [f"{ls} against {lipm}, {b} iterations" for ls, lipm, _ in pairs for b in budgets]
    lines = ["## The claims at each budget", "",
             f"The same claims, tests and verdicts as above, put to {_study_line(data)}, at each budget the runs "
             f"were evaluated at ({', '.join(map(str, budgets))} iterations, the same seeds at every budget)"
             + (f"; every seed's numbers: {readme_link}" if readme_link else "") + ":", "",
             "| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for i, result in enumerate(results[budgets[0]]):
        cells = [result.claim.name]
        for _, _, what in pairs:
            for b in budgets:
                pair = results[b][i].pairs[what]
                cells.append(("" if pair.test == "-" else pair.test + ": ") + _verdict_cell(pair.verdict))
        lines.append("| " + " | ".join(cells) + " |")
    return lines + [""] + [training_line(results, what, budgets) for _, _, what in pairs] + [""]


def training_line(results: dict[int, list[ClaimResult]], what: str, budgets: list[int]) -> str:
    """One sentence for a pair: whether the paper's directions appear with training, from the verdicts at
    the first and the last budget."""
    first, last = budgets[0], budgets[-1]

    def named(keep) -> str:
        return ", ".join(a.claim.name for a, b in zip(results[first], results[last])
                         if keep(a.pairs[what].verdict.word, b.pairs[what].verdict.word))

    appear = named(lambda a, b: b == HOLDS and a != HOLDS)
    parts = [f"the paper's direction appears on {appear or 'no claim'}"]
    for text, keep in ((f"holds at {first} and at {last} on", lambda a, b: a == b == HOLDS),
                       (f"no longer holds at {last} on", lambda a, b: a == HOLDS and b not in (HOLDS, REVERSED)),
                       (f"reversed at {last} on", lambda a, b: b == REVERSED),
                       (f"reversed at {first}, not at {last}, on", lambda a, b: a == REVERSED != b)):
        claims_named = named(keep)
        if claims_named:
            parts.append(f"{text} {claims_named}")
    return f"From {first} to {last} iterations, {what}: " + "; ".join(parts) + "."


def paper_figures_line(data: dict, what: str = PAIRS[0][2], values: bool = True) -> str:
    """One sentence per planner of a pair (default the paper's): the claims on which the paper's own
    figure lies in our 95 % interval over the seeds, and those on which it does not (with values:
    ours beside the paper's). "" where the study lacks the pair."""
    pair_names = {w: (a, b) for a, b, w in pairs_in(data)}
    if what not in pair_names:
        return ""
    results, parts = claims(data), []
    for k, (planner, name) in enumerate(zip(("LS", "LIPM"), pair_names[what])):
        inside, outside = [], []
        for r in results:
            pair = r.pairs[what]
            if pair.paper_inside[k] is None:
                continue
            if pair.paper_inside[k]:
                inside.append(r.claim.name)
            else:
                ours, paper = (pair.ls, r.paper_ls) if k == 0 else (pair.lipm, r.paper_lipm)
                outside.append(f"{r.claim.name} ({ours} against {paper})" if values else r.claim.name)
        parts.append(f"{planner} ({name}) on {len(inside)} of {len(inside) + len(outside)} "
                     f"({', '.join(inside) or 'none'})" + (f", not on {', '.join(outside)}" if outside else ""))
    return (f"The paper's own figure lies in our 95 % interval, {what}, for " + "; for ".join(parts) + ".")


def _tally(results: list[ClaimResult], what: str) -> str:
    verdicts = [(r.pairs[what].verdict, r.claim.name) for r in results]
    parts = []
    for _, heading in sorted({(WORDS.index(v.word), v.heading) for v, _ in verdicts}):
        names = [name for v, name in verdicts if v.heading == heading]
        parts.append(f"{heading} on {len(names)} ({', '.join(names)})")
    return f"of {len(results)} claims, " + ", ".join(parts)


def claims_summary(data: dict, table_link: str = "report/README.md") -> list[str]:
    """Six lines a README can quote: the study, each pair's tally of verdicts, the claims that neither
    pair can test, where our absolute figures meet the paper's, and where the table is (table_link,
    relative to that README)."""
    results, present = claims(data), {what for _, _, what in pairs_in(data)}
    # the commit is the table's to state: a first page tells no history
    lines = [f"The paper's claims on {_study_line(data, commit=False)}; each verdict from Welch's t of LS against "
             "LIPM over the seeds, Holm-adjusted over a pair's claims:"]
    for ls, lipm, what in PAIRS:
        lines.append(f"- {what} ({ls} against {lipm}): "
                     + (_tally(results, what) if what in present else "not in this study") + ";")
    untestable = [r for r in results if all(p.verdict.word == NOT_COMPARABLE for p in r.pairs.values())]
    if not present:
        lines.append("- no claim is put to either pair;")
    elif untestable:
        lines.append("- not comparable on either pair: " + "; ".join(
            f"{r.claim.name} ({next(iter(r.pairs.values())).verdict.why})" for r in untestable) + ";")
    else:
        lines.append("- every claim is put to at least one pair;")
    figures = paper_figures_line(data, values=False)
    if figures:
        lines.append(f"- our absolute figures: {figures[0].lower()}{figures[1:-1]};")
    lines.append(f"- the table, with each pair's intervals and tests and a diagnosis for each claim the study does "
                 f"not bear out: [{table_link}]({table_link}).")
    return lines
