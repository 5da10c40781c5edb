"""`footfall curves RUN_DIR ...`: training curves and each run's time to the walking bar."""

from __future__ import annotations

import argparse
from pathlib import Path

from footfall.training.curves import plot_curves, read_progress, time_to_walk_table
from footfall.validation import check_output_file


def _main(args: argparse.Namespace) -> int:
    check_output_file(args.out, "--out")
    runs = {Path(d).name: read_progress(d) for d in args.run_dirs}
    print(time_to_walk_table(runs))
    print(f"wrote {plot_curves(runs, args.out)}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("curves", help="plot training curves of one or more runs",
                       description="Mean reward, episode length, velocity and footstep errors against samples "
                                   "and wall-clock time, from each run's progress.jsonl; prints each run's time to "
                                   "the walking bar (footfall train --check-every) and the median.")
    p.add_argument("run_dirs", nargs="+", help="run directories written by `footfall train`")
    p.add_argument("--out", default="training_curves.png", help="PNG to write (default: training_curves.png)")
    p.set_defaults(func=_main)
