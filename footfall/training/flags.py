"""The flags of `footfall train`, and the configs they make: one definition for the command and for
a study's configurations (experiments/study/config.py), which are `footfall train` flags."""

from __future__ import annotations

import argparse

from footfall.cli_config import add_fields, apply_fields
from footfall.planners import PLANNERS
from footfall.validation import check_config, int_at_least


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    from footfall.task.config import TaskConfig
    from footfall.training.ppo_config import PPOConfig

    parser.add_argument("--planner", choices=PLANNERS, default="ls", help="step planner (default: ls)")
    parser.add_argument("--iterations", type=int_at_least(1), default=None, help="PPO iterations to run (default: --ppo.max-iterations)")
    parser.add_argument("--run-dir", default=None, help="where checkpoints and logs go (default: runs/PLANNER, runs/ROBOT_PLANNER with another --robot)")
    parser.add_argument("--resume", action="store_true", help="continue the checkpoint in --run-dir")
    parser.add_argument("--init-from", metavar="CHECKPOINT", default=None,
                        help="start from another run's networks (fine-tuning); its cost is kept in the metadata")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--keep-every", type=int_at_least(0), default=0,
                        help="also keep checkpoint_NNNNN.pt every N iterations (default: 0, latest only)")
    parser.add_argument("--check-every", type=int_at_least(0), default=25, metavar="N",
                        help="walk the walking bar (footfall check) every N iterations, its figures in the progress "
                            "log; the first pass is kept as checkpoint_bar.pt (default: 25, 0 = never)")
    parser.add_argument("--until-bar", action="store_true", help="stop the run when the walking bar is first passed")
    parser.add_argument("--procs", type=int_at_least(1), default=1,
                        help="data-parallel training processes on this machine, sharing --num-envs and the cores "
                            "(default: 1; across machines use torchrun, docs/training.md)")
    add_fields(parser, TaskConfig(), "", skip=("planner", "seed"))
    add_fields(parser, PPOConfig(), "ppo.")


def configs_from_args(args: argparse.Namespace):
    """(TaskConfig, PPOConfig) from parsed `footfall train` arguments, checked against their domains."""
    from footfall.task.config import TaskConfig
    from footfall.training.ppo_config import PPOConfig

    task = apply_fields(args, TaskConfig(planner=args.planner, seed=args.seed), "")
    ppo = apply_fields(args, PPOConfig(), "ppo.")
    task.validate()
    check_config(ppo, "ppo.")
    return task, ppo
