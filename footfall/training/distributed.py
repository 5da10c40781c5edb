"""Data-parallel training over processes with `torch.distributed` (gloo: CPU tensors).

Each process steps its own share of the environments on its own MuJoCo batch and threads; rsl_rl's
PPO averages the gradients, the KL and the observation normaliser's statistics over processes and
broadcasts the learning rate, so every process holds the same networks after every update. Rank 0
alone writes checkpoints, progress and TensorBoard, and runs the walking bar.

Two ways in:
- `footfall train --procs N` on one machine: `spawn` starts N processes with a local rendezvous;
- `torchrun --nnodes M --nproc-per-node N ... -m footfall.cli train ...` across machines: the
  process group comes from torchrun's environment (`RANK`, `WORLD_SIZE`, `MASTER_ADDR`, ...).

A process that dies ends the run, not only itself: gloo fails the others' next collective at once
when its connection closes, and after `COLLECTIVE_TIMEOUT` when it hangs; `spawn` stops the rest and
names the first to fail (RankFailed), with its signal or its error, in one line.
"""

from __future__ import annotations

import datetime
import json
import multiprocessing.connection
import os
import signal
import socket
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import torch
import torch.distributed as dist
import torch.multiprocessing as mp

from footfall.errors import FootfallError, RunError, UsageError
from footfall.machine import usable_cores

# Longer than any gap between two collectives of a healthy run (rank 0's walking-bar check and its
# saves take seconds, a first compile of Warp's kernels minutes); a process silent for this long
# has hung, and the others end with an error instead of waiting on it (gloo's default: 30 minutes).
COLLECTIVE_TIMEOUT = datetime.timedelta(minutes=10)
_GRACE_S = 30.0  # for the survivors to end on SIGTERM (rank 0 saves first) before SIGKILL


class RankFailed(RunError):
    """A process of a data-parallel run ended badly: killed by a signal, failed with an error, or
    went silent. The message names it and how."""


@dataclass(frozen=True)
class Rank:
    """This process's place in a data-parallel run."""

    rank: int = 0
    world_size: int = 1
    local_world_size: int = 1
    """Processes on this machine (they share its cores)."""

    @property
    def is_main(self) -> bool:
        return self.rank == 0


SINGLE = Rank()


def from_torchrun() -> Rank | None:
    """The process group torchrun describes in the environment, joined; None outside torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return None
    rank = int(os.environ["RANK"])
    if not dist.is_initialized():
        dist.init_process_group("gloo", rank=rank, world_size=world, timeout=COLLECTIVE_TIMEOUT)
    return Rank(rank, world, int(os.environ.get("LOCAL_WORLD_SIZE", world)))


def lost_peers(err: BaseException) -> bool:
    """Whether err is the process group failing under this process: gloo's error when another
    process died (its connection closed) or went silent past COLLECTIVE_TIMEOUT."""
    return isinstance(err, RuntimeError) and "gloo" in str(err)


def _worker(index: int, port: int, procs: int, fn: Callable, args: tuple, reports: str) -> None:
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    dist.init_process_group("gloo", rank=index, world_size=procs, timeout=COLLECTIVE_TIMEOUT)
    try:
        fn(Rank(index, procs, procs), *args)
    except Exception as err:
        # For the parent's one line: a refusal as it is, a failure with its type and place. An
        # error at losing another process is only the echo of that one's failure.
        if isinstance(err, FootfallError):
            report = {"kind": "refused", "text": str(err), "exit_status": err.exit_status}
        else:
            frame = traceback.extract_tb(err.__traceback__)[-1]
            text = f"{type(err).__name__}: {(str(err).splitlines() or [''])[0]} ({frame.filename}:{frame.lineno})"
            report = {"kind": "lost" if lost_peers(err) else "failed", "text": text}
        Path(reports, str(index)).write_text(json.dumps(report))
        raise SystemExit(1) from None
    finally:
        # done: the parent's SIGTERM, if the run failed elsewhere, now only ends this process (fn's
        # handler would raise KeyboardInterrupt into the interpreter's exit, a traceback)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        dist.destroy_process_group()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def spawn(fn: Callable, procs: int, *args) -> None:
    """Run fn(rank: Rank, *args) in `procs` processes on this machine and wait for all of them.
    The first to end badly ends the run: the others are stopped (SIGTERM, on which rank 0 saves as
    on Ctrl-C) and RankFailed names it; a refusal (FootfallError) in a process is raised as one of
    the same exit status. A KeyboardInterrupt here (Ctrl-C, or SIGTERM turned into one) stops every
    process the same way and is re-raised once they have all ended."""
    with tempfile.TemporaryDirectory(prefix="footfall-ranks-") as reports:
        # Started with SIGINT ignored, which they inherit: a Ctrl-C during their imports would
        # print a traceback in each. fn takes SIGINT and SIGTERM once it is ready to save.
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            context = mp.start_processes(_worker, args=(_free_port(), procs, fn, args, reports), nprocs=procs,
                                         join=False)
        finally:
            signal.signal(signal.SIGINT, previous)
        processes = context.processes
        try:
            failure = _first_failure(processes, Path(reports))
        finally:
            _stop(processes)
        if failure is not None:
            raise failure


def _first_failure(processes: list, reports: Path) -> FootfallError | None:
    """Wait for the processes; None when all end well, else the error that names the first to end
    badly (of those found ended together: a signal before an error before the echo of losing it)."""
    running = {p.sentinel: i for i, p in enumerate(processes)}
    n = len(processes)
    while running:
        ended = [running.pop(s) for s in multiprocessing.connection.wait(list(running))]
        for i in ended:
            processes[i].join()
        bad = []
        for i in ended:
            code = processes[i].exitcode
            report = json.loads((reports / str(i)).read_text()) if (reports / str(i)).is_file() else None
            if code < 0:
                bad.append((0, i, RankFailed(f"process {i} of {n} was killed by {signal.Signals(-code).name}")))
            elif report and report["kind"] == "refused":
                error = RunError if report["exit_status"] == RunError.exit_status else UsageError
                bad.append((1, i, error(report["text"])))
            elif report and report["kind"] == "failed":
                bad.append((2, i, RankFailed(f"process {i} of {n} failed: {report['text']}")))
            elif report:
                silent = sorted(running.values())
                text = (f"process {silent[0]} of {n} stopped answering (process {i}: {report['text']})" if silent
                        else f"process {i} of {n} lost the others: {report['text']}")
                bad.append((3, i, RankFailed(text)))
            elif code != 0:
                bad.append((2, i, RankFailed(f"process {i} of {n} exited with status {code}")))
        if bad:
            return min(bad, key=lambda b: b[:2])[2]
    return None


def _stop(processes: list) -> None:
    """End the processes still running: SIGTERM first, so that rank 0 saves its checkpoint, then
    SIGKILL for any still there after the grace period (stuck in C, where no signal handler runs)."""
    for p in processes:
        if p.is_alive():
            os.kill(p.pid, signal.SIGTERM)
    deadline = time.monotonic() + _GRACE_S
    for p in processes:
        p.join(max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            p.kill()
            p.join()


def broadcast_flag(flag: bool, rank: Rank) -> bool:
    """Rank 0's flag, on every process."""
    if rank.world_size == 1:
        return flag
    t = torch.tensor([int(flag)])
    dist.broadcast(t, src=0)
    return bool(t.item())


def threads_per_process(rank: Rank) -> int:
    """Cores of this machine shared out among its training processes (at least one each)."""
    return max(1, usable_cores() // rank.local_world_size)
