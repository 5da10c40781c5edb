"""`footfall study`: configurations from scratch with k seeds, every experiment, estimates with intervals."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from footfall.commands.stopping import stop_like_ctrl_c
from footfall.experiments.study.config import (CONFIGURATIONS, DEFAULT_CONFIGURATIONS, NUMERIC_EXPERIMENTS,
                                               StudyConfig, parse_definition)
from footfall.experiments.study.runs import run_study, write_tables
from footfall.errors import UsageError
from footfall.evaluation.rollout import SIMULATORS
from footfall.io import sole_writer
from footfall.validation import int_at_least, seed_list


def _main(args: argparse.Namespace) -> int:
    defined = dict(parse_definition(d) for d in args.define)
    configurations = {}
    for name in args.configurations or [*DEFAULT_CONFIGURATIONS, *defined]:
        if name not in CONFIGURATIONS and name not in defined:
            raise UsageError(f"--configurations {name}: not built in ({', '.join(CONFIGURATIONS)}) "
                              f"and not given by --define")
        configurations[name] = defined.get(name, CONFIGURATIONS.get(name))
    if len(args.seeds) < 2:
        raise UsageError(f"--seeds {','.join(map(str, args.seeds))}: a study needs at least two seeds per configuration")
    if args.continue_from is not None and not Path(args.continue_from, "study.json").is_file():
        raise UsageError(f"--continue-from {args.continue_from}: no study.json there (a footfall study directory)")
    cfg = StudyConfig(configurations=configurations, seed_ids=args.seeds, iterations=args.iterations,
                      evaluate_at=tuple(args.evaluate_at), continue_from=args.continue_from,
                      keep_training_state=args.keep_training_state, sim=args.sim,
                      experiments=tuple(args.experiments), quick=args.quick, parallel=args.parallel,
                      workers=args.workers)
    if args.render:
        print(json.dumps({"study": str(write_tables(Path(args.out)))}))
        return 0
    stop_like_ctrl_c()  # a kill stops the training runs it started too, each saving its checkpoint
    try:
        with sole_writer(args.out, "--out"):
            path = run_study(cfg, args.out)
    except KeyboardInterrupt:
        print("interrupted: every run saved its checkpoint; run the same command again to go on")
        return 130
    print(json.dumps({"study": str(path)}))
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser(
        "study", help="train configurations from scratch with k seeds, run the experiments, report 95 %% intervals",
        description="Trains every configuration from scratch with --seeds seeds on the same budget (footfall "
                    "train runs, --parallel at a time), runs the paper's experiments on each seed, and writes "
                    "OUT/README.md (the paper's claims first, each with a verdict; per metric the estimate over "
                    "seeds with its 95 % interval, Wilson for "
                    "proportions and Student's t on the log for positive quantities; a direction only where "
                    "Welch's t on the seeds finds one), OUT/study.json (every seed) and OUT/study.png. Runs train seed by "
                    "seed, are evaluated at every budget (--evaluate-at) and kept lean once finished. Ctrl-C or "
                    "SIGTERM stops it and the runs it started, each saving its checkpoint; run the same command "
                    "again to go on. Built-in configurations: "
                    + "; ".join(f"{k} = '{v}'" for k, v in CONFIGURATIONS.items()) + ".",
        epilog="Examples: `footfall study --out study --configurations ls_paper lipm_paper` (the paper's pair as "
               "the paper runs them); `footfall study --out study --configurations ls lipm` (the default pair); "
               "`footfall study --out study --define \"ls_kp=--planner ls --ls.kp 0.5 0.5\" --configurations ls ls_kp` "
               "(a configuration of your own); `footfall study --out study --render` (README.md and study.png "
               "again from study.json); `footfall study --out long --configurations ls_paper lipm_paper --seeds 0-2 "
               "--iterations 1500 --evaluate-at 500 1000 --continue-from study` (three times the budget).")
    p.add_argument("--out", default="study", help="study directory (default: study)")
    p.add_argument("--configurations", nargs="+", metavar="NAME", default=None,
                   help=f"which to train (default: {' '.join(DEFAULT_CONFIGURATIONS)} and every --define)")
    p.add_argument("--define", action="append", default=[], metavar="NAME=FLAGS",
                   help="a configuration: footfall train flags on top of the defaults, e.g. "
                        "ls_kp=\"--planner ls --ls.kp 0.5 0.5\" (repeatable)")
    p.add_argument("--seeds", type=seed_list, default=StudyConfig.seed_ids, metavar="SEEDS",
                   help="the seeds of every configuration, numbers and ranges: 0-9, 0-2,5 (default: 0-9)")
    p.add_argument("--iterations", type=int_at_least(1), default=StudyConfig.iterations,
                   help=f"PPO iterations per run, the same for all (default: {StudyConfig.iterations}, "
                        f"footfall train's)")
    p.add_argument("--evaluate-at", type=int_at_least(1), nargs="+", default=[], metavar="ITERATIONS",
                   help="earlier budgets at which every run is evaluated too, on its way to --iterations "
                        "(e.g. --iterations 1500 --evaluate-at 500 1000)")
    p.add_argument("--continue-from", default=None, metavar="STUDY",
                   help="go on from another study's runs (same configurations and seeds, trained with their "
                        "training state kept): its evaluations count at their own budget, if one of ours")
    p.add_argument("--keep-training-state", action="store_true",
                   help="finished runs keep their critic and optimiser (3.5 MB instead of 0.6 MB for BRUCE), to go on "
                        "later with a larger --iterations or another study's --continue-from; by default a finished "
                        "run keeps its policy and a compressed progress log")
    p.add_argument("--sim", choices=list(SIMULATORS), default="pybullet", help="evaluation simulator (default: pybullet)")
    p.add_argument("--experiments", nargs="+", choices=list(NUMERIC_EXPERIMENTS), default=list(NUMERIC_EXPERIMENTS),
                   help="experiments run on every seed (default: all with numbers)")
    p.add_argument("--quick", action="store_true", help="the experiments' smaller protocols")
    p.add_argument("--parallel", type=int_at_least(1), default=1,
                   help="training runs at a time, sharing the cores (default: 1)")
    p.add_argument("--workers", type=int_at_least(1), default=None, help="evaluation worker processes (default: all cores)")
    p.add_argument("--render", action="store_true",
                   help="only write OUT/README.md and OUT/study.png again from OUT/study.json: no training, no "
                        "evaluation (the tables after a change to how they are drawn)")
    p.set_defaults(func=_main)
