"""`footfall train`: PPO on the walking task, one process, several (--procs) or under torchrun."""

from __future__ import annotations

import argparse
import shlex
import signal
import sys

from footfall.cli_config import add_fields, apply_fields
from footfall.errors import UsageError
from footfall.planners import PLANNERS
from footfall.validation import check_config, check_output_dir, int_at_least


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def configs_from_args(args: argparse.Namespace):
    """(TaskConfig, PPOConfig) from parsed `footfall train` arguments, checked against their domains."""
    from footfall.task.config import TaskConfig
    from footfall.training.ppo_config import PPOConfig

    task = apply_fields(args, TaskConfig(planner=args.planner, seed=args.seed), "")
    ppo = apply_fields(args, PPOConfig(), "ppo.")
    task.validate()
    check_config(ppo, "ppo.")
    return task, ppo


def _main(args: argparse.Namespace) -> int:
    from footfall.training.distributed import from_torchrun, spawn

    task, ppo = configs_from_args(args)
    iterations = args.iterations if args.iterations is not None else ppo.max_iterations
    if args.until_bar and not args.check_every:
        raise UsageError("--until-bar needs --check-every N > 0")
    if task.num_envs * ppo.num_steps_per_env < ppo.num_mini_batches:
        raise UsageError(f"--ppo.num-mini-batches {ppo.num_mini_batches}: more than the "
                         f"{task.num_envs * ppo.num_steps_per_env} samples of an iteration")
    run_dir = check_output_dir(args.run_dir or f"runs/{task.planner}", "--run-dir")
    command = "footfall " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    kwargs = dict(resume=args.resume, command=command, keep_every=args.keep_every, init_from=args.init_from,
                  check_every=args.check_every, until_bar=args.until_bar)
    rank = from_torchrun()
    if rank is not None and args.procs > 1:
        raise UsageError("under torchrun the processes come from torchrun: leave --procs at 1")
    if task.num_envs % (args.procs if rank is None else rank.world_size):
        raise UsageError(f"--num-envs {task.num_envs} does not split evenly over the processes")
    # A kill (or a batch scheduler) saves like Ctrl-C; SIGINT too in a background job (nohup ... &),
    # which starts with SIGINT ignored.
    signal.signal(signal.SIGTERM, _interrupt)
    signal.signal(signal.SIGINT, _interrupt)
    try:
        if args.procs > 1:
            spawn(_train_process, args.procs, task, ppo, run_dir, iterations, kwargs)
        else:
            _train_process(rank, task, ppo, run_dir, iterations, kwargs)
    except KeyboardInterrupt:
        return 130
    print(f"saved {run_dir / 'checkpoint.pt'}")
    return 0


def _train_process(rank, task, ppo, run_dir, iterations, kwargs) -> None:
    """One training process (the only one, a spawned one, or one of torchrun's)."""
    from footfall.training.distributed import SINGLE
    from footfall.training.train import Trainer

    rank = rank or SINGLE
    if rank.world_size > 1:
        # a spawned process starts with the launcher's dispositions (SIGINT ignored in a background job)
        signal.signal(signal.SIGINT, _interrupt)
        signal.signal(signal.SIGTERM, _interrupt)
    trainer = Trainer(task, ppo, run_dir, rank=rank, **kwargs)
    if rank.is_main:
        print(f"training {task.planner} planner: {task.num_envs} envs x {ppo.num_steps_per_env} steps over "
              f"{rank.world_size} process(es), {trainer.env.sim.num_threads} physics thread(s) each, run dir {run_dir}",
              flush=True)
    trainer.learn(iterations, log=lambda line: print(line, flush=True))


def add_parser(sub) -> None:
    from footfall.task.config import TaskConfig
    from footfall.training.ppo_config import PPOConfig

    train = sub.add_parser("train", help="train a walking policy with PPO in batched MuJoCo",
                           description="Train a policy with rsl_rl PPO. Every config field is a flag below.")
    train.add_argument("--planner", choices=PLANNERS, default="ls", help="step planner (default: ls)")
    train.add_argument("--iterations", type=int_at_least(1), default=None, help="PPO iterations to run (default: --ppo.max-iterations)")
    train.add_argument("--run-dir", default=None, help="where checkpoints and logs go (default: runs/PLANNER)")
    train.add_argument("--resume", action="store_true", help="continue the checkpoint in --run-dir")
    train.add_argument("--init-from", metavar="CHECKPOINT", default=None,
                       help="start from another run's networks (fine-tuning); its cost is kept in the metadata")
    train.add_argument("--seed", type=int, default=1)
    train.add_argument("--keep-every", type=int_at_least(0), default=0,
                       help="also keep checkpoint_NNNNN.pt every N iterations (default: 0, latest only)")
    train.add_argument("--check-every", type=int_at_least(0), default=25, metavar="N",
                       help="walk the walking bar (footfall check) every N iterations, its figures in the progress "
                            "log; the first pass is kept as checkpoint_bar.pt (default: 25, 0 = never)")
    train.add_argument("--until-bar", action="store_true", help="stop the run when the walking bar is first passed")
    train.add_argument("--procs", type=int_at_least(1), default=1,
                       help="data-parallel training processes on this machine, sharing --num-envs and the cores "
                            "(default: 1; across machines use torchrun, see README)")
    add_fields(train, TaskConfig(), "", skip=("planner", "seed"))
    add_fields(train, PPOConfig(), "ppo.")
    train.set_defaults(func=_main)
