"""A one-core CPU hog for the benches (`--cpu-hog`): a busy-loop process pinned to one CPU.

The process spins until it is stopped (or `max_s` passed, so it always ends by itself); on Linux it also
dies with its parent (the launcher of `processes.py`). `info()` says which CPU it was pinned to and how much
CPU time it burnt, read from /proc before it is stopped.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

from .processes import launch_argv

_LOOP = ("import sys, time\nend = time.monotonic() + float(sys.argv[1])\n"
         "while time.monotonic() < end:\n    pass\n")


def _cpu_seconds(pid: int) -> float | None:
    """utime + stime of a process [s] (Linux /proc), None where unreadable."""
    try:
        fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


class CpuHog:
    """Context manager: a busy loop on one CPU (default the last one this process may use)."""

    def __init__(self, cpu: int | None = None, max_s: float = 7200.0):
        allowed = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else [0]
        self.cpu = allowed[-1] if cpu is None else int(cpu)
        self.max_s = float(max_s)
        self.popen: subprocess.Popen | None = None
        self.started = self.stopped = 0.0
        self.cpu_s: float | None = None
        self.pinned = False

    def __enter__(self) -> CpuHog:
        argv = launch_argv([sys.executable, "-I", "-S", "-c", _LOOP, str(self.max_s)])
        self.popen = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, start_new_session=True)
        if hasattr(os, "sched_setaffinity"):
            try:
                os.sched_setaffinity(self.popen.pid, {self.cpu})
                self.pinned = True
            except OSError:
                self.pinned = False
        self.started = time.monotonic()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def stop(self) -> None:
        if self.popen is None or self.popen.poll() is not None:
            return
        self.cpu_s = _cpu_seconds(self.popen.pid)
        self.stopped = time.monotonic()
        self.popen.kill()
        try:
            self.popen.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            pass

    def info(self) -> dict:
        wall = (self.stopped or time.monotonic()) - self.started if self.started else 0.0
        return {"cpu": self.cpu, "pinned": self.pinned, "wall_s": wall, "cpu_s": self.cpu_s,
                "busy_share": (self.cpu_s / wall) if self.cpu_s is not None and wall > 0 else None}
