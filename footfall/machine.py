"""The cores this process may use: its CPU affinity (taskset, a container's cpuset), which is what
sharing work out must go by, not the machine's count; and the memory it can still get."""

from __future__ import annotations

import os
from pathlib import Path


def usable_cores() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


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
