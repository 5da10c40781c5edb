"""`footfall train`: rsl_rl PPO on the walking task, with checkpoints, resume and a progress line.

A run directory holds `checkpoint.pt` (latest, atomic, every `save_interval` iterations and on
Ctrl-C), `progress.jsonl` (one line of figures per iteration, for plots) and `tb/` (TensorBoard).

`init_from` starts a new run from another run's networks and optimiser (fine-tuning, e.g. a LIPM
policy from a walking LS policy). Its counters start at zero and the parent's are kept in
`meta["init_from"]`, so a policy's full training cost stays on record; a command the parent was
never given starts with its own normaliser statistics (training/fine_tune.py).

Time-to-walk is measured by the trainer itself: every `check_every` iterations the current policy
walks the walking bar (`footfall check`'s commands and criteria) and its figures go to the progress
row (`bar/...`). The check's cost is kept apart from the training time (`check_wall_clock_s`). The
first pass is recorded in `meta["walking_bar"]` (iteration, samples, training seconds) and its
checkpoint kept as `checkpoint_bar.pt`; `until_bar` ends the run there.

With a `Rank` of several processes (training.distributed) each steps num_envs / world_size
environments; rank 0 writes the files and runs the checks.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import signal
import threading
import time
from collections import deque
from pathlib import Path

import torch
from rsl_rl.algorithms import PPO
from torch.utils.tensorboard import SummaryWriter

from footfall.controller.observations import layout_id, obs_dim
from footfall.controller.policy_meta import PolicyMeta
from footfall.controller.policy import (FORMAT, checkpoint_robot, policy_from_checkpoint, read_checkpoint,
                                       robot_record, save_atomic)
from footfall.errors import PolicyError
from footfall.io import append_line, git_commit, read_jsonl, write_atomic
from footfall.planners import planner_reading
from footfall.robot.spec import load_robot
from footfall.task.config import TaskConfig
from footfall.task.env import WalkingEnv
from footfall.training.distributed import SINGLE, Rank, broadcast_flag, threads_per_process
from footfall.training.fine_tune import fit_normaliser_to_new_commands
from footfall.training.ppo_config import PPOConfig
from footfall.training.run_files import CHECKPOINT, is_lean
from footfall.training.precision import choose_precision
from footfall.training.symmetry_update import LeanSymmetry

BAR_CHECKPOINT = "checkpoint_bar.pt"
# Decorrelates the processes of a data-parallel run; rank 0 keeps the run's own seed.
_RANK_SEED_STRIDE = 7919


def policy_meta(task: TaskConfig, ppo: PPOConfig) -> dict:
    """What a checkpoint records so that evaluation can run it without the training code's config
    (controller/policy_meta.py): the task as trained, filled in for its robot, stored once."""
    robot = load_robot(task.robot)
    return {
        "robot": robot_record(robot),
        "planner_reading": planner_reading(task.planner),
        "obs_layout": layout_id(robot.num_joints),
        "obs_dim": obs_dim(robot.num_joints),
        "joints": list(robot.joint_names),
        "task": task.for_robot(robot).record(),
        "ppo": dataclasses.asdict(ppo),
        "torch": str(torch.__version__),  # a plain str: checkpoints hold tensors and plain data only
    }


# Settings a resumed run may change: they do not alter what is learned.
_RESUMABLE = {"task.num_threads", "task.device", "ppo.max_iterations", "ppo.save_interval", "ppo.mixed_precision"}


def recorded_ppo(meta: dict) -> dict:
    """A checkpoint's PPO config, with the fields it predates as the code then had them: a critic
    of the actor's size."""
    ppo = meta["ppo"]
    return {"critic_hidden_dims": ppo["hidden_dims"], **ppo}


def _config_changes(old_meta: dict, new_meta: dict, default_meta: dict | None = None) -> list[str]:
    """Flattened config keys ('task.rewards.base_height', ...) whose values differ. A key the old
    run does not have (a field added since) is no change at its default: fields are added with
    defaults that keep what the code did before."""
    def flat(d, prefix):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from flat(v, f"{prefix}{k}.")
            else:
                yield f"{prefix}{k}", list(v) if isinstance(v, tuple) else v
    old = dict(flat({"task": old_meta["task"], "ppo": recorded_ppo(old_meta)}, ""))
    new = dict(flat({"task": new_meta["task"], "ppo": new_meta["ppo"]}, ""))
    default = dict(flat({"task": default_meta["task"], "ppo": default_meta["ppo"]}, "")) if default_meta else {}
    return sorted(k for k in old.keys() | new.keys() if k not in _RESUMABLE and not _same(old.get(k), new.get(k))
                  and not (k not in old and k in default and new[k] == default[k]))


def _same(old, new) -> bool:
    """Equal, or one number recorded before settings became per joint and the same for every joint now."""
    if isinstance(old, (int, float)) and isinstance(new, list) and new:
        return all(x == old for x in new)
    return old == new


def _fmt_duration(seconds: float) -> str:
    seconds = int(max(seconds, 0))
    return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m" if seconds >= 3600 else f"{seconds // 60}m{seconds % 60:02d}s"


def _fmt_figure(value: float | None, spec: str, unit: str = "", why: str = "") -> str:
    """A figure of a progress line; nan (nothing was measured) as `-`, then why where given."""
    if value is None or math.isnan(value):
        return "-" + (f" ({why})" if why else "")
    return f"{value:{spec}}" + (f" {unit}" if unit else "")


@contextlib.contextmanager
def deferred_interrupts():
    """Hold Ctrl-C and SIGTERM until the block ends, then deliver them. A KeyboardInterrupt raised
    inside TensorBoard's writer (its queue lock) makes the writer's close hang forever, and one
    raised inside a save loses the checkpoint being written."""
    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread receives signals
        return
    pending: list[int] = []
    previous = {s: signal.signal(s, lambda signum, _frame: pending.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            if handler is not None:  # None: a handler not installed from Python, which cannot be put back
                signal.signal(s, handler)
        if pending:
            signal.raise_signal(pending[0])  # through the handler that was in place


class Trainer:
    def __init__(self, task: TaskConfig, ppo: PPOConfig, run_dir: Path, resume: bool = False,
                 command: str = "", keep_every: int = 0, init_from: str | Path | None = None,
                 check_every: int = 0, until_bar: bool = False, rank: Rank = SINGLE):
        self.task, self.ppo, self.run_dir, self.keep_every = task, ppo, Path(run_dir), keep_every
        self.check_every, self.until_bar, self.rank = check_every, until_bar, rank
        if task.num_envs % rank.world_size:
            raise PolicyError(f"--num-envs {task.num_envs} does not split evenly over {rank.world_size} processes")
        ckpt_path = self.run_dir / CHECKPOINT
        loaded = parent = None
        if resume and init_from is not None:
            raise PolicyError("--resume continues a run; --init-from starts one: pass only one")
        if init_from is not None:
            parent = read_checkpoint(init_from)
            checkpoint_robot(parent["meta"], init_from, load_robot(task.robot))
            if "critic_state_dict" not in parent:
                raise PolicyError(f"--init-from {init_from}: an exported policy (actor only); fine-tuning "
                                  f"starts from a training checkpoint (a run's checkpoint.pt)")
            parent_ppo = recorded_ppo(parent["meta"])
            for key in ("hidden_dims", "critic_hidden_dims", "activation"):
                theirs = parent_ppo[key]
                if json.dumps(theirs) != json.dumps(getattr(ppo, key)):  # a tuple and a list alike
                    value = " ".join(map(str, theirs)) if isinstance(theirs, (list, tuple)) else theirs
                    raise PolicyError(f"{init_from} has another network ({key} {theirs}): fine-tune it "
                                      f"with --ppo.{key.replace('_', '-')} {value}")
        if resume:
            loaded = read_checkpoint(ckpt_path)
            if is_lean(loaded):
                raise PolicyError(f"{ckpt_path} was kept lean when its run finished (its policy only, no critic or "
                                  f"optimiser): nothing to resume")
            checkpoint_robot(loaded["meta"], ckpt_path, load_robot(task.robot))
            if PolicyMeta.read(loaded["meta"]).planner != task.planner:
                raise PolicyError(f"{ckpt_path} was trained with planner {PolicyMeta.read(loaded['meta']).planner!r}, "
                                  f"not {task.planner!r}")
            if loaded["meta"].get("planner_reading") != planner_reading(task.planner):
                raise PolicyError(f"{ckpt_path} was trained on another reading of the {task.planner} planner; "
                                  f"start a new run (--init-from {ckpt_path} to fine-tune it)")
            defaults = policy_meta(TaskConfig(planner=task.planner, robot=task.robot, seed=task.seed), PPOConfig())
            changed = _config_changes(loaded["meta"], policy_meta(task, ppo), defaults)
            if changed:
                raise PolicyError(f"resume with the run's own settings; these differ: {', '.join(changed)}")
        if not resume and ckpt_path.exists():
            raise PolicyError(f"{ckpt_path} exists: pass --resume to continue it or choose another --run-dir")
        torch.manual_seed(task.seed)  # the same initial networks in every process
        local = task
        threads = task.num_threads or (threads_per_process(rank) if rank.world_size > 1 else 0)
        if threads:
            # torch's update threads too: runs side by side with one physics thread each and torch's
            # default pool of every core spin on each other's cores (0.8k instead of 5.6k samples/s).
            torch.set_num_threads(threads)
        if rank.world_size > 1:
            # one process per GPU when several are there: cuda means this process's own
            device = f"cuda:{rank.rank % rank.local_world_size}" if task.device == "cuda" else task.device
            local = dataclasses.replace(task, num_envs=task.num_envs // rank.world_size, num_threads=threads,
                                        seed=task.seed + _RANK_SEED_STRIDE * rank.rank, device=device)
        start = loaded if loaded is not None else parent  # the checkpoint this run starts from, if any
        if start is not None:
            # A policy that walks rarely falls, so episodes restarted together would stay in lock-step
            # and every iteration's batch would be one phase of them.
            local = dataclasses.replace(local, random_episode_start=True)
        self.env = WalkingEnv(local, curriculum=loaded.get("curriculum") if loaded is not None else None)
        self.precision = choose_precision(ppo.mixed_precision, self.env.device,
                                          **ppo.update_shapes(self.env.robot.num_joints, local.num_envs))
        rsl_cfg = ppo.rsl_rl_dict(self.precision.mixed_precision)
        if rank.world_size > 1:
            rsl_cfg["multi_gpu"] = {"global_rank": rank.rank, "local_rank": rank.rank, "world_size": rank.world_size}
        with contextlib.redirect_stdout(io.StringIO()):  # rsl_rl prints both networks
            self.alg = PPO.construct_algorithm(self.env.get_observations(), self.env, rsl_cfg, str(self.env.device))
        if self.alg.symmetry is not None:
            self.alg.symmetry = LeanSymmetry(self.alg.symmetry, self.alg.critic, ppo.symmetry_critic)
        self.meta = policy_meta(task, ppo)
        self.meta.update(command=command, git_commit=git_commit(), iterations=0, samples=0, wall_clock_s=0.0,
                         check_wall_clock_s=0.0, procs=rank.world_size, precision=self.precision.record())
        if loaded is not None:
            self.alg.load(loaded, None, True)
            for key in ("iterations", "samples", "wall_clock_s", "check_wall_clock_s", "walking_bar"):
                if key in loaded["meta"]:
                    self.meta[key] = loaded["meta"][key]
            self.meta["command"] = loaded["meta"].get("command", "") + " && " + command
            if "init_from" in loaded["meta"]:
                self.meta["init_from"] = loaded["meta"]["init_from"]
        if parent is not None:
            widened = fit_normaliser_to_new_commands(parent, task)
            self.alg.load(parent, None, True)
            pm = parent["meta"]
            self.meta["init_from"] = {"path": str(init_from), "planner": PolicyMeta.read(pm).planner,
                                      "command": pm.get("command", ""),
                                      **{k: pm[k] for k in ("iterations", "samples", "wall_clock_s")},
                                      "init_from": pm.get("init_from"), "new_commands": widened}
        if start is not None and "walking_bar" in start["meta"]:
            self._walks()  # a resumed run, or a fine-tune of a gait that walks, refines it from here
        if rank.world_size > 1:
            self.alg.broadcast_parameters()
            torch.manual_seed(task.seed + _RANK_SEED_STRIDE * rank.rank)  # independent action noise
        if rank.is_main:
            self.run_dir.mkdir(parents=True, exist_ok=True)

    def checkpoint(self) -> dict:
        return {"format": FORMAT, "meta": dict(self.meta), "curriculum": self.env.curriculum_state(), **self.alg.save()}

    def save(self) -> Path:
        path = self.run_dir / CHECKPOINT
        if not self.rank.is_main:
            return path
        ckpt = self.checkpoint()
        save_atomic(ckpt, path)
        it = self.meta["iterations"]
        if self.keep_every and it % self.keep_every == 0:
            save_atomic(ckpt, self.run_dir / f"checkpoint_{it:05d}.pt")
        return path

    def learn(self, iterations: int, log=print) -> dict:
        env, alg, n, main = self.env, self.alg, self.env.num_envs, self.rank.is_main
        report = log  # every process names its own faulty worlds
        if not main:
            log = lambda _: None  # noqa: E731
        writer = SummaryWriter(str(self.run_dir / "tb")) if main else None
        progress = self._open_progress() if main else None
        ep_reward, ep_length = torch.zeros(n, device=env.device), torch.zeros(n, device=env.device)
        done_rewards, done_lengths = deque(maxlen=200), deque(maxlen=200)
        self._first_iteration, self._first_wall = self.meta["iterations"], self.meta["wall_clock_s"]
        obs = env.get_observations()
        alg.train_mode()
        last = {}
        try:
            for _ in range(iterations):
                t0 = time.perf_counter()
                sums: dict[str, float] = {}
                counts: dict[str, int] = {}
                with torch.inference_mode():
                    for _ in range(self.ppo.num_steps_per_env):
                        actions = alg.act(obs)
                        obs, reward, done, extras = env.step(actions)
                        alg.process_env_step(obs, reward, done, extras)
                        for world, fault in extras.get("retired", {}).items():
                            report(f"world {n * self.rank.rank + world} taken out of training: its simulation "
                                   f"fails again right after every reset; {fault}")
                        for key, value in extras["log"].items():
                            sums[key] = sums.get(key, 0.0) + float(value)
                            counts[key] = counts.get(key, 0) + 1
                        ep_reward += reward
                        ep_length += 1
                        ids = done.nonzero().squeeze(-1)
                        done_rewards.extend(ep_reward[ids].tolist())
                        done_lengths.extend(ep_length[ids].tolist())
                        ep_reward[ids] = 0.0
                        ep_length[ids] = 0.0
                    t_collect = time.perf_counter() - t0
                    alg.compute_returns(obs)
                losses = alg.update()
                t_iter = time.perf_counter() - t0
                samples = n * self.ppo.num_steps_per_env * self.rank.world_size
                self.meta["iterations"] += 1
                self.meta["samples"] += samples
                self.meta["wall_clock_s"] += t_iter
                it = self.meta["iterations"]
                # Episode and environment figures are this process's share of the environments.
                means = {k: sums[k] / counts[k] for k in sums}
                means["metrics/nonfinite_resets"] = sums.get("metrics/nonfinite_resets", 0.0)  # a count, not a mean
                means["metrics/falls"] = sums.get("metrics/falls", 0.0)
                last = {
                    "iteration": it, "samples": self.meta["samples"], "wall_clock_s": round(self.meta["wall_clock_s"], 2),
                    "samples_per_s": samples / t_iter, "collect_fraction": t_collect / t_iter,
                    "mixed_precision": self.precision.mixed_precision,
                    "mean_reward": sum(done_rewards) / len(done_rewards) if done_rewards else float("nan"),
                    "mean_episode_length_s": (sum(done_lengths) / len(done_lengths) * env.dt_s) if done_lengths else float("nan"),
                    "action_std": float(alg.get_policy().output_std.detach().mean()), "learning_rate": alg.learning_rate,
                    **{f"loss/{k}": float(v) for k, v in losses.items()}, **means,
                }
                stop = False
                if self.check_every and it % self.check_every == 0:
                    passed = broadcast_flag(self._check(last, log) if main else False, self.rank)
                    if passed:
                        self._walks()
                    stop = passed and self.until_bar
                with deferred_interrupts():
                    log(self._progress_line(last, iterations))
                    if it % self.ppo.save_interval == 0 or stop:
                        self.save()
                    if main:
                        for key, value in last.items():
                            if key != "iteration":
                                writer.add_scalar(key, value, it)
                        # after the checkpoint: a resume from it never repeats a row
                        append_line(progress, json.dumps(last) + "\n")
                if stop:
                    log(f"stopping at the walking bar (--until-bar): {self.run_dir / BAR_CHECKPOINT}")
                    break
        except KeyboardInterrupt:
            with deferred_interrupts():
                path = self.save()
            log(f"interrupted: saved {path} at iteration {self.meta['iterations']}")
            raise
        finally:
            if main:
                writer.close()
                progress.close()
        self.save()
        return last

    def _walks(self) -> None:
        """The policy has passed the walking bar: from here on the update refines it."""
        if self.ppo.walking_desired_kl:
            self.alg.desired_kl = self.ppo.walking_desired_kl

    def _open_progress(self):
        """progress.jsonl for appending, without rows past the checkpoint being resumed (a run killed
        between two checkpoints wrote them; they are trained again)."""
        path = self.run_dir / "progress.jsonl"
        if path.is_file():
            kept = [r for r in read_jsonl(path) if r.get("iteration", math.inf) <= self.meta["iterations"]]
            text = "".join(json.dumps(r) + "\n" for r in kept)
            write_atomic(path, lambda tmp: Path(tmp).write_text(text))
        return open(path, "ab", buffering=0)  # each row on disk at once, or cut back (append_line)

    def _check(self, row: dict, log) -> bool:
        """Walk the walking bar with the current policy; add its figures to the progress row and
        record the first pass. Returns whether it passed."""
        from footfall.evaluation.walking_bar import bar_figures, run_check, walking_bar

        t0 = time.perf_counter()
        ckpt = self.checkpoint()
        checks = walking_bar(run_check(policy_from_checkpoint(ckpt, "the current policy")))
        figures = bar_figures(checks)
        spent = time.perf_counter() - t0
        self.meta["check_wall_clock_s"] += spent
        row.update(figures, check_s=spent)
        passed = bool(figures["bar/passed"])
        if passed and "walking_bar" not in self.meta:
            self.meta["walking_bar"] = {k: self.meta[k] for k in ("iterations", "samples", "wall_clock_s")}
            ckpt["meta"] = dict(self.meta)  # the same weights, now with their pass on record
            save_atomic(ckpt, self.run_dir / BAR_CHECKPOINT)
            log(f"walking bar passed at iteration {row['iteration']}: {row['samples'] / 1e6:.2f} M samples, "
                f"{self.meta['wall_clock_s'] / 60:.1f} training minutes (checks {self.meta['check_wall_clock_s']:.0f} s "
                f"apart); kept {self.run_dir / BAR_CHECKPOINT}")
        return passed

    def _progress_line(self, s: dict, iterations: int) -> str:
        done = s["iteration"] - self._first_iteration
        eta = (iterations - done) * (s["wall_clock_s"] - self._first_wall) / max(done, 1)
        # before the first episode ends (and in an iteration without a touchdown) there is no figure: `-`
        return (f"it {s['iteration']:5d} | {s['samples_per_s'] / 1e3:5.1f}k samples/s | "
                f"reward {_fmt_figure(s['mean_reward'], '7.2f', why='no episode ended yet')} | "
                f"ep len {_fmt_figure(s['mean_episode_length_s'], '5.2f', 's')} | "
                f"vel err {_fmt_figure(s.get('metrics/velocity_error_mps'), '.3f', 'm/s')} | "
                f"step err {_fmt_figure(s.get('metrics/footstep_error_m'), '.3f', 'm', 'no touchdown this iteration')} | "
                f"falls {int(s['metrics/falls'])} | "
                f"ETA {_fmt_duration(eta)}" + (_bar_summary(s) if "bar/passed" in s else ""))


def _bar_summary(s: dict) -> str:
    # a figure is nan where its command took no step (walking_bar.bar_figures): the robot fell or stood
    return (f"\n  walking bar: {'PASSED' if s['bar/passed'] else 'not passed'} | falls {int(s['bar/falls'])}/10 | "
            f"vel MAE {_fmt_figure(s['bar/velocity_mae_mps'], '.3f', 'm/s', 'no step measured under vx0.5')} | "
            f"step err {_fmt_figure(s['bar/footstep_error_m'], '.3f', 'm', 'no step measured under vx0.6')} | "
            f"drift {_fmt_figure(s['bar/stand_drift_m'], '.2f', 'm', 'not measured')} | check {s['check_s']:.0f} s")
