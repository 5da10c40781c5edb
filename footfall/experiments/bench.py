"""`footfall bench`: where training time goes, measured as rates and ratios in one run.

- physics: the same model, batch and threads, random PD targets, no task code;
- task: the training environment's step (planner, observations, rewards, resets) with random
  actions, as physics steps per second (env steps/s x substeps);
- training: samples per second of whole PPO iterations (rollout + update), in one process and
  data-parallel over `procs` processes (training/distributed.py) sharing the batch and the cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
import time
from pathlib import Path

import torch

from footfall.errors import UsageError
from footfall.robot import constants as C


def _rate(fn, repeats: int) -> float:
    fn()  # warm-up (first call allocates per-thread model copies)
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return repeats / (time.perf_counter() - t0)


def _training_rate(rank, task, ppo, iterations: int, out: Path) -> None:
    """Samples/s of `iterations` PPO iterations after one warm-up (one process of a parallel run)."""
    from footfall.training.train import Trainer

    trainer = Trainer(task, ppo, out.parent / "run", rank=rank)
    trainer.learn(1, log=lambda _: None)
    t0 = time.perf_counter()
    last = trainer.learn(iterations, log=lambda _: None)
    wall = time.perf_counter() - t0
    if rank.is_main:
        out.write_text(json.dumps({"samples_per_s": iterations * task.num_envs * ppo.num_steps_per_env / wall,
                                   "update_fraction": 1.0 - last["collect_fraction"]}))


def run_bench(num_envs: int = 1024, steps: int = 50, iterations: int = 3, num_threads: int = 0, ppo=None,
              procs: tuple[int, ...] = (1, 2)) -> dict:
    from footfall.sim.mujoco_batch import MujocoBatch
    from footfall.task.config import TaskConfig
    from footfall.task.env import WalkingEnv
    from footfall.training.ppo_config import PPOConfig

    task = TaskConfig(num_envs=num_envs, num_threads=num_threads)
    sim = MujocoBatch(num_envs, task.controller.control_dt_s, task.physics, num_threads)
    nominal = torch.tensor(C.NOMINAL_POSE_RAD)
    gen = torch.Generator().manual_seed(0)
    physics = _rate(lambda: sim.step(nominal + 0.1 * torch.randn(num_envs, C.NUM_JOINTS, generator=gen)), steps)
    physics_sps = physics * num_envs * sim.substeps

    env = WalkingEnv(task)
    task_rate = _rate(lambda: env.step(0.3 * torch.randn(num_envs, C.NUM_JOINTS, generator=gen)), steps)
    task_sps = task_rate * num_envs * env.sim.substeps

    from footfall.training.distributed import SINGLE, spawn

    training = {}
    for p in procs:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "rate.json"
            if p == 1:
                _training_rate(SINGLE, task, ppo or PPOConfig(), iterations, out)
            else:
                spawn(_training_rate, p, dataclasses.replace(task, num_threads=0), ppo or PPOConfig(), iterations, out)
            training[p] = json.loads(out.read_text())
    first = training[procs[0]]
    train_sps, update_fraction = first["samples_per_s"], first["update_fraction"]
    return {
        "num_envs": num_envs, "threads": sim.num_threads, "substeps": sim.substeps,
        "physics_steps_per_s": physics_sps,
        "task_physics_steps_per_s": task_sps,
        "task_env_steps_per_s": task_rate * num_envs,
        "training_samples_per_s": train_sps,
        "task_over_physics": task_sps / physics_sps,
        "training_over_task_env_steps": train_sps / (task_rate * num_envs),
        "ppo_update_fraction": update_fraction,  # of the last iteration's wall-clock
        "training_samples_per_s_by_procs": {str(p): r["samples_per_s"] for p, r in training.items()},
    }


def _main(args: argparse.Namespace) -> int:
    if args.num_envs < 1 or args.steps < 1 or args.iterations < 1 or min(args.procs) < 1:
        raise UsageError("--num-envs, --steps, --iterations and --procs must be positive")
    if any(args.num_envs % p for p in args.procs):
        raise UsageError(f"--num-envs {args.num_envs} must split evenly over --procs {' '.join(map(str, args.procs))}")
    print(f"benchmarking {args.num_envs} environments ...", flush=True)
    from footfall.cli_config import apply_fields
    from footfall.training.ppo_config import PPOConfig

    r = run_bench(args.num_envs, args.steps, args.iterations, args.threads, apply_fields(args, PPOConfig(), "ppo."),
                  tuple(args.procs))
    print(f"physics only      {r['physics_steps_per_s'] / 1e3:8.1f}k physics steps/s  ({r['threads']} threads)")
    print(f"task (env step)   {r['task_physics_steps_per_s'] / 1e3:8.1f}k physics steps/s  = "
          f"{r['task_env_steps_per_s'] / 1e3:.1f}k env steps/s x {r['substeps']} substeps")
    print(f"training (PPO)    {r['training_samples_per_s'] / 1e3:8.1f}k samples/s, "
          f"{100 * r['ppo_update_fraction']:.0f} % of it in the PPO update")
    base = r["training_samples_per_s_by_procs"][str(args.procs[0])]
    for p, sps in r["training_samples_per_s_by_procs"].items():
        print(f"training, {p} process(es) {sps / 1e3:6.1f}k samples/s  ({sps / base:.2f}x)")
    print(f"ratios: task / physics {r['task_over_physics']:.2f}, "
          f"training samples / task env steps {r['training_over_task_env_steps']:.2f}")
    print(json.dumps(r))
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="measure physics, task and training throughput on this machine",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--num-envs", type=int, default=1024)
    p.add_argument("--steps", type=int, default=50, help="control steps timed per rate (default: 50)")
    p.add_argument("--iterations", type=int, default=3, help="PPO iterations timed (default: 3)")
    p.add_argument("--threads", type=int, default=0, help="physics threads, 0 = all cores")
    p.add_argument("--procs", type=int, nargs="+", default=[1, 2],
                   help="training process counts to time (default: 1 2; the first is the reference)")
    from footfall.cli_config import add_fields
    from footfall.training.ppo_config import PPOConfig

    add_fields(p, PPOConfig(), "ppo.")  # time the training rate under other PPO settings
    p.set_defaults(func=_main)
