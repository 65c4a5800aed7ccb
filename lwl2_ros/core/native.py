"""The native per-frame step (`lwl2_ros.core._native`, built from `lwl2_ros/core/native/lwl2_native.cpp`).

The Python chain of a frame crosses into Pinocchio, coal, scipy and numpy some 300 times, and inside a stream
each crossing runs cold (README, *latency analysis*). The extension runs the same algorithms on the same
libraries in one call each: the feasibility verdict (limits, coal capsule distances, the URDF geometry through
Pinocchio's broad phase), the LWL² look-up after scipy's k-NN (the linear fit or the K..1 averages,
`JoiRefiner`'s Gauss–Newton steps, each candidate checked), the certificate of a straight joint-space segment
(`SweptChecker`: the motion between commands, a transition's line), the command limiter's step, and a frame's
features and refinement targets. It is built from the Python objects' own models (Pinocchio's serialisation),
so both check the same geometry and pairs; the Python implementations stay the reference the tests compare it
with.

The verdict path is chosen once per process from the environment (`verdict_path`):
- by default the extension is **required**: every checker built with `native=None` runs natively, and a missing
  extension is a `NativeError` that names the fix (`pip install --no-build-isolation -e .`, or `make setup`), never
  a silent switch to the Python chain;
- `LWL2_NATIVE=0` selects the Python path explicitly (the nodes log it and report `verdict_path: python`).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TYPE_CHECKING, TypeVar

import numpy as np
import pinocchio  # noqa: F401 - loads the Pinocchio and coal libraries the extension links

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.safety.limits import LIMIT_TOLERANCE, STEP_TOLERANCE

if TYPE_CHECKING:
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker

try:  # (`_native` stays unbound when the import fails: every use is behind `require`)
    from lwl2_ros.core import _native
except ImportError as err:  # not built (e.g. a source tree without `pip install -e .`)
    _BUILT, _IMPORT_ERROR = False, str(err)
else:
    _BUILT, _IMPORT_ERROR = True, ""

T = TypeVar("T")


class NativeError(Lwl2Error):
    """The native extension is missing or refused its input."""


VERDICT_PATHS = ("native", "python")
BUILD_HINT = ("build it with `pip install --no-build-isolation -e .` (or `make setup`; in a checkout also "
              "`python setup.py build_ext --inplace`), or set LWL2_NATIVE=0 to run the Python verdicts instead")


def built() -> bool:
    """True when the extension could be imported."""
    return _BUILT


def python_selected() -> bool:
    """True when `LWL2_NATIVE=0` selects the Python verdict path."""
    return os.environ.get("LWL2_NATIVE", "1").strip() == "0"


def available() -> bool:
    """True when the extension is importable and not turned off by LWL2_NATIVE=0 (never raises)."""
    return built() and not python_selected()


def _missing() -> NativeError:
    return NativeError(f"the native extension lwl2_ros.core._native is not built ({_IMPORT_ERROR}); {BUILD_HINT}")


def use_native() -> bool:
    """The process's verdict path as a switch: True (native) unless LWL2_NATIVE=0; raises `NativeError` naming the
    fix when the extension is missing and the Python path was not selected explicitly."""
    if python_selected():
        return False
    if not built():
        raise _missing()
    return True


def verdict_path() -> str:
    """"native" or "python" (LWL2_NATIVE=0), as `use_native` decides (and raises)."""
    return "native" if use_native() else "python"


def verdict_path_note() -> str:
    """One line for the start-up log: which verdict path runs and why."""
    if verdict_path() == "native":
        return "verdict path: native (lwl2_ros.core._native)"
    return "verdict path: python (LWL2_NATIVE=0 selects the Python verdicts)"


def require() -> None:
    """Raise `NativeError` (saying how to build it) when the extension is not available."""
    if not _BUILT:
        raise _missing()
    if not available():
        raise NativeError("the native extension is turned off (LWL2_NATIVE=0)")


KERNEL_CODES = {"inverse_distance": 0, "gaussian": 1, "uniform": 2}


def _make(what: str, make: Callable[[], T]) -> T:
    """`make()` (after `require`), its ValueError on a wrong size as NativeError."""
    require()
    try:
        return make()
    except ValueError as err:
        raise NativeError(f"native {what}: {err}") from None


def native_robot(checker: FeasibilityChecker) -> _native.Robot:
    """The extension's `Robot` for a `FeasibilityChecker`: its reduced model, capsule geometry and exact geometry
    (with their checked pairs), limits (tested with `LIMIT_TOLERANCE`) and joint order."""
    require()
    kin = checker.kin
    return _native.Robot(kin.model.saveToString(), checker.capsules.geometry_model.saveToString(),
                         checker.exact.geometry_model.saveToString(), kin.pin_q_index.tolist(),
                         np.asarray(kin.lower, dtype=float), np.asarray(kin.upper, dtype=float), LIMIT_TOLERANCE)


def native_lookup(robot: _native.Robot, rows: np.ndarray, latent_dim: int, k_max: int, kernel: str, linear: bool,
                  k_fit: int, ridge: float) -> _native.Lookup:
    """The extension's `Lookup` over a bank's (M, 1 + latent_dim + n) rows (kept by reference, not copied)."""
    require()
    if kernel not in KERNEL_CODES:
        raise NativeError(f"unknown kernel {kernel!r}")
    bank = np.ascontiguousarray(rows, dtype=float)
    return _make("look-up", lambda: _native.Lookup(robot, bank, int(latent_dim), int(k_max), KERNEL_CODES[kernel],
                                                   bool(linear), int(k_fit), float(ridge)))


def native_swept(robot: _native.Robot, bounds: np.ndarray, threshold: float, max_depth: int,
                 max_evaluations: int) -> _native.Swept:
    """The extension's `Swept` (`SweptChecker.certify`) with (n_pairs, n) motion bounds."""
    return _make("swept check", lambda: _native.Swept(robot, np.ascontiguousarray(bounds, dtype=float),
                                                      float(threshold), int(max_depth), int(max_evaluations)))


def native_limiter(robot: _native.Robot, vmax: np.ndarray, amax: float,
                   swept: _native.Swept | None = None) -> _native.Limiter:
    """The extension's `Limiter` (`CommandLimiter.step`'s motion, fast check and, with `swept` (a native `Swept`),
    the step's swept check) for (n,) velocity limits `vmax`, its steps tested with `STEP_TOLERANCE`."""
    return _make("limiter", lambda: _native.Limiter(robot, np.asarray(vmax, dtype=float), float(amax),
                                                    STEP_TOLERANCE, swept))


def native_frames(targets: TargetBuilder) -> _native.Frames:
    """The extension's `Frames` (`frame_features` and `frame_targets` of one frame) for a `TargetBuilder`."""
    require()
    return _native.Frames(np.asarray(targets._shoulders_in_torso, dtype=float),
                          np.asarray(targets._lengths, dtype=float))


def refine_config(iterations: int, posture: float, damping: float, max_step: float, tolerance: float,
                  frames: list[int], sqrt_w: np.ndarray) -> _native.RefineConfig:
    """The extension's `RefineConfig` of a `JoiRefiner` ((18,) square roots of the weights `sqrt_w`)."""
    require()
    cfg = _native.RefineConfig()
    cfg.iterations, cfg.posture, cfg.damping = int(iterations), float(posture), float(damping)
    cfg.max_step, cfg.tolerance = float(max_step), float(tolerance)
    cfg.frames, cfg.sqrt_w = [int(f) for f in frames], np.asarray(sqrt_w, dtype=float)
    return cfg
