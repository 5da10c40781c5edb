"""The `footfall` command."""

from __future__ import annotations

import argparse
import shlex
import signal
import sys

from footfall.cli_config import add_fields, apply_fields
from footfall.errors import FootfallError, UsageError
from footfall.validation import check_config, check_output_dir
from footfall.planners import PLANNERS


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (the full usage is in --help)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _train(args: argparse.Namespace) -> int:
    from footfall.task.config import TaskConfig
    from footfall.training.distributed import from_torchrun, spawn
    from footfall.training.ppo_config import PPOConfig

    task = apply_fields(args, TaskConfig(planner=args.planner, seed=args.seed), "")
    ppo = apply_fields(args, PPOConfig(), "ppo.")
    task.validate()
    check_config(ppo, "ppo.")
    iterations = args.iterations if args.iterations is not None else ppo.max_iterations
    for flag, value, low in (("--iterations", iterations, 1), ("--check-every", args.check_every, 0),
                             ("--procs", args.procs, 1), ("--keep-every", args.keep_every, 0)):
        if value < low:
            raise UsageError(f"{flag} {value}: must be >= {low}")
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


def _export(args: argparse.Namespace) -> int:
    from footfall.controller.policy import export_policy

    paths = export_policy(args.checkpoint, check_output_dir(args.out, "--out"), onnx=args.onnx)
    print("wrote " + ", ".join(map(str, paths)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from footfall.task.config import TaskConfig
    from footfall.training.ppo_config import PPOConfig

    parser = _Parser(prog="footfall", description="Learned bipedal walking on planned footsteps (BRUCE).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    train = sub.add_parser("train", help="train a walking policy with PPO in batched MuJoCo",
                           description="Train a policy with rsl_rl PPO. Every config field is a flag below.")
    train.add_argument("--planner", choices=PLANNERS, default="ls", help="step planner (default: ls)")
    train.add_argument("--iterations", type=int, default=None, help="PPO iterations to run (default: --ppo.max-iterations)")
    train.add_argument("--run-dir", default=None, help="where checkpoints and logs go (default: runs/PLANNER)")
    train.add_argument("--resume", action="store_true", help="continue the checkpoint in --run-dir")
    train.add_argument("--init-from", metavar="CHECKPOINT", default=None,
                       help="start from another run's networks (fine-tuning); its cost is kept in the metadata")
    train.add_argument("--seed", type=int, default=1)
    train.add_argument("--keep-every", type=int, default=0,
                       help="also keep checkpoint_NNNNN.pt every N iterations (default: 0, latest only)")
    train.add_argument("--check-every", type=int, default=25, metavar="N",
                       help="walk the walking bar (footfall check) every N iterations, its figures in the progress "
                            "log; the first pass is kept as checkpoint_bar.pt (default: 25, 0 = never)")
    train.add_argument("--until-bar", action="store_true", help="stop the run when the walking bar is first passed")
    train.add_argument("--procs", type=int, default=1,
                       help="data-parallel training processes on this machine, sharing --num-envs and the cores "
                            "(default: 1; across machines use torchrun, see README)")
    add_fields(train, TaskConfig(), "", skip=("planner", "seed"))
    add_fields(train, PPOConfig(), "ppo.")
    train.set_defaults(func=_train)

    export = sub.add_parser("export", help="write a checkpoint's policy (weights, normaliser, metadata) for shipping",
                            description="Writes OUT/policy.pt (actor and normaliser only) and OUT/policy.json; "
                                        "with --onnx also OUT/policy.onnx for a robot's own controller.")
    export.add_argument("checkpoint")
    export.add_argument("--out", required=True, help="directory, e.g. footfall/policies/ls")
    export.add_argument("--onnx", action="store_true",
                        help="also write policy.onnx: obs (B, OBS_DIM) -> actions (B, 10), normaliser folded in "
                             "(needs the onnx package: pip install -e \".[onnx]\")")
    export.set_defaults(func=_export)

    from footfall.experiments import bench, check, curves, eval, play, report
    check.add_parser(sub)
    play.add_parser(sub)
    eval.add_parser(sub)
    report.add_parser(sub)
    curves.add_parser(sub)
    bench.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except FootfallError as err:
        print(f"footfall {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # during start-up; long work catches its own and saves first
        print(f"footfall {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
