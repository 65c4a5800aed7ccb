"""Shared fixtures: the real robot models, loaded once per test session."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker
from lwl2_ros.core.robot.kinematics import RobotKinematics

ROBOTS = ("theo", "coman")


@pytest.fixture(scope="session", params=ROBOTS)
def robot_name(request) -> str:
    return request.param


@pytest.fixture(scope="session")
def models():
    """name -> (kinematics, capsules, exact coal checker), built lazily and cached."""
    cache: dict[str, tuple] = {}

    def get(name: str):
        if name not in cache:
            kin = RobotKinematics(name)
            caps = CapsuleModel(kin)
            cache[name] = (kin, caps, CoalExactChecker(kin, caps.urdf))
        return cache[name]

    return get


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


@pytest.fixture(scope="session")
def tiny_model(tmp_path_factory):
    """robot -> a tiny trained LWL² model folder (seconds to train; no pose graph), cached per session."""
    cache: dict[str, object] = {}

    def get(name: str = "theo"):
        if name not in cache:
            from lwl2_ros.io.dataset_build import BuildSettings, build_dataset
            from lwl2_ros.io.dataset_store import DatasetStore
            from lwl2_ros.learning.config import TrainConfig, WaeConfig
            from lwl2_ros.learning.pipeline import train_and_export

            root = tmp_path_factory.mktemp(f"tiny_store_{name}")
            build_dataset(BuildSettings(n_robot=400, n_human_model=200, clips=["walk"], robot=name), root,
                          log=lambda s: None)
            out = tmp_path_factory.mktemp(f"tiny_model_{name}") / "lwl2"
            train_and_export(DatasetStore(root, name), WaeConfig(latent_dim=3, width=16, blocks=1,
                                                                 discriminator_width=8),
                             TrainConfig(steps=20, batch_size=32, paired_batch_size=8, eval_every=10, threads=1), out)
            cache[name] = out
        return cache[name]

    return get
