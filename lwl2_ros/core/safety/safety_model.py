"""The digest of a robot's safety model: what decides whether a pose is feasible.

A pose bank and a pose graph are feasible only for the safety model they were built and checked for. Their model
folder's manifest records that model's digest (`safety_model`), and loading refuses a folder whose digest is not
the robot's current one (`check_recorded`), so a refitted capsule file, another margin, other limits or meshes can
never silently run with poses checked against another model. `lwl2 model verify` checks every pose against the
current model and records its digest again.

The digest covers, each by its sha256 or its values:
- the URDF text and every mesh file it names (collision and visual `<mesh filename=...>`);
- the capsule file;
- the `collision` section of robot.yaml (pair filter, allowed pairs, clearance margin) as written, and the whole
  robot.yaml file;
- every other file of the robot folder (meshes, pair lists, ...; not the model folders, READMEs and licenses);
- the base link, the controlled joints, the locked joint values, the control period;
- the controlled joints' position and velocity limits as the kinematics reads them.
"""

from __future__ import annotations

import hashlib
import json
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from lwl2_ros.core.data.model_manifest import sha256_file
from lwl2_ros.core.errors import Lwl2Error

if TYPE_CHECKING:
    from lwl2_ros.core.robot.kinematics import RobotKinematics

SAFETY_SCHEMA = 1


class SafetyModelError(Lwl2Error):
    """A robot whose safety model cannot be read, or a model built for another safety model."""


def mesh_files(urdf_path: Path, robot_folder: Path) -> dict[str, Path]:
    """Every mesh file a URDF names ({name as written: resolved path}). `package://pkg/rest` is looked up as
    `<dir>/pkg/rest` and `<dir>/rest` for the URDF's folder, the robot folder, its parent and each entry of
    ROS_PACKAGE_PATH; `file://` and relative names from the URDF's folder."""
    try:
        root = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError) as err:
        raise SafetyModelError(f"{urdf_path}: cannot read the URDF for the safety digest ({err})") from None
    names = sorted({m.get("filename", "") for m in root.iter("mesh") if m.get("filename")})
    bases = [urdf_path.parent, robot_folder, robot_folder.parent]
    bases += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    out: dict[str, Path] = {}
    for name in names:
        if name.startswith("package://"):
            pkg_rest = name[len("package://"):]
            rest = pkg_rest.partition("/")[2]
            candidates = [b / pkg_rest for b in bases] + [b / rest for b in bases if rest]
        elif name.startswith("file://"):
            candidates = [Path(name[len("file://"):])]
        else:
            candidates = [urdf_path.parent / name]
        found = next((c for c in candidates if c.is_file()), None)
        if found is None:
            raise SafetyModelError(f"{urdf_path} names the mesh {name!r}, which is not found (looked in "
                                   f"{[str(c) for c in candidates[:4]]}); the safety digest covers every mesh")
        out[name] = found
    return out


DOC_NAMES = ("README", "LICENSE", "COPYING", "NOTICE")


def folder_files(folder: Path, skip: set[Path]) -> dict[str, Path]:
    """The robot folder's files that can matter to its safety model ({relative path: path}): everything but
    model folders (those holding a manifest.json), documentation (README*, LICENSE*, *.md), hidden and cache
    files, and the paths in `skip`."""
    folder = Path(folder)
    out: dict[str, Path] = {}
    models = {p.parent for p in folder.rglob("manifest.json")}
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder)
        if (not path.is_file() or path.resolve() in skip or any(part.startswith(".") or part == "__pycache__"
                                                                for part in rel.parts)
                or any(m == path.parent or m in path.parents for m in models)
                or path.name.upper().startswith(DOC_NAMES) or path.suffix.lower() == ".md"):
            continue
        out[rel.as_posix()] = path
    return out


def _floats(values: Iterable[float]) -> list[str]:
    return [repr(float(v)) for v in values]


def safety_parts(kin: RobotKinematics) -> dict[str, Any]:
    """The safety model of a `RobotKinematics` as plain values (sha256 of the files, the values themselves)."""
    spec = kin.spec
    cfg_path = spec.folder / "robot.yaml"
    try:
        cfg = yaml.safe_load(cfg_path.read_text()) or {}
    except (OSError, yaml.YAMLError) as err:
        raise SafetyModelError(f"{cfg_path}: cannot read it for the safety digest ({err})") from None
    for what, path in (("URDF", spec.urdf_path), ("capsule file", spec.capsules_path)):
        if not Path(path).is_file():
            raise SafetyModelError(f"robot {spec.name!r}: {what} {path} not found")
    meshes = mesh_files(Path(spec.urdf_path), Path(spec.folder))
    covered = {Path(p).resolve() for p in (spec.urdf_path, spec.capsules_path, cfg_path, *meshes.values())}
    return {
        "schema": SAFETY_SCHEMA,
        "robot": spec.name,
        "urdf": sha256_file(Path(spec.urdf_path)),
        "meshes": {name: sha256_file(path) for name, path in meshes.items()},
        "capsules": sha256_file(Path(spec.capsules_path)),
        "collision": json.loads(json.dumps(cfg.get("collision") or {}, sort_keys=True, default=str)),
        "robot_yaml": sha256_file(cfg_path),
        "folder_files": {rel: sha256_file(path) for rel, path in folder_files(Path(spec.folder), covered).items()},
        "base_link": spec.base_link,
        "controlled_joints": list(spec.controlled_joints),
        "locked_joint_values": {k: repr(float(v)) for k, v in sorted(spec.locked_joint_values.items())},
        "control_period_s": repr(float(spec.control_period_s)),
        "limits": {"lower": _floats(kin.lower), "upper": _floats(kin.upper), "velocity": _floats(kin.velocity_limit)},
    }


def digest_of(parts: dict[str, Any]) -> str:
    """sha256 of the parts' canonical JSON."""
    return hashlib.sha256(json.dumps(parts, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def safety_model(kin: RobotKinematics) -> dict[str, Any]:
    """{"digest": sha256, "parts": `safety_parts`} of a robot's current safety model."""
    parts = safety_parts(kin)
    return {"digest": digest_of(parts), "parts": parts}


PART_NAMES = {"urdf": "the URDF", "meshes": "the URDF's mesh files", "capsules": "the capsule file",
              "collision": "robot.yaml's collision section (pair filter, margin)", "robot_yaml": "robot.yaml",
              "folder_files": "other files of the robot folder", "base_link": "the base link",
              "controlled_joints": "the controlled joints", "locked_joint_values": "the locked joint values",
              "control_period_s": "the control period", "limits": "the joint limits", "robot": "the robot",
              "schema": "the digest schema"}


def changed_parts(recorded: dict[str, Any], current: dict[str, Any]) -> list[str]:
    """What differs between a recorded and the current safety model (readable names)."""
    old, new = recorded.get("parts") or {}, current.get("parts") or {}
    out = []
    for key in sorted(set(old) | set(new)):
        if old.get(key) != new.get(key):
            name = PART_NAMES.get(key, key)
            if key in ("folder_files", "meshes") and isinstance(old.get(key), dict) and isinstance(new.get(key), dict):
                a, b = old[key], new[key]
                names = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
                name += f" ({', '.join(names[:4])}{', ...' if len(names) > 4 else ''})"
            out.append(name)
    return out or ["the digest"]


def verify_hint(robot: str, folder: Path | str) -> str:
    """How to check or rebuild a model folder for the current safety model."""
    return (f"run `lwl2 model verify --robot {robot} --model {folder}` to check every bank pose and graph node and "
            f"edge against the current safety model (it re-signs the manifest when all pass), or rebuild the model "
            f"(`lwl2 dataset build --robot {robot}`, `lwl2 train --robot {robot}`, `lwl2 graph build --robot {robot}`)")


def check_recorded(manifest: dict[str, Any], kin: RobotKinematics, where: Path | str, folder: Path | str) -> None:
    """Raise `SafetyModelError` unless `manifest["safety_model"]` is the robot's current safety model."""
    recorded = manifest.get("safety_model")
    name = kin.spec.name
    if not isinstance(recorded, dict) or "digest" not in recorded:
        raise SafetyModelError(f"{where}: records no safety-model digest, so its poses were never checked against "
                               f"robot {name!r}'s current safety model; {verify_hint(name, folder)}")
    current = safety_model(kin)
    if recorded["digest"] != current["digest"]:
        raise SafetyModelError(f"{where}: built for another safety model of robot {name!r} (changed: "
                               f"{', '.join(changed_parts(recorded, current))}); {verify_hint(name, folder)}")


def signed(manifest: dict[str, Any], kin: RobotKinematics, verified: dict[str, Any]) -> dict[str, Any]:
    """`manifest` with `safety_model` = the robot's current safety model and `verified` (what was checked against
    it: counts, margin, verdict path, when and by what); not written."""
    return {**manifest, "safety_model": {**safety_model(kin), "verified": verified}}
