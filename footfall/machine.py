"""The cores this process may use: its CPU affinity (taskset, a container's cpuset), which is what
sharing work out must go by, not the machine's count; and the memory it can still get."""

from __future__ import annotations

import os
from pathlib import Path


def usable_cores() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def cpu_name() -> str:
    """The CPU a timing was taken on, as a report names it: its model (from /proc/cpuinfo, else
    platform's guess), the usable cores and torch's kernel level, e.g. "AMD EPYC, 2 cores, AVX2"."""
    import platform

    import torch

    model = ""
    try:
        with open("/proc/cpuinfo") as f:
            model = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), "")
    except OSError:
        pass
    return f"{model or platform.processor() or 'unknown CPU'}, {usable_cores()} cores, " \
           f"{torch.backends.cpu.get_cpu_capability()}"


def available_memory_bytes() -> int:
    """Memory this process can get now without swapping: the kernel's MemAvailable (free pages and
    cache it can drop), or less where a cgroup (a container's limit) allows less."""
    try:
        with open("/proc/meminfo") as f:
            available = next(int(line.split()[1]) * 1024 for line in f if line.startswith("MemAvailable:"))
    except (OSError, StopIteration, ValueError):
        available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    try:
        limit, used = (Path("/sys/fs/cgroup", name).read_text().strip() for name in ("memory.max", "memory.current"))
        if limit != "max":
            available = min(available, int(limit) - int(used))
    except (OSError, ValueError):
        pass
    return max(available, 0)
