"""`footfall bench`: where training time goes, measured as rates and ratios in one run.

- physics: the same model, batch and threads, random PD targets, no task code;
- task: the training environment's step (planner, observations, rewards, resets) with random
  actions, as physics steps per second (env steps/s x substeps);
- the task's own cost: the physics' share of the task's step, timed inside the step (so on the
  same states), under two action sources: the shipped LS policy walking (training once it
  walks) and random actions (robots falling in under a second, a reset at nearly every step:
  training's first iterations at worst);
- the update's networks: forward and backward of actor and critic on one mini-batch, in fp32 and
  in bf16, and what `--ppo.mixed-precision auto` picks here (training/precision.py);
- training: samples per second of whole PPO iterations (rollout + update), in one process and
  data-parallel over `procs` processes (training/distributed.py) sharing the batch and the cores.
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
import time
from pathlib import Path

import torch

from footfall.machine import cpu_name


def _rate(fn, repeats: int) -> float:
    fn()  # warm-up (first call allocates per-thread model copies)
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return repeats / (time.perf_counter() - t0)


def _physics_share(env, act, steps: int) -> float:
    """Fraction of `env.step`'s wall-clock spent in its backend's `step`, with actions from
    act(observation) (the policy's time is not counted)."""
    physics_s = 0.0
    backend_step = env.sim.step

    def timed(*args, **kwargs):
        nonlocal physics_s
        t0 = time.perf_counter()
        try:
            return backend_step(*args, **kwargs)
        finally:
            physics_s += time.perf_counter() - t0

    env.sim.step = timed
    obs, task_s = env.get_observations(), 0.0
    with torch.inference_mode():
        for i in range(steps + 10):  # the first ten warm up (allocations, first touchdowns)
            if i == 10:
                physics_s, task_s = 0.0, 0.0
            actions = act(obs["policy"])
            t0 = time.perf_counter()
            obs = env.step(actions)[0]
            task_s += time.perf_counter() - t0
    env.sim.step = backend_step
    return physics_s / task_s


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
              procs: tuple[int, ...] = (1, 2), robot: str = "bruce", planner: str = "ls",
              walker: str | None = "ls") -> dict:
    """The rates of the module docstring for `robot` training with `planner`; `walker` (a policy of
    that robot) walks for the physics' share of a walking task step, left out where None."""
    from footfall.controller.policy import load_policy
    from footfall.policies import resolve
    from footfall.robot.spec import load_robot
    from footfall.sim.mujoco_batch import MujocoBatch
    from footfall.task.config import TaskConfig
    from footfall.task.env import WalkingEnv
    from footfall.training.ppo_config import PPOConfig

    task = TaskConfig(num_envs=num_envs, num_threads=num_threads, robot=robot, planner=planner)
    robot = load_robot(task.robot)
    sim = MujocoBatch(robot, num_envs, task.controller.control_dt_s, task.physics_for(robot), num_threads)
    nominal = torch.tensor(robot.nominal_pose_rad)
    gen = torch.Generator().manual_seed(0)
    physics = _rate(lambda: sim.step(nominal + 0.1 * torch.randn(num_envs, robot.num_joints, generator=gen)), steps)
    physics_sps = physics * num_envs * sim.substeps

    env = WalkingEnv(task)
    task_rate = _rate(lambda: env.step(0.3 * torch.randn(num_envs, robot.num_joints, generator=gen)), steps)
    task_sps = task_rate * num_envs * env.sim.substeps
    falling = _physics_share(env, lambda _: 0.3 * torch.randn(num_envs, robot.num_joints, generator=gen), steps)
    walking = None if walker is None else _physics_share(WalkingEnv(task), load_policy(resolve(walker)).act, steps)

    from footfall.training.distributed import SINGLE, spawn
    from footfall.training.precision import choose_precision, update_samples_per_s

    ppo = ppo or PPOConfig()
    shapes = ppo.update_shapes(robot.num_joints, num_envs)
    update = {"fp32": update_samples_per_s(False, **shapes), "bf16": update_samples_per_s(True, **shapes, repeats=1),
              "auto": choose_precision("auto", "cpu", **shapes).reason}
    training = {}
    for p in procs:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "rate.json"
            if p == 1:
                _training_rate(SINGLE, task, ppo, iterations, out)
            else:
                spawn(_training_rate, p, dataclasses.replace(task, num_threads=0), ppo, iterations, out)
            training[p] = json.loads(out.read_text())
    first = training[procs[0]]
    train_sps, update_fraction = first["samples_per_s"], first["update_fraction"]
    return {
        "robot": robot.name, "planner": planner,
        "num_envs": num_envs, "threads": sim.num_threads, "substeps": sim.substeps,
        "physics_steps_per_s": physics_sps,
        "task_physics_steps_per_s": task_sps,
        "task_env_steps_per_s": task_rate * num_envs,
        "training_samples_per_s": train_sps,
        "task_over_physics": task_sps / physics_sps,
        "physics_share_of_task_walking": walking,
        "physics_share_of_task_falling": falling,
        "training_over_task_env_steps": train_sps / (task_rate * num_envs),
        "ppo_update_fraction": update_fraction,  # of the last iteration's wall-clock
        "training_samples_per_s_by_procs": {str(p): r["samples_per_s"] for p, r in training.items()},
        "update_mini_batch": shapes["batch"],
        "update_network_samples_per_s": {"fp32": update["fp32"], "bf16": update["bf16"]},
        "precision_auto": update["auto"],
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "cpu": cpu_name(),
    }
