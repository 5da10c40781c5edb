"""The GPU check, one command for a machine with a GPU and `footfall[gpu]`:

    python -m footfall.training.gpu_check --device cuda:0 --out gpu_check.json

1. env steps/s of the MuJoCo Warp backend at 1024, 4096 and 8192 worlds, physics alone (random PD
   set-points) and the whole training task (planner, rewards, observations, resets; random
   actions), in the same run;
2. `footfall train --planner ls --backend warp --device ... --until-bar` from an empty run
   directory: samples and training minutes to the walking bar (or how far it got in
   --train-limit-s, the run's checkpoint saved either way).
Everything goes to --out as JSON and is printed as it is measured.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import torch


def _sync(device: str) -> None:
    if device.startswith("cuda"):
        torch.cuda.synchronize(device)


def env_rates(device: str, worlds: int, steps: int) -> dict:
    """Env steps/s of physics alone and of the task's step, random set-points / actions."""
    from footfall.robot.spec import load_robot
    from footfall.sim.warp_batch import WarpBatch
    from footfall.task.config import TaskConfig
    from footfall.task.env import WalkingEnv

    task = TaskConfig(num_envs=worlds, backend="warp", device=device)
    robot = load_robot(task.robot)
    nominal = torch.tensor(robot.nominal_pose_rad, device=device)

    def rate(step) -> float:
        for _ in range(3):  # compiles and captures first
            step()
        _sync(device)
        t0 = time.perf_counter()
        for _ in range(steps):
            step()
        _sync(device)
        return steps * worlds / (time.perf_counter() - t0)

    sim = WarpBatch(robot, worlds, task.controller.control_dt_s, task.physics_for(robot), device=device)
    physics = rate(lambda: sim.step(nominal + 0.1 * torch.randn(worlds, robot.num_joints, device=device)))
    sim.close()
    env = WalkingEnv(task)
    whole = rate(lambda: env.step(0.3 * torch.randn(worlds, robot.num_joints, device=device)))
    return {"worlds": worlds, "physics_env_steps_per_s": physics, "task_env_steps_per_s": whole}


def train_to_bar(device: str, run_dir: Path, num_envs: int, limit_s: float) -> dict:
    from footfall.controller.policy import read_checkpoint

    cmd = [sys.executable, "-m", "footfall.cli", "train", "--planner", "ls", "--backend", "warp", "--device", device,
           "--num-envs", str(num_envs), "--until-bar", "--iterations", "3000", "--run-dir", str(run_dir)]
    print(" ".join(cmd), flush=True)
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd)
    try:
        proc.wait(timeout=limit_s)
    except subprocess.TimeoutExpired:
        proc.terminate()  # footfall train saves its checkpoint on SIGTERM
        proc.wait()
    meta = read_checkpoint(run_dir / "checkpoint.pt")["meta"] if (run_dir / "checkpoint.pt").is_file() else {}
    bar = meta.get("walking_bar")
    return {"command": " ".join(cmd), "num_envs": num_envs, "wall_s": time.perf_counter() - t0,
            "passed": bar is not None, "walking_bar": bar,
            "iterations": meta.get("iterations"), "samples": meta.get("samples"),
            "training_minutes": None if not meta else meta["wall_clock_s"] / 60}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m footfall.training.gpu_check", description=__doc__.split("\n\n")[0])
    p.add_argument("--device", default="cuda:0")
    p.add_argument("--worlds", type=int, nargs="+", default=[1024, 4096, 8192])
    p.add_argument("--steps", type=int, default=100, help="control steps timed per rate (default: 100)")
    p.add_argument("--train-envs", type=int, default=4096, help="environments of the training run (default: 4096)")
    p.add_argument("--train-limit-s", type=float, default=480.0, help="stop the training run after this (default: 480)")
    p.add_argument("--run-dir", default="runs/gpu_check")
    p.add_argument("--out", default="gpu_check.json")
    args = p.parse_args(argv)
    if Path(args.run_dir).exists():
        p.error(f"--run-dir {args.run_dir} exists: time to walk starts from an empty run directory")
    result = {"device": args.device, "name": torch.cuda.get_device_name(args.device) if args.device.startswith("cuda")
              else "cpu", "rates": []}
    for worlds in args.worlds:
        r = env_rates(args.device, worlds, args.steps)
        result["rates"].append(r)
        print(f"{worlds:6d} worlds: physics {r['physics_env_steps_per_s'] / 1e3:8.1f}k env steps/s, "
              f"whole task {r['task_env_steps_per_s'] / 1e3:8.1f}k", flush=True)
        Path(args.out).write_text(json.dumps(result, indent=1))
    result["training"] = train_to_bar(args.device, Path(args.run_dir), args.train_envs, args.train_limit_s)
    t = result["training"]
    print(f"walking bar: {'passed' if t['passed'] else 'not passed'} after {t['samples']} samples, "
          f"{t['training_minutes']} training minutes" if t["samples"] else "training wrote no checkpoint", flush=True)
    Path(args.out).write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
