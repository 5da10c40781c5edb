"""`footfall curves RUN_DIR ...`: training curves and each run's time to the walking bar."""

from __future__ import annotations

import argparse
from pathlib import Path

from footfall.training.curves import caption, plot_curves, read_run, time_to_walk_table
from footfall.validation import check_output_file, number_at_least


def _main(args: argparse.Namespace) -> int:
    check_output_file(args.out, "--out")
    runs = {Path(d).name: read_run(d) for d in args.run_dirs}
    print(time_to_walk_table({name: run.rows for name, run in runs.items()}, args.samples_per_s))
    print(f"wrote {plot_curves(runs, args.out, args.samples_per_s)}")
    print(f"caption: *{caption(runs, args.samples_per_s)}*")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("curves", help="plot training curves of one or more runs",
                       description="Mean reward, episode length, velocity and footstep errors and the walking "
                                   "bar's criteria (each with its planner's limit) against samples, or against "
                                   "minutes at a benched rate, from each run's progress.jsonl; prints each run's "
                                   "time to the walking bar (footfall train --check-every), the median and the "
                                   "figure's one-line caption.")
    p.add_argument("run_dirs", nargs="+", help="run directories written by `footfall train`")
    p.add_argument("--out", default="training_curves.png", help="PNG to write (default: training_curves.png)")
    p.add_argument("--samples-per-s", type=number_at_least(1.0), default=None, metavar="RATE",
                   help="x axis in minutes at this training rate (samples/s, as `footfall bench` measures it) "
                        "instead of in samples; the runs' own clocks are never the axis (runs side by side "
                        "share the cores)")
    p.set_defaults(func=_main)
