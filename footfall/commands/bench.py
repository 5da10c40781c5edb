"""`footfall bench`: physics, task and training throughput on this machine."""

from __future__ import annotations

import argparse
import json

from footfall.commands.train import check_batch
from footfall.errors import UsageError
from footfall.validation import check_config, int_at_least
from footfall.training.bench import run_bench


def _main(args: argparse.Namespace) -> int:
    from footfall.cli_config import apply_fields
    from footfall.training.ppo_config import PPOConfig

    ppo = apply_fields(args, PPOConfig(), "ppo.")
    check_config(ppo, "ppo.")  # the same domains and batch rules as footfall train's
    check_batch(args.num_envs, ppo)
    if any(args.num_envs % p for p in args.procs):
        raise UsageError(f"--num-envs {args.num_envs} must split evenly over --procs {' '.join(map(str, args.procs))}")
    from footfall.robot.spec import load_robot

    from footfall.policies import pair_of

    robot = load_robot(args.robot)  # a wrong robot is refused before anything runs
    walker = args.walker if args.walker is not None else pair_of(robot.name).get("ls")
    print(f"benchmarking {args.num_envs} environments of {args.robot} with {args.planner} ...", flush=True)
    r = run_bench(args.num_envs, args.steps, args.iterations, args.threads, ppo, tuple(args.procs), args.robot,
                  args.planner, walker)
    print(f"{r['robot']}, {r['planner']}, {r['num_envs']} environments, on {r['cpu']}")
    print(f"physics only      {r['physics_steps_per_s'] / 1e3:8.1f}k physics steps/s  ({r['threads']} threads)")
    print(f"task (env step)   {r['task_physics_steps_per_s'] / 1e3:8.1f}k physics steps/s  = "
          f"{r['task_env_steps_per_s'] / 1e3:.1f}k env steps/s x {r['substeps']} substeps")
    print(f"training (PPO)    {r['training_samples_per_s'] / 1e3:8.1f}k samples/s, "
          f"{100 * r['ppo_update_fraction']:.0f} % of it in the PPO update")
    base = r["training_samples_per_s_by_procs"][str(args.procs[0])]
    for p, sps in r["training_samples_per_s_by_procs"].items():
        print(f"training, {p} process(es) {sps / 1e3:6.1f}k samples/s  ({sps / base:.2f}x)")
    u = r["update_network_samples_per_s"]
    print(f"update networks   {u['fp32'] / 1e3:8.1f}k samples/s in fp32, {u['bf16'] / 1e3:.1f}k in bf16 "
          f"(actor + critic, forward and backward, mini-batch {r['update_mini_batch']}, CPU {r['cpu_capability']}); "
          f"auto: {r['precision_auto']}")
    print(f"ratios: task / physics {r['task_over_physics']:.2f}, "
          f"training samples / task env steps {r['training_over_task_env_steps']:.2f}")
    walking = ("" if walker is None else
               f"{r['physics_share_of_task_walking']:.3f} of a task step with {walker} walking, ")
    print(f"the task's own cost: physics is {walking}{r['physics_share_of_task_falling']:.3f} with random "
          f"actions (robots falling)")
    print(json.dumps(r))
    return 0


def add_parser(sub) -> None:
    from footfall.planners import PLANNERS

    p = sub.add_parser("bench", help="measure physics, task and training throughput on this machine",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--num-envs", type=int_at_least(1), default=1024)
    p.add_argument("--steps", type=int_at_least(1), default=50, help="control steps timed per rate (default: 50)")
    p.add_argument("--iterations", type=int_at_least(1), default=3, help="PPO iterations timed (default: 3)")
    p.add_argument("--threads", type=int_at_least(0), default=0, help="physics threads, 0 = all cores")
    p.add_argument("--robot", default="bruce", help="NAME|PATH: the robot to train (default: bruce)")
    p.add_argument("--planner", choices=sorted(PLANNERS), default="ls", help="the task's planner (default: ls)")
    p.add_argument("--walker", default=None,
                   help="a policy of the robot that walks for the physics' share of a walking task step "
                        "(default: the robot's shipped LS policy; left out where it has none)")
    p.add_argument("--procs", type=int_at_least(1), nargs="+", default=[1, 2],
                   help="training process counts to time (default: 1 2; the first is the reference)")
    from footfall.cli_config import add_fields
    from footfall.training.ppo_config import PPOConfig

    add_fields(p, PPOConfig(), "ppo.")  # time the training rate under other PPO settings
    p.set_defaults(func=_main)
