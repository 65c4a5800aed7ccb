"""Fixtures of the core tests: a Theo pose bank over an oracle "latent space"."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.retarget.features import robot_features
from lwl2_ros.core.retarget.lwl2_lookup import PoseBank
from lwl2_ros.core.safety.feasibility import FeasibilityChecker


@pytest.fixture(scope="session")
def oracle_bank(models):
    """(kinematics, feasibility checker, bank) for Theo: the feasible ones of 3000 random poses, coded by their
    15-D features themselves (robot side from FK), an oracle "latent space" the look-up can use without a
    trained model."""
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    rng = np.random.default_rng(21)
    poses = np.array([q for q in kin.random_poses(3000, rng) if checker.is_feasible(q)])
    return kin, checker, PoseBank(poses, robot_features(kin.joi_positions_many(poses)), checker)
