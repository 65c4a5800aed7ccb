"""End-to-end fixtures: node processes on a random ROS_DOMAIN_ID over loopback (the Fast DDS profile).

Every wait is bounded; the ProcessGroup escalates SIGINT → SIGTERM → SIGKILL.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from lwl2_ros.cli.processes import ProcessGroup, random_domain_id


@pytest.fixture
def domain_id() -> int:
    return random_domain_id()


@pytest.fixture
def process_group(tmp_path: Path, domain_id: int, request):
    """A ProcessGroup on this test's domain; prints the children's log tails when the test fails."""
    group = ProcessGroup(tmp_path / "logs", domain_id=domain_id, stop_waits_s=(3.0, 2.0, 2.0))
    yield group
    group.stop_all()
    rep = getattr(request.node, "rep_call", None)
    if rep is not None and rep.failed:
        for child in group.children.values():
            print(f"----- {child.name} (exit {child.returncode}, {child.stopped_by or 'exited'}) -----")
            print(child.tail(40))


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_makereport(item, call):
    rep = yield
    if rep.when == "call":
        item.rep_call = rep
    return rep
