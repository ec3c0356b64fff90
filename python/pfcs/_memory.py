"""How much memory a call may take: what the machine (or its cgroup) has free now.

Every entry point checks its largest allocations against :func:`limit` before making them,
so a call too large for the machine is a ``MemoryError`` naming the bytes, not the kernel's
OOM killer. Its own module because the checks sit on every floor of the package (channels,
segment, batch, the stream), below all of them.
"""

from __future__ import annotations

import functools
import os
import time
from typing import Optional

MEMINFO = "/proc/meminfo"
CGROUP = "/sys/fs/cgroup"
_AVAILABLE: list = [-1.0, None]  # (when read, bytes)


@functools.lru_cache(maxsize=1)
def physical() -> Optional[int]:
    """The machine's memory in bytes (None where unknown)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):  # not on every platform
        return None


def available(meminfo: str = MEMINFO, cgroup: str = CGROUP) -> Optional[int]:
    """What a call can still allocate without the kernel killing the process: Linux's
    MemAvailable, lowered to the headroom of a cgroup v2 limit where one is set; None where
    neither can be read."""
    found = None
    try:
        with open(meminfo, "rb") as fh:
            for line in fh:
                if line.startswith(b"MemAvailable:"):
                    found = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    try:
        with open(os.path.join(cgroup, "memory.max"), "rb") as fh:
            cap = fh.read().strip()
        if cap != b"max":
            with open(os.path.join(cgroup, "memory.current"), "rb") as fh:
                room = max(int(cap) - int(fh.read().strip()), 0)
            found = room if found is None else min(found, room)
    except (OSError, ValueError):
        pass
    return found


def limit() -> Optional[int]:
    """The most a result may need: the memory available now (:func:`available`), else the
    machine's memory. Read again at most every half second: reading costs about 35 us, a
    paper call on the table-setting task about 500."""
    now = time.monotonic()
    if now - _AVAILABLE[0] > 0.5:
        _AVAILABLE[0], _AVAILABLE[1] = now, available()
    found = _AVAILABLE[1]
    return found if found is not None else physical()
