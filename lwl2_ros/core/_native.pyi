"""Types of the native extension `lwl2_ros.core._native` (pybind11, built from `native/lwl2_native.cpp`)."""

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vector = NDArray[np.float64]
SweptOutcome = tuple[int, int, float, float, int]
"""(status code, pair, t, distance, evaluations) of a swept check; the codes index `swept.STATUSES`."""

class Robot:
    """The reduced model, the capsule and exact geometry with their checked pairs, the limits and joint order."""

    def __init__(self, model: str, capsules: str, exact: str, perm: list[int], lower: ArrayLike, upper: ArrayLike,
                 tolerance: float) -> None: ...
    def within_limits(self, q: ArrayLike) -> bool: ...
    def min_distance(self, q: ArrayLike, /) -> tuple[float, int]: ...
    def exact_in_collision(self, q: ArrayLike, /) -> bool: ...
    def feasible_clearance(self, q: ArrayLike, margin: float) -> float | None: ...

class RefineConfig:
    """`JoiRefiner`'s settings: steps, weights and the six frames of the joints of interest."""

    iterations: int
    posture: float
    damping: float
    max_step: float
    tolerance: float
    frames: list[int]
    sqrt_w: Vector  # (18,)
    def __init__(self) -> None: ...

class Lookup:
    """`Lwl2Lookup.query` after the k-NN, over a bank's (M, 1 + latent_dim + n) rows."""

    def __init__(self, robot: Robot, rows: NDArray[np.float64], latent_dim: int, k_max: int, kernel: int,
                 linear: bool, k_fit: int, ridge: float) -> None: ...
    def query(self, z: ArrayLike, dist: NDArray[np.float64], idx: NDArray[np.int64], margin: float,
              config: RefineConfig | None = None, goal: ArrayLike | None = None, lower: ArrayLike | None = None,
              upper: ArrayLike | None = None) -> tuple[Vector, int, float, bool]: ...
    def refine(self, config: RefineConfig, q: ArrayLike, goal: ArrayLike, lower: ArrayLike,
               upper: ArrayLike) -> Vector: ...

class Frames:
    """`frame_features` and `TargetBuilder.frame_targets` of one skeleton frame."""

    def __init__(self, shoulders: ArrayLike, lengths: ArrayLike) -> None: ...
    def prepare(self, keypoints: ArrayLike, hips: ArrayLike | None = None) -> tuple[Vector | None, Vector | None]: ...

class Swept:
    """`SweptChecker.certify` with (n_pairs, n) motion bounds."""

    def __init__(self, robot: Robot, bounds: ArrayLike, threshold: float, max_depth: int,
                 max_evaluations: int) -> None: ...
    def check(self, q0: ArrayLike, q1: ArrayLike, d0: float, d1: float) -> SweptOutcome: ...
    def is_free(self, q0: ArrayLike, q1: ArrayLike, d0: float, d1: float) -> bool: ...

class Limiter:
    """`CommandLimiter.step`'s motion, fast check and (with a `Swept`) swept check."""

    def __init__(self, robot: Robot, vmax: ArrayLike, amax: float, tolerance: float, swept: Swept | None) -> None: ...
    def step(self, q: ArrayLike, v: ArrayLike, target: ArrayLike, dt: float, margin: float, check: bool,
             d_prev: float) -> tuple[Vector, Vector, bool, float | None, SweptOutcome | None]: ...
