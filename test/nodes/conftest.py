"""rclpy test harness: each test gets its own context; all traffic stays on loopback in a random domain.

The environment is set here, before rclpy creates any DDS participant: `ROS_DOMAIN_ID` random per test
session (shared with other test folders through `LWL2_TEST_DOMAIN_ID`) and the loopback Fast DDS profile.
"""

from __future__ import annotations

import os
import random
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
os.environ.setdefault("LWL2_TEST_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))
os.environ["ROS_DOMAIN_ID"] = os.environ["LWL2_TEST_DOMAIN_ID"]
os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(ROOT / "config" / "fastdds_loopback.xml")
os.environ["FASTDDS_DEFAULT_PROFILES_FILE"] = os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"]
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

import rclpy  # noqa: E402  (after the environment above)
from node_harness import Harness  # noqa: E402
from rclpy.context import Context  # noqa: E402


@pytest.fixture
def ros():
    """A Harness on a fresh rclpy context, shut down after the test."""
    context = Context()
    rclpy.init(context=context)
    harness = Harness(context)
    try:
        yield harness
    finally:
        harness.close()
        rclpy.try_shutdown(context=context)
