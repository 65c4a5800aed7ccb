"""`lwl2 puppeteer`'s stop signals: handled explicitly (even when the parent left SIGINT ignored), raised at
once while the children start, only flagged once the supervisor polls, and the previous handlers restored."""

from __future__ import annotations

import os
import re
import signal
import sys
import time

import pytest

from lwl2_ros.cli.puppeteer import StopRequested, StopSignals


def _deliver(sig: int) -> None:
    os.kill(os.getpid(), sig)
    time.sleep(0.05)  # the Python handler runs in the main thread at the next bytecode


def test_a_signal_while_starting_raises_and_polled_raises_for_an_earlier_one():
    stop = StopSignals()
    try:
        with pytest.raises(StopRequested):
            _deliver(signal.SIGINT)
        assert stop.requested == "SIGINT"
        with pytest.raises(StopRequested):
            stop.polled()  # the signal came before the supervisor took over
    finally:
        stop.restore()


def test_once_polled_a_signal_only_sets_the_flag_and_restore_puts_back_an_ignored_sigint():
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a shell leaves it for a background job
    try:
        stop = StopSignals()
        assert signal.getsignal(signal.SIGINT) == stop._handle  # Ctrl-C is handled even so
        stop.polled()
        _deliver(signal.SIGTERM)
        assert stop.requested == "SIGTERM"
        stop.restore()
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)


def test_a_node_that_dies_at_start_is_reported_with_the_time_it_took(tmp_path):
    """The not-ready error says how long the node really ran (it said the start-up timeout)."""
    from lwl2_ros.cli.processes import ProcessError, ProcessGroup
    from lwl2_ros.cli.puppeteer import _wait_ready

    group = ProcessGroup(tmp_path / "logs", domain_id=5)
    group.start("collision_guard", [sys.executable, "-c", "import sys, time; time.sleep(0.3); sys.exit(2)"])
    try:
        with pytest.raises(ProcessError, match=r"collision_guard exited with code 2 after (\d+\.\d) s") as err:
            _wait_ready(group, [("collision_guard", "collision_guard")], ["collision_guard"], 60.0)
        assert float(re.search(r"after (\d+\.\d) s", str(err.value)).group(1)) < 30.0
    finally:
        group.stop_all()
