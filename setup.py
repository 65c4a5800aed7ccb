"""ament_python set-up of lwl2_ros (also installable with pip: `pip install -e .`)."""

import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "lwl2_ros"


def tree(folder: str) -> list[tuple[str, list[str]]]:
    """data_files entries installing `folder` recursively under share/lwl2_ros/."""
    entries = []
    for root, _dirs, files in os.walk(folder):
        paths = [os.path.join(root, f) for f in files if not f.endswith((".pyc",))]
        if paths:
            entries.append((os.path.join("share", PACKAGE, root), paths))
    return entries


NODE_MODULES = ("mocap_player", "retargeter", "transition_planner", "collision_guard", "pybullet_sim", "robot_driver",
                "suite", "relay", "bench_probe", "recorder")
NODES = [(n, f"lwl2_ros.nodes.{n}:main") for n in NODE_MODULES]  # `ros2 run lwl2_ros <name>`

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.xml")),
        *tree("models"),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="lwl2_ros developers",
    maintainer_email="lwl2-ros@example.org",
    description="LWL² motion retargeting for humanoid robots on ROS 2",
    license="BSD-3-Clause",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": ["lwl2 = lwl2_ros.cli.main:main", *[f"{n} = {m}" for n, m in NODES]],
    },
)
