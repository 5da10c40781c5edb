"""`footfall train`: PPO on the walking task, one process, several (--procs) or under torchrun."""

from __future__ import annotations

import argparse
import contextlib
import os
import shlex
import sys
from pathlib import Path

from footfall.commands.stopping import stop_like_ctrl_c
from footfall.errors import RunError, UsageError
from footfall.io import sole_writer
from footfall.training.flags import add_train_arguments, configs_from_args
from footfall.validation import check_fits_in_memory, check_output_dir

# Measured: about 10.6 KB per environment for the task (its MuJoCo world, controller and task
# tensors), and 142 floats per environment and rollout step in PPO's storage (observations of
# actor and critic, actions, their distribution, values, returns, advantages).
_TASK_BYTES_PER_ENV = 10_000
_STORAGE_BYTES_PER_ENV_STEP = 142 * 4


def default_run_dir(task) -> str:
    """runs/PLANNER, or runs/ROBOT_PLANNER for a robot other than the default one, so that training
    a second robot on its defaults does not meet the first one's run."""
    from footfall.robot.spec import load_robot
    from footfall.task.config import TaskConfig

    if task.robot == TaskConfig.robot:
        return f"runs/{task.planner}"
    return f"runs/{load_robot(task.robot).name}_{task.planner}"


def check_batch(num_envs: int, ppo, share: float = 1.0) -> None:
    """Refuse an iteration's batch that PPO cannot split or this machine cannot hold (`share`: the
    part of the environments that runs here), before anything is built."""
    if num_envs * ppo.num_steps_per_env < ppo.num_mini_batches:
        raise UsageError(f"--ppo.num-mini-batches {ppo.num_mini_batches}: more than the "
                         f"{num_envs * ppo.num_steps_per_env} samples of an iteration")
    per_env = _TASK_BYTES_PER_ENV + _STORAGE_BYTES_PER_ENV_STEP * ppo.num_steps_per_env
    check_fits_in_memory("--num-envs", num_envs, num_envs * share * per_env)


def _main(args: argparse.Namespace) -> int:
    from footfall.training.distributed import from_torchrun

    task, ppo = configs_from_args(args)
    iterations = args.iterations if args.iterations is not None else ppo.max_iterations
    if args.until_bar and not args.check_every:
        raise UsageError("--until-bar needs --check-every N > 0")
    # the memory of this machine holds its processes' part of the environments (under torchrun),
    # and none of them with Warp on a GPU
    here = int(os.environ.get("LOCAL_WORLD_SIZE", 1)) / int(os.environ.get("WORLD_SIZE", 1))
    check_batch(task.num_envs, ppo, here if task.device == "cpu" else 0.0)
    run_dir = check_output_dir(args.run_dir or default_run_dir(task), "--run-dir")
    command = "footfall " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    kwargs = dict(resume=args.resume, command=command, keep_every=args.keep_every, init_from=args.init_from,
                  check_every=args.check_every, until_bar=args.until_bar)
    rank = from_torchrun()
    if rank is not None and args.procs > 1:
        raise UsageError("under torchrun the processes come from torchrun: leave --procs at 1")
    if task.num_envs % (args.procs if rank is None else rank.world_size):
        raise UsageError(f"--num-envs {task.num_envs} does not split evenly over the processes")
    with sole_writer(run_dir, "--run-dir") if rank is None or rank.is_main else contextlib.nullcontext():
        return _run(args.procs, rank, task, ppo, run_dir, iterations, kwargs)  # rank 0 alone writes there


def _run(procs: int, rank, task, ppo, run_dir: Path, iterations: int, kwargs: dict) -> int:
    from footfall.training.distributed import RankFailed, lost_peers, spawn

    stop_like_ctrl_c()
    try:
        if procs > 1:
            spawn(_train_process, procs, task, ppo, run_dir, iterations, kwargs)
        else:
            _train_process(rank, task, ppo, run_dir, iterations, kwargs)
    except KeyboardInterrupt:
        return 130
    except RankFailed as err:
        raise RunError(f"{err}; {_resume_hint(run_dir)}") from None
    except RuntimeError as err:  # under torchrun: this process lost the others
        if rank is None or not lost_peers(err):
            raise
        hint = _resume_hint(run_dir) if rank.is_main else "process 0 keeps the run's checkpoint"
        raise RunError(f"process {rank.rank} of {rank.world_size} lost the others "
                       f"({str(err).splitlines()[0]}); {hint}") from None
    print(f"saved {run_dir / 'checkpoint.pt'}")
    return 0


def _resume_hint(run_dir: Path) -> str:
    """The checkpoint a failed run leaves to go on from (saves are atomic: it is whole)."""
    from footfall.controller.policy import read_checkpoint
    from footfall.errors import PolicyError
    from footfall.training.train import CHECKPOINT

    try:
        iteration = read_checkpoint(run_dir / CHECKPOINT)["meta"]["iterations"]
    except PolicyError:
        return "no checkpoint was saved yet: start the run again"
    return f"{run_dir / CHECKPOINT} (iteration {iteration}) is the last checkpoint, safe to go on from with --resume"


def _train_process(rank, task, ppo, run_dir, iterations, kwargs) -> None:
    """One training process (the only one, a spawned one, or one of torchrun's)."""
    from footfall.training.distributed import SINGLE
    from footfall.training.train import Trainer

    rank = rank or SINGLE
    if rank.world_size > 1:
        stop_like_ctrl_c()  # a spawned process starts with the launcher's dispositions
    trainer = Trainer(task, ppo, run_dir, rank=rank, **kwargs)
    if rank.is_main:
        print(f"training {task.planner} planner: {task.num_envs} envs x {ppo.num_steps_per_env} steps over "
              f"{rank.world_size} process(es), {trainer.env.sim.num_threads} physics thread(s) each, run dir {run_dir}; "
              f"{trainer.precision.reason}", flush=True)
    trainer.learn(iterations, log=lambda line: print(line, flush=True))


def add_parser(sub) -> None:
    train = sub.add_parser("train", help="train a walking policy with PPO in batched MuJoCo",
                           description="Train a policy with rsl_rl PPO. Every config field is a flag below.")
    add_train_arguments(train)
    train.set_defaults(func=_main)
