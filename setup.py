"""ament_python set-up of lwl2_ros (also installable with pip: `pip install -e .`)."""

import os
import sys
from glob import glob
from pathlib import Path

from setuptools import Extension, find_packages, setup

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
                "suite", "relay", "bench_probe", "recorder", "udp_bridge", "natnet_bridge", "skeleton_markers",
                "browser_view")
NODES = [(n, f"lwl2_ros.nodes.{n}:main") for n in NODE_MODULES]  # `ros2 run lwl2_ros <name>`


def cmeel_prefix() -> Path:
    """The cmeel prefix of the installed Pinocchio wheel (`pin`): its headers and shared libraries."""
    for entry in sys.path:
        prefix = Path(entry) / "cmeel.prefix"
        if (prefix / "include" / "pinocchio").is_dir():
            return prefix
    raise SystemExit("lwl2_ros: the native extension needs the Pinocchio wheel's headers: pip install -r "
                     "requirements.txt first (then pip install --no-build-isolation -e .)")


def native_extension() -> Extension:
    """lwl2_ros.core._native (lwl2_ros/core/native/): the per-frame step over Pinocchio and coal."""
    import pybind11

    prefix = cmeel_prefix()
    lib = str(prefix / "lib")
    return Extension(
        "lwl2_ros.core._native",
        sources=["lwl2_ros/core/native/lwl2_native.cpp"],
        include_dirs=[pybind11.get_include(), str(prefix / "include"), str(prefix / "include" / "eigen3")],
        define_macros=[(name, value) for name, value in (
            ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None), ("PINOCCHIO_WITH_COLLISION", None),
            ("PINOCCHIO_WITH_HPP_FCL", None), ("PINOCCHIO_WITH_URDFDOM", None),
            ("PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION", "3"), ("PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION", "0"),
            ("PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION", "0"), ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
            ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"), ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
            ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"), ("COAL_BACKWARD_COMPATIBILITY_WITH_HPP_FCL", None),
            ("COAL_HAS_OCTOMAP", None), ("COAL_HAVE_OCTOMAP", None), ("OCTOMAP_MAJOR_VERSION", "1"),
            ("OCTOMAP_MINOR_VERSION", "10"), ("OCTOMAP_PATCH_VERSION", "0"), ("NDEBUG", None))],
        library_dirs=[lib],
        runtime_library_dirs=[lib],
        libraries=["pinocchio_default", "pinocchio_collision", "coal", "boost_filesystem",
                   "boost_serialization"],
        extra_compile_args=["-std=c++17", "-O2", "-g0", "-fvisibility=hidden", "-Wno-deprecated-declarations"],
        language="c++",
    )


setup(
    name=PACKAGE,
    ext_modules=[native_extension()],
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.xml") + glob("config/*.rviz")),
        *tree("models"),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="lwl2_ros developers",
    maintainer_email="lwl2-ros@example.org",
    description="LWL² motion retargeting for humanoid robots on ROS 2",
    license="BSD-3-Clause",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": ["lwl2 = lwl2_ros.cli.main:main", *[f"{n} = {m}" for n, m in NODES]],
    },
)
