"""`footfall report`: every experiment for the shipped policies in both simulators, as one README."""

from __future__ import annotations

import argparse
import json

from footfall.experiments.report.entries import ENTRIES
from footfall.experiments.report.runs import render_report, run_report
from footfall.io import sole_writer
from footfall.validation import int_at_least


def _main(args: argparse.Namespace) -> int:
    policies = {key: getattr(args, key) for key in _policy_keys()}
    if args.render:
        path = render_report(args.out, args.study, args.force, budget_study=args.budget_study)
        print(json.dumps({"report": str(path)}))
        return 0
    try:
        with sole_writer(args.out, "--out"):
            path = run_report(args.out, args.quick, args.workers, policies=policies, resume=args.resume,
                              study=args.study, force=args.force, budget_study=args.budget_study)
    except KeyboardInterrupt:
        print("interrupted: experiments finished so far are in their JSON files; --resume goes on from them")
        return 130
    print(json.dumps({"report": str(path)}))
    return 0


def _policy_keys() -> list[str]:
    return list(dict.fromkeys(key for _, key, _, _, _ in ENTRIES))


def add_parser(sub) -> None:
    p = sub.add_parser("report", help="run every experiment for both policies in both simulators; write a README",
                       description="Runs every experiment (velocity, steps, duration, cot, push, tiles, rough, gaps) "
                                   "for the LIPM and LS policies in PyBullet and MuJoCo (and the LS comparisons), "
                                   "and beyond the paper stones, turn and goal for LS and the policy trained on "
                                   "footstep plans, and writes OUT/README.md. A folder holding a committed report "
                                   "(its README.md tracked by git, such as the repository's report/) is refused "
                                   "unless --force: its JSON files are the data the committed README is drawn from.",
                       epilog="Examples: `footfall report --quick --out report-quick` (a first look); "
                              "`footfall report --study study` (with a finished study's intervals); "
                              "`footfall report --study study --budget-study study_long` (and the claims at each "
                              "budget of a study evaluated at several); "
                              "`footfall report --out report --render --force` (the committed report's README "
                              "again from its JSON files).")
    p.add_argument("--out", default="report-local",
                   help="output directory (default: report-local, which git ignores)")
    p.add_argument("--force", action="store_true", help="write into --out even if it holds a committed report")
    p.add_argument("--render", action="store_true",
                   help="run nothing: write OUT/README.md and OUT/rough_comparison.png again from the finished "
                        "experiments' JSON files in OUT (with OUT/study, or --study, where there is one)")
    p.add_argument("--quick", action="store_true", help="smaller protocols: a first look in a few minutes")
    p.add_argument("--resume", action="store_true",
                   help="keep the finished experiments already in OUT (same protocol, policy file and planner) "
                        "and run the rest: for a report cut short, not after a code change")
    p.add_argument("--study", default=None, metavar="DIR",
                   help="a finished `footfall study --out DIR`: the table of the paper's claims opens the report, "
                        "and the study's estimates over seeds with 95 %% intervals and its answers to the paper's "
                        "questions join it (in OUT/study)")
    p.add_argument("--budget-study", default=None, metavar="DIR",
                   help="a finished study evaluated at several budgets (`footfall study --out DIR --iterations 1500 "
                        "--evaluate-at 500 1000`): each "
                        "claim's test and verdict at every budget follow the claims table (in OUT/study_long)")
    p.add_argument("--workers", type=int_at_least(1), default=None,
                   help="worker processes for PyBullet (default: all cores)")
    for key in _policy_keys():  # one flag per policy of the report: --ls, --lipm, --ls-rough, ...
        label = next(label for label, k, _, _, _ in ENTRIES if k == key)
        p.add_argument(f"--{key.replace('_', '-')}", dest=key, default=key,
                       help=f"the {label!r} policy (default: the shipped one)")
    p.set_defaults(func=_main)
