"""Data-parallel training over processes with `torch.distributed` (gloo: CPU tensors).

Each process steps its own share of the environments on its own MuJoCo batch and threads; rsl_rl's
PPO averages the gradients, the KL and the observation normaliser's statistics over processes and
broadcasts the learning rate, so every process holds the same networks after every update. Rank 0
alone writes checkpoints, progress and TensorBoard, and runs the walking bar.

Two ways in:
- `footfall train --procs N` on one machine: `spawn` starts N processes with a local rendezvous;
- `torchrun --nnodes M --nproc-per-node N ... -m footfall.cli train ...` across machines: the
  process group comes from torchrun's environment (`RANK`, `WORLD_SIZE`, `MASTER_ADDR`, ...).
"""

from __future__ import annotations

import os
import signal
import socket
from dataclasses import dataclass
from typing import Callable

import torch
import torch.distributed as dist
import torch.multiprocessing as mp

from footfall.machine import usable_cores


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
        dist.init_process_group("gloo", rank=rank, world_size=world)
    return Rank(rank, world, int(os.environ.get("LOCAL_WORLD_SIZE", world)))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _worker(index: int, port: int, procs: int, fn: Callable, args: tuple) -> None:
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    dist.init_process_group("gloo", rank=index, world_size=procs)
    try:
        fn(Rank(index, procs, procs), *args)
    finally:
        dist.destroy_process_group()


def spawn(fn: Callable, procs: int, *args) -> None:
    """Run fn(rank: Rank, *args) in `procs` processes on this machine and wait for all of them.
    A failure in any process raises here (torch.multiprocessing's ProcessRaisedException). A
    KeyboardInterrupt here (Ctrl-C, or SIGTERM turned into one) is passed on to every process as
    SIGINT, so that rank 0 saves, and re-raised once they have all ended."""
    context = mp.start_processes(_worker, args=(_free_port(), procs, fn, args), nprocs=procs, join=False)
    try:
        while not context.join():
            pass
    except KeyboardInterrupt:
        for process in context.processes:
            if process.is_alive():
                os.kill(process.pid, signal.SIGINT)
        for process in context.processes:
            process.join()
        raise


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
