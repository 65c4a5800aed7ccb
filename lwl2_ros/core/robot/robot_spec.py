"""Robot folders: `models/<robot>/` with robot.yaml, a URDF and a capsule file. Any URDF robot can be
added as a folder of this shape (see README, "Adding a robot")."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from lwl2_ros.core.errors import CapsuleFileError, RobotModelError, RobotNotFoundError
from lwl2_ros.core.share_dirs import share_dirs

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

JOI_NAMES = ("r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow", "l_hand")
"""Joints of interest scored and retargeted, in this order (the root is separate)."""


def models_dirs() -> list[Path]:
    """Where robot folders are searched: $LWL2_MODELS, then the package's `models/` wherever it is installed
    (`share_dirs`: the source tree, the install prefix, AMENT_PREFIX_PATH, the environment's share folder)."""
    dirs = [Path(p) for p in os.environ.get("LWL2_MODELS", "").split(os.pathsep) if p]
    return dirs + share_dirs("models")


def available_robots() -> list[str]:
    """Names of the robot folders found on the search path."""
    names: set[str] = set()
    for d in models_dirs():
        if d.is_dir():
            names.update(p.name for p in d.iterdir() if (p / "robot.yaml").is_file())
    return sorted(names)


@dataclass(frozen=True)
class CapsuleSpec:
    """A capsule: segment a→b in the frame of `link` [m] and a radius [m]."""

    name: str
    link: str
    a: tuple[float, float, float]
    b: tuple[float, float, float]
    radius: float


@dataclass(frozen=True)
class CollisionFilterSpec:
    """Which pairs are checked: pairs at most `max_joints_apart` joints apart, pairs overlapping at the
    zero pose (when `exclude_zero_pose_overlap`) and `allowed_pairs` are not."""

    max_joints_apart: int = 2
    exclude_zero_pose_overlap: bool = True
    allowed_pairs: tuple[tuple[str, str], ...] = ()
    clearance_margin_m: float = 0.0


@dataclass(frozen=True)
class RobotSpec:
    """Everything a robot folder declares."""

    name: str
    folder: Path
    urdf_path: Path
    capsules_path: Path
    base_link: str
    controlled_joints: tuple[str, ...]
    joints_of_interest: dict[str, str]
    hand_tips: dict[str, str] = field(default_factory=dict)
    locked_joint_values: dict[str, float] = field(default_factory=dict)
    collision: CollisionFilterSpec = field(default_factory=CollisionFilterSpec)
    control_period_s: float = 0.008
    joint_selections: dict[str, tuple[str, ...]] = field(default_factory=dict)
    title: str = ""

    @property
    def n_joints(self) -> int:
        return len(self.controlled_joints)

    def capsules(self) -> list[CapsuleSpec]:
        """Read and validate the capsule file."""
        return load_capsules(self.capsules_path)

    def with_joints(self, joints: list[str] | tuple[str, ...] | str) -> RobotSpec:
        """A copy controlling another joint list (or a named selection from robot.yaml)."""
        if isinstance(joints, str):
            if joints not in self.joint_selections:
                raise RobotModelError(f"robot {self.name!r} has no joint selection {joints!r}; "
                                      f"choices: {sorted(self.joint_selections)}")
            joints = self.joint_selections[joints]
        from dataclasses import replace

        return replace(self, controlled_joints=tuple(joints))


def _vec3(value: Any, where: str) -> tuple[float, float, float]:
    """A capsule end point from the YAML value `value` (3 finite numbers)."""
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise CapsuleFileError(f"{where}: expected 3 numbers, got {value!r}") from None
    if len(out) != 3 or not all(math.isfinite(v) for v in out):
        raise CapsuleFileError(f"{where}: expected 3 finite numbers, got {value!r}")
    return out[0], out[1], out[2]


def load_capsules(path: Path) -> list[CapsuleSpec]:
    """Parse a capsule file (YAML: capsules: [{name, link, a, b, radius}])."""
    if not path.is_file():
        raise CapsuleFileError(f"capsule file not found: {path}")
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise CapsuleFileError(f"capsule file {path} is not valid YAML: {err}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("capsules"), list) or not doc["capsules"]:
        raise CapsuleFileError(f"capsule file {path}: expected a mapping with a non-empty 'capsules' list")
    caps, seen = [], set()
    for i, entry in enumerate(doc["capsules"]):
        where = f"capsule file {path}, entry {i}"
        if not isinstance(entry, dict):
            raise CapsuleFileError(f"{where}: expected a mapping, got {entry!r}")
        missing = [k for k in ("name", "link", "a", "b", "radius") if k not in entry]
        if missing:
            raise CapsuleFileError(f"{where}: missing {missing}")
        try:
            radius = float(entry["radius"])
        except (TypeError, ValueError):
            raise CapsuleFileError(f"{where}: radius {entry['radius']!r} is not a number") from None
        if not (radius > 0 and math.isfinite(radius)):
            raise CapsuleFileError(f"{where}: radius must be > 0, got {radius}")
        name = str(entry["name"])
        if name in seen:
            raise CapsuleFileError(f"{where}: duplicate capsule name {name!r}")
        seen.add(name)
        caps.append(CapsuleSpec(name, str(entry["link"]), _vec3(entry["a"], where + " a"),
                                _vec3(entry["b"], where + " b"), radius))
    return caps


def _resolve_folder(robot: str | Path) -> Path:
    candidate = Path(robot)
    if candidate.is_dir() and (candidate / "robot.yaml").is_file():
        return candidate.resolve()
    if isinstance(robot, str) and os.sep not in robot:
        for d in models_dirs():
            if (d / robot / "robot.yaml").is_file():
                return (d / robot).resolve()
    raise RobotNotFoundError(f"unknown robot {str(robot)!r}: not a robot folder and not one of "
                             f"{available_robots()} (searched {[str(d) for d in models_dirs()]})")


def load_robot(robot: str | Path) -> RobotSpec:
    """Load a robot folder by name (`theo`, `coman`) or path; raise a clear Lwl2Error otherwise."""
    folder = _resolve_folder(robot)
    cfg_path = folder / "robot.yaml"
    try:
        cfg = yaml.safe_load(cfg_path.read_text())
    except yaml.YAMLError as err:
        raise RobotModelError(f"{cfg_path} is not valid YAML: {err}") from None
    if not isinstance(cfg, dict):
        raise RobotModelError(f"{cfg_path}: expected a mapping")
    missing = [k for k in ("name", "urdf", "capsules", "base_link", "controlled_joints", "joints_of_interest")
               if k not in cfg]
    if missing:
        raise RobotModelError(f"{cfg_path}: missing keys {missing}")
    joi = dict(cfg["joints_of_interest"])
    lacking = [k for k in ("root", *JOI_NAMES) if k not in joi]
    if lacking:
        raise RobotModelError(f"{cfg_path}: joints_of_interest lacks {lacking}")
    coll = cfg.get("collision") or {}
    try:
        pairs = tuple(tuple(str(n) for n in p) for p in coll.get("allowed_pairs", []))
        filt = CollisionFilterSpec(
            max_joints_apart=int(coll.get("max_joints_apart", 2)),
            exclude_zero_pose_overlap=bool(coll.get("exclude_zero_pose_overlap", True)),
            allowed_pairs=tuple((p[0], p[1]) for p in pairs if len(p) == 2),
            clearance_margin_m=float(coll.get("clearance_margin_m", 0.0)),
        )
    except (TypeError, ValueError) as err:
        raise RobotModelError(f"{cfg_path}: bad 'collision' section: {err}") from None
    if any(len(p) != 2 for p in pairs):
        raise RobotModelError(f"{cfg_path}: allowed_pairs must be pairs of names, got {pairs}")
    period = float(cfg.get("control_period_s", 0.008))
    if not 0 < period < 1:
        raise RobotModelError(f"{cfg_path}: control_period_s must be in (0, 1) s, got {period}")
    return RobotSpec(
        name=str(cfg["name"]),
        folder=folder,
        urdf_path=folder / cfg["urdf"],
        capsules_path=folder / cfg["capsules"],
        base_link=str(cfg["base_link"]),
        controlled_joints=tuple(str(j) for j in cfg["controlled_joints"]),
        joints_of_interest={k: str(v) for k, v in joi.items()},
        hand_tips={k: str(v) for k, v in (cfg.get("hand_tips") or {}).items()},
        locked_joint_values={k: float(v) for k, v in (cfg.get("locked_joint_values") or {}).items()},
        collision=filt,
        control_period_s=period,
        joint_selections={k: tuple(v) for k, v in (cfg.get("joint_selections") or {}).items()},
        title=str(cfg.get("title", "")),
    )


def as_pose(q: ArrayLike, n: int, what: str = "pose") -> np.ndarray:
    """Check a pose's shape and finiteness; return it as a float64 array (n,)."""
    from lwl2_ros.core.errors import PoseError

    arr = np.asarray(q, dtype=float)
    if arr.shape != (n,):
        raise PoseError(f"{what} has shape {arr.shape}, expected ({n},) (one value per controlled joint)")
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.isfinite(arr)).tolist()
        raise PoseError(f"{what} has NaN or infinite values at joint indices {bad}")
    return arr
