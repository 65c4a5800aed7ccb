"""The versioned dataset store: one folder per robot with one .npz per stage and a manifest.json
(sources with their licenses, seeds, counts, feature statistics, the settings of every stage).

Stages are written atomically (temporary file, then rename), so an interrupted build keeps what it
finished and a rerun with the same settings skips those stages.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lwl2_ros.core.errors import Lwl2Error

SCHEMA_VERSION = 1
STAGES = ("paired", "model_pairs", "robot_domain", "mocap_domain")


class DatasetError(Lwl2Error):
    """A missing, incomplete, corrupt or mismatched dataset store."""


def default_store() -> Path:
    """$LWL2_DATA, else ./lwl2_data."""
    return Path(os.environ.get("LWL2_DATA", "lwl2_data"))


def settings_key(settings: dict) -> str:
    """A short stable hash of a stage's settings."""
    return hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode()).hexdigest()[:16]


@dataclass
class DatasetStore:
    """The store folder of one robot: `<root>/<robot>/`."""

    root: Path
    robot: str

    @property
    def folder(self) -> Path:
        return Path(self.root) / self.robot

    @property
    def manifest_path(self) -> Path:
        return self.folder / "manifest.json"

    def manifest(self) -> dict:
        """The manifest, or a fresh one when the folder is new."""
        if not self.manifest_path.is_file():
            return {"schema_version": SCHEMA_VERSION, "robot": self.robot, "stages": {}}
        try:
            doc = json.loads(self.manifest_path.read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise DatasetError(f"{self.manifest_path}: unreadable manifest ({err})") from None
        if doc.get("schema_version") != SCHEMA_VERSION:
            raise DatasetError(f"{self.manifest_path}: schema version {doc.get('schema_version')} is not "
                               f"{SCHEMA_VERSION}; rebuild with `lwl2 dataset build --robot {self.robot} --force`")
        if doc.get("robot") != self.robot:
            raise DatasetError(f"{self.manifest_path}: store is for robot {doc.get('robot')!r}, not {self.robot!r}")
        return doc

    def _write_manifest(self, doc: dict) -> None:
        tmp = self.manifest_path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(doc, indent=2, default=_json_default))
        tmp.replace(self.manifest_path)

    def has_stage(self, stage: str, key: str) -> bool:
        """True when `stage` was written with settings hashing to `key` and its file is present."""
        entry = self.manifest()["stages"].get(stage)
        return bool(entry) and entry.get("key") == key and (self.folder / entry["file"]).is_file()

    def write_stage(self, stage: str, arrays: dict[str, np.ndarray], key: str, info: dict) -> Path:
        """Save a stage's arrays and record it in the manifest."""
        if stage not in STAGES:
            raise DatasetError(f"unknown dataset stage {stage!r}; stages: {STAGES}")
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / f"{stage}.npz"
        tmp = self.folder / f".{stage}.tmp.npz"
        np.savez(tmp, **arrays)
        tmp.replace(path)
        doc = self.manifest()
        doc["stages"][stage] = {"file": path.name, "key": key, "written": time.strftime("%Y-%m-%dT%H:%M:%S"),
                                "counts": {k: int(v.shape[0]) for k, v in arrays.items()}, **info}
        self._write_manifest(doc)
        return path

    def update(self, **fields) -> None:
        doc = self.manifest()
        doc.update(fields)
        self._write_manifest(doc)

    def load_stage(self, stage: str) -> dict[str, np.ndarray]:
        """Arrays of a stage; DatasetError naming the problem when missing or corrupt."""
        entry = self.manifest()["stages"].get(stage)
        if not entry:
            raise DatasetError(f"dataset store {self.folder} has no stage {stage!r}; build it with "
                               f"`lwl2 dataset build --robot {self.robot}`")
        path = self.folder / entry["file"]
        try:
            with np.load(path) as data:
                return {k: data[k] for k in data.files}
        except (OSError, ValueError, EOFError) as err:
            raise DatasetError(f"{path}: unreadable stage file ({err}); rebuild with --force") from None


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
