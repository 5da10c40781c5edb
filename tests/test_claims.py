"""The claims table: one row per claim of the paper, LS's seeds tested against LIPM's with Holm's
correction over a pair's claims and a verdict that says what the test found, first in the study's
README and in the report's."""

import json
import math
from pathlib import Path

import pytest

from footfall.experiments.claims import markdown as claims_markdown, verdicts
from footfall.experiments.claims.markdown import claims_summary, claims_table
from footfall.experiments.claims.verdicts import CLAIMS, Effect, claims, decide
from footfall.experiments.statistics import WELCH, WELCH_LOG, Difference, holm, p_text
from footfall.experiments.study.comparison import sections
from footfall.experiments.study.config import config_from_data

ROOT = Path(__file__).parent.parent
WIDTHS = (0.05, 0.10, 0.15, 0.20, 0.25, 0.30)
STABILITY = {"lipm": {"factor": [0.5] * 4, "speed_mps": [0.5] * 4},
             "kinematic": {"factor": [0.0] * 4, "speed_mps": [0.5] * 4}}


def _seed(mae, push7, push5, falls=0, widest=0.30):
    """One seed's summaries of velocity, duration, push and gaps (the rest not run)."""
    per_duration = [{"step_duration_s": t, "fell": k < falls, "mae_mps": mae, "std_mps": 0.01, "mean_mps": 0.5,
                     "steps": 80} for k, t in enumerate((0.20, 0.25, 0.30, 0.35, 0.40))]
    return {"samples": 1e7, "training_min": 20.0, "bar_samples": 5e6, "bar_training_min": 10.0, "summaries": {
        "velocity": {"steps": 100, "mae_mps": mae, "std_mps": mae, "mean_mps": 0.5, "fell": False},
        "duration": {"per_duration": per_duration, "falls": falls, "worst_mae_mps": mae},
        "push": {"per_impulse": {"7": {"success_rate": push7, "trials": 500},
                                 "5": {"success_rate": push5, "trials": 500}}},
        "gaps": {"per_width": [{"width_m": w, "success_map": 1.0 if w <= widest + 1e-9 else 0.0, "fell_map": 0,
                                "success_blind": 0.0, "fell_blind": 10} for w in WIDTHS]}}}


def _config(flags, seeds):
    return {"flags": flags, "stability": STABILITY, "seeds": {str(k): s for k, s in enumerate(seeds)}}


def study(quick=False):
    """A study.json whose answers are known: as the paper runs them, LS tracks velocity better
    (holds), survives fewer 7 N s pushes (reversed), 5 N s pushes with a spread that decides nothing
    (undecided) and falls on the step-duration range (the paper: no falls); on the defaults the same
    the other way round, but 5 N s pushes within 0.01 of each other (equivalent); the paper gives
    no LIPM gap width."""
    return {"git_commit": "abc1234", "sim": "pybullet", "iterations": 500, "quick": quick,
            "training_min": 100.0, "evaluation_min": 10.0, "configurations": {
                "ls_paper": _config("--planner ls --ls.regulator true --ls.hold-position false",
                                    [_seed(0.010, 0.20, 0.80, falls=1), _seed(0.011, 0.25, 0.70, falls=1),
                                     _seed(0.012, 0.20, 0.90, falls=2)]),
                "lipm_paper": _config("--planner lipm --lipm.hold-position false",
                                      [_seed(0.070, 0.60, 0.75), _seed(0.075, 0.65, 0.85), _seed(0.080, 0.60, 0.70)]),
                "ls": _config("--planner ls", [_seed(0.070, 0.60, 0.80), _seed(0.080, 0.65, 0.81),
                                               _seed(0.075, 0.60, 0.80)]),
                "lipm": _config("--planner lipm", [_seed(0.010, 0.20, 0.81), _seed(0.012, 0.25, 0.80),
                                                   _seed(0.011, 0.20, 0.80)]),
            }}


def _verdicts(data, pair):
    return {r.claim.key: str(r.pairs[pair].verdict) for r in claims(data)}


def test_each_claim_gets_the_verdict_its_test_decides():
    paper = _verdicts(study(), "as the paper runs them")
    assert paper["velocity_mae"] == "holds"
    assert paper["push_7"] == "reversed"
    # +0.03 [-0.17, 0.24]: seeds spread by 0.089 would need 13 each to find the paper's 0.81 - 0.68 at
    # alpha 0.05 / 4 (the four claims this study tests: 9 at alpha 0.05)
    assert paper["push_5"] == ("undecided at 3 seeds: about 13 seeds each would find the paper's +0.13 "
                               "(80 % power, after Holm)")
    assert paper["duration_falls"] == "does not hold: the interval of ls_paper excludes the paper's 0"
    assert paper["gap_width"] == "not comparable: the paper gives no LIPM figure"
    assert paper["footstep_error"] == "not comparable: the study did not run steps"
    defaults = _verdicts(study(), "the defaults")  # the same numbers the other way round
    assert defaults["velocity_mae"] == "reversed" and defaults["push_7"] == "holds"
    assert defaults["push_5"] == "equivalent"  # +0.00 [-0.01, 0.01], inside +-0.05
    assert defaults["duration_falls"] == "holds"  # no seed fell: the paper's zero is inside both intervals
    quick = _verdicts(study(quick=True), "the defaults")
    assert all(quick[k] == "not comparable: the study ran the quick protocols, not the paper's"
               for k in ("velocity_mae", "push_7", "push_5", "duration_falls"))


def test_the_claims_table_has_a_row_per_claim_with_the_papers_figures_and_both_pairs(tmp_path):
    lines = claims_table(study(), tmp_path)
    head = next(line for line in lines if line.startswith("| claim |"))
    assert [c.strip() for c in head.strip("|").split("|")] == [
        "claim", "paper LS", "paper LIPM", "ls_paper", "lipm_paper", "ls_paper against lipm_paper",
        "verdict, as the paper runs them", "ls", "lipm", "ls against lipm", "verdict, the defaults", "diagnosis"]
    rows = {c.key: next(line for line in lines if line.startswith(f"| {c.text} |")) for c in CLAIMS}
    assert "| 0.0136 | 0.0767 |" in rows["velocity_mae"] and "**holds**" in rows["velocity_mae"]
    assert "| ratio 0.15 [0.12, 0.18], p < 0.001, Holm < 0.001 | **holds** |" in rows["velocity_mae"]
    assert "| 0.55 | 0.43 |" in rows["push_7"] and "**reversed**" in rows["push_7"]
    assert "| - | **does not hold**: the interval of ls_paper excludes" in rows["duration_falls"]  # no test
    assert "| about 1.6x LIPM's | - |" in rows["rough_blind"]
    assert rows["gap_width"].count("**not comparable**: the paper gives no LIPM figure") == 2
    without_paper_pair = study()
    for name in ("ls_paper", "lipm_paper"):
        del without_paper_pair["configurations"][name]
    assert "verdict, as the paper runs them" not in "\n".join(claims_table(without_paper_pair, tmp_path))


def test_the_summary_is_six_lines_naming_each_pairs_verdicts():
    lines = claims_summary(study())
    assert len(lines) == 6
    assert lines[1].startswith("- as the paper runs them (ls_paper against lipm_paper): of 10 claims, holds on 2 "
                               "(velocity MAE, velocity std), reversed on 1 (push at 7 N s), undecided at 3 seeds on 1 "
                               "(push at 5 N s), does not hold on 1 (step-duration range), not comparable on 5 (")
    assert "equivalent on 1 (push at 5 N s)" in lines[2]
    assert "gap width (the paper gives no LIPM figure)" in lines[3]


def test_the_paper_figures_lie_in_or_out_of_each_configurations_own_interval():
    """ls_paper's velocity std 0.0110 [0.0087, 0.0138] excludes the paper's 0.0141; its velocity MAE's
    interval holds the paper's; a claim the paper states as a multiple (rough ground) takes no part."""
    line = claims_markdown.paper_figures_line(study())
    ls, lipm = line.split("; for LIPM")
    assert "for LS (ls_paper) on 2 of 5 (velocity MAE, push at 5 N s)" in ls
    assert "velocity std (0.0110 [0.0087, 0.0138] against 0.0141)" in ls
    assert "(lipm_paper) on 3 of 5 (velocity MAE, step-duration range, push at 5 N s)" in lipm
    assert "rough" not in line
    assert claims_summary(study())[4] == ("- our absolute figures: " + claims_markdown.paper_figures_line(
        study(), values=False)[0].lower() + claims_markdown.paper_figures_line(study(), values=False)[1:-1] + ";")


def test_a_diagnosis_is_linked_relative_to_the_readme(monkeypatch):
    for target in verdicts.DIAGNOSES.values():
        path, _, section = target.partition("#")
        text = (ROOT / path).read_text()
        assert not section or any(line.startswith("#") and _slug(line) == section for line in text.splitlines()), target
    monkeypatch.setitem(verdicts.DIAGNOSES, "push_7", "docs/notes/2026-12-21-kl-target.md")
    row = next(line for line in claims_table(study(), ROOT / "report") if line.startswith("| push recovery at 7"))
    assert row.endswith("| [2026-12-21-kl-target](../docs/notes/2026-12-21-kl-target.md) |")
    assert claims_markdown._diagnosis("push_7", ROOT / "report" / "study").startswith("[2026-12-21-kl-target](../../")
    monkeypatch.setitem(verdicts.DIAGNOSES, "push_7", "docs/notes/2026-12-21-kl-target.md#the-runs")
    assert claims_markdown._diagnosis("push_7", ROOT / "report") == \
        "[the runs](../docs/notes/2026-12-21-kl-target.md#the-runs)"


def _slug(heading: str) -> str:
    """A markdown heading's anchor as GitHub writes it: lower case, spaces to '-', punctuation dropped."""
    words = heading.lstrip("#").strip().lower()
    return "".join(c for c in words.replace(" ", "-") if c.isalnum() or c in "-_")


def test_the_claims_come_first_in_the_study_readme_and_in_the_report(tmp_path, report_robots):
    from footfall.experiments.report import entries, markdown as report_markdown
    from footfall.experiments.study.config import config_from_data
    from footfall.experiments.study.markdown import render

    text = render(config_from_data(study()), study(), tmp_path)
    assert text.index("## The paper's claims") < text.index("## The study") < text.index("## Reading")
    assert text.index("### LS against LIPM as the paper runs them") < text.index("### LS against LIPM on the defaults")
    report = report_markdown.render_markdown(entries.read_runs(ROOT / "report"), False, 60.0, ROOT / "report",
                                             study())
    claims_at = report.index("## The paper's claims")
    assert report.splitlines()[2] == "## The paper's claims" and claims_at < report.index("## This report")
    assert "| velocity MAE at 0.5 m/s [m/s] (table 2) | 0.0136 | 0.0767 |" in report[claims_at:]
    assert "`footfall report --study DIR`" in report_markdown.render_markdown(
        entries.read_runs(ROOT / "report"), False, 60.0, ROOT / "report", None)


@pytest.mark.parametrize("claim", CLAIMS, ids=lambda c: c.key)
def test_every_claim_names_a_row_of_its_experiment_and_the_papers_figures(claim):
    """A renamed row or a paper figure gone from a PAPER dict fails here, not in a stale table."""
    from footfall.experiments import EXPERIMENTS, protocol_for
    from footfall.robot.spec import load_robot

    module = EXPERIMENTS[claim.experiment]
    cfg = protocol_for(claim.experiment, load_robot("bruce"))
    row = verdicts.claim_row(claim, type("S", (), {"rows": module.report_section(cfg).rows,
                                                   "title": claim.experiment})())
    ls, lipm, figures = verdicts._paper(claim, row, module.PAPER)
    assert ls != "-" and (figures is not None or claim.key == "gap_width")
    assert json.dumps(module.PAPER)  # plain figures


def _test(estimate, low, high, method=WELCH_LOG, sd=0.2):
    """A hand-made test of LS against LIPM; its own p plays no part: the verdict reads the Holm-adjusted one."""
    return Difference(estimate, low, high, 0.01, method, 4.0, sd)


HALVED = Effect(math.log(0.5), False, "0.5x")
"""The paper's LS at half LIPM's figure: LS lower."""


@pytest.mark.parametrize("test, holm_p, verdict", [
    (_test(0.6, 0.4, 0.9), 0.04, "holds"),  # significant after Holm, LS lower as the paper
    (_test(1.6, 1.2, 2.1), 0.04, "reversed"),  # significant after Holm, LS higher
    (_test(0.6, 0.4, 0.9), 0.06, "undecided"),  # the unadjusted interval excludes 1, Holm's p does not decide
    (_test(1.0, 0.85, 1.2), 0.9, "equivalent"),  # inside 0.8-1.25
    (_test(1.0, 0.79, 1.2), 0.9, "undecided"),  # reaches past 0.8
    (_test(1.1, 1.05, 1.2), 0.01, "reversed"),  # a difference found first, however small
    (_test(0.01, -0.04, 0.049, WELCH, 0.03), 0.9, "equivalent"),  # a rate within +-0.05
    (_test(0.01, -0.04, 0.06, WELCH, 0.03), 0.9, "undecided"),
])
def test_the_verdict_says_what_the_test_found(test, holm_p, verdict):
    effect = HALVED if test.method == WELCH_LOG else Effect(-0.12, False, "-0.12")
    assert decide(test, holm_p, effect, "3").word == verdict


def test_undecided_says_how_many_seeds_would_find_the_papers_effect():
    """Seeds spreading by 2 ln 2 on the log against the paper's 0.5x: Cohen's d = 0.5, 64 seeds
    each at 80 % power and alpha 0.05 (Cohen 1988, table 2.4.1)."""
    verdict = decide(_test(0.9, 0.5, 1.6, sd=2 * math.log(2)), 0.6, HALVED, "10 and 3")
    assert str(verdict) == ("undecided at 10 and 3 seeds: about 64 seeds each would find the paper's 0.5x "
                            "(80 % power, after Holm)")
    # in a family of 8 claims, at alpha 0.05 / 8: the normal's 2 (z_0.99688 + z_0.8)^2 / 0.5^2 = 102.3, the t's 105
    verdict = decide(_test(0.9, 0.5, 1.6, sd=2 * math.log(2)), 0.6, HALVED, "10 and 3", family=8)
    assert "about 105 seeds each" in str(verdict)


def test_holm_adjusts_over_the_claims_a_pair_tests_and_seeds_may_differ():
    """The paper pair tests four claims here (the rest are not run, have no LIPM figure, or are
    the paper's no falls); each test cell's Holm figure is holm() over those four. A fourth seed of
    ls_paper is fine: the verdict says the seeds of each."""
    data = study()
    data["configurations"]["ls_paper"]["seeds"]["3"] = _seed(0.011, 0.22, 0.80, falls=1)
    results = {r.claim.key: r.pairs["as the paper runs them"] for r in claims(data)}
    tested = [k for k, r in results.items() if r.test != "-"]
    assert tested == ["velocity_mae", "velocity_std", "push_7", "push_5"]
    by_experiment = {s.experiment: s for s in sections(config_from_data(data), data)}
    tests = []
    for key in tested:
        claim = next(c for c in CLAIMS if c.key == key)
        section = by_experiment[claim.experiment]
        tests.append(verdicts.claim_row(claim, section).compare(section.per_config["ls_paper"],
                                                                 section.per_config["lipm_paper"]))
    for key, test, adjusted in zip(tested, tests, holm([t.p for t in tests])):
        assert results[key].test == f"{test}, Holm {p_text(adjusted)}"
    assert results["push_5"].verdict.heading == "undecided at 4 and 3 seeds"


def _at_two_budgets() -> dict:
    """At 500 iterations study(); at 1500 the defaults take the paper pair's seeds."""
    early, late = study(), study()
    data = {**late, "iterations": 1500, "budgets": [500, 1500]}
    pairs = (("ls_paper", "ls_paper"), ("lipm_paper", "lipm_paper"), ("ls", "ls_paper"), ("lipm", "lipm_paper"))
    for name, like in pairs:
        for s, record in data["configurations"][name]["seeds"].items():
            record["at_iterations"] = {"500": early["configurations"][name]["seeds"][s]["summaries"]}
            record["summaries"] = late["configurations"][like]["seeds"][s]["summaries"]
    return data


def test_a_study_at_several_budgets_gives_each_claims_verdict_at_each():
    """At 500 iterations the defaults are the paper pair's mirror image (velocity MAE reversed); given
    the paper pair's seeds at 1500, the defaults' verdict there follows them (holds)."""
    from footfall.experiments.claims.markdown import at_budget, claims_by_budget

    data = _at_two_budgets()
    assert _verdicts(at_budget(data, 500), "the defaults")["velocity_mae"] == "reversed"
    assert _verdicts(at_budget(data, 1500), "the defaults")["velocity_mae"] == "holds"
    lines = claims_by_budget(data)
    assert lines[0] == "## The claims at each budget"
    head = next(line for line in lines if line.startswith("| claim"))
    assert head.count("iterations") == 4 and "ls against lipm, 1500 iterations" in head
    row = next(line for line in lines if line.startswith("| velocity MAE")).split(" | ")
    assert "**holds**" in row[1] and "**holds**" in row[2]  # the paper pair, 500 and 1500
    assert "**reversed**" in row[3] and "**holds**" in row[4]  # the defaults, 500 and 1500
    defaults = next(line for line in lines if line.startswith("From 500 to 1500 iterations, the defaults"))
    assert defaults.startswith("From 500 to 1500 iterations, the defaults: the paper's direction appears on velocity "
                               "MAE, velocity std; no longer holds at 1500 on step-duration range; reversed at 1500 "
                               "on push at 7 N s; reversed at 500, not at 1500, on velocity MAE, velocity std.")
    paper = next(line for line in lines if line.startswith("From 500 to 1500 iterations, as the paper runs them"))
    assert "appears on no claim; holds at 500 and at 1500 on velocity MAE" in paper
    assert claims_by_budget(study()) == []  # one budget: no such section


def test_the_report_gives_the_claims_at_each_budget_after_the_claims_table(tmp_path, report_robots, capsys):
    """`footfall report --budget-study DIR`: the section follows the claims table and links the study's
    own README; a study evaluated at one budget is refused in one line."""
    from footfall.cli import main
    from footfall.experiments.report import entries, markdown as report_markdown, runs as report_runs

    report = report_markdown.render_markdown(entries.read_runs(ROOT / "report"), False, 60.0, ROOT / "report",
                                             study(), budget_study=_at_two_budgets())
    assert (report.index("## The paper's claims") < report.index("## The claims at each budget")
            < report.index("## This report"))
    assert "every seed's numbers: [study_long/README.md](study_long/README.md)" in report
    assert "From 500 to 1500 iterations, the defaults: the paper's direction appears on velocity MAE" in report
    one = tmp_path / "one"
    one.mkdir()
    (one / "study.json").write_text(json.dumps(study()))
    with pytest.raises(report_runs.UsageError, match="evaluated at one budget"):
        report_runs.read_study(one, report_runs.BUDGET_FLAG)
    assert main(["report", "--out", str(tmp_path / "out"), "--render", "--budget-study", str(one)]) == 2
    assert "--budget-study" in capsys.readouterr().err and not (tmp_path / "out").exists()
