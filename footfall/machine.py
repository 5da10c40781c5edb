"""The cores this process may use: its CPU affinity (taskset, a container's cpuset), which is what
sharing work out must go by, not the machine's count."""

from __future__ import annotations

import os


def usable_cores() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
