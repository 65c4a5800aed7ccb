"""`lwl2 puppeteer`'s stop signals: handled explicitly (even when the parent left SIGINT ignored), raised at
once while the children start, only flagged once the supervisor polls, and the previous handlers restored."""

from __future__ import annotations

import os
import signal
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
