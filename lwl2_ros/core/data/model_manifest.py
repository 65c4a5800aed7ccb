"""The checksums of a model folder's files, in its `manifest.json`.

Every model file (the three ONNX graphs, the pose bank and, when there is one, the pose graph) is listed under
`files.<key>` with its name, sha256 and size; a file that is listed but missing or different, or a model file that
lies in the folder without being listed, is refused with an error naming the file and what to do. The manifest
is written atomically (temporary name, fsync, rename); `sign_files` records new checksums (after `lwl2 graph build`
or `lwl2 model verify --drop-infeasible` rewrote a file).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from lwl2_ros.core.errors import Lwl2Error

MANIFEST = "manifest.json"
MODEL_FILES = {"encoder_human": "encoder_human.onnx", "encoder_robot": "encoder_robot.onnx",
               "decoder_robot": "decoder_robot.onnx", "pose_bank": "pose_bank.npz", "pose_graph": "pose_graph.npz"}
"""Every model file a folder may hold (key → file name)."""
REQUIRED_FILES = ("encoder_human", "encoder_robot", "decoder_robot", "pose_bank")
"""Files every trained model folder has (the pose graph is optional)."""


class ModelFileError(Lwl2Error):
    """A model file that is missing, changed, unlisted or unreadable, or a manifest that cannot be read."""


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_manifest(folder: Path, error: type[Lwl2Error] = ModelFileError) -> dict:
    """The folder's manifest as a dict; `error` when it is missing or not a JSON object."""
    path = Path(folder) / MANIFEST
    if not path.is_file():
        raise error(f"{folder} has no {MANIFEST}; it is not a model folder written by `lwl2 train`")
    try:
        manifest = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise error(f"{path}: unreadable manifest ({err})") from None
    if not isinstance(manifest, dict):
        raise error(f"{path}: expected a JSON object")
    return manifest


def write_manifest(folder: Path, manifest: dict) -> Path:
    """Write `manifest.json` atomically; returns its path."""
    path = Path(folder) / MANIFEST
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w") as fh:
        fh.write(json.dumps(manifest, indent=2))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def listed(manifest: dict, key: str) -> bool:
    files = manifest.get("files")
    return isinstance(files, dict) and key in files


def checked_file(folder: Path, manifest: dict, key: str, error: type[Lwl2Error] = ModelFileError) -> Path:
    """The path of listed file `key` after its sha256 matched; `error` naming the file otherwise."""
    folder = Path(folder)
    where = folder / MANIFEST
    files = manifest.get("files")
    entry = files.get(key) if isinstance(files, dict) else None
    if not isinstance(entry, dict) or "file" not in entry or "sha256" not in entry:
        raise error(f"{where}: files.{key} (file name and sha256) is missing")
    name = str(entry["file"])
    if Path(name).name != name:
        raise error(f"{where}: files.{key} names {name!r}; model files lie in the folder itself")
    path = folder / name
    if not path.is_file():
        raise error(f"model file missing: {path} (named in {where})")
    digest = sha256_file(path)
    if digest != entry["sha256"]:
        raise error(f"{path}: sha256 {digest[:12]}… does not match the manifest's {str(entry['sha256'])[:12]}…; the "
                    "file was changed or is incomplete: export the model again (or rebuild the pose graph with "
                    "`lwl2 graph build`)")
    return path


def check_unlisted(folder: Path, manifest: dict, error: type[Lwl2Error] = ModelFileError,
                   keys: list[str] | tuple[str, ...] | None = None) -> None:
    """`error` for a model file in the folder (of `keys`, default all) that the manifest does not list (its
    checksum is unknown)."""
    for key in MODEL_FILES if keys is None else keys:
        name = MODEL_FILES[key]
        if (Path(folder) / name).exists() and not listed(manifest, key):
            raise error(f"{Path(folder) / name} is not in {Path(folder) / MANIFEST}'s checksums, so its integrity "
                        "cannot be checked: rebuild it (`lwl2 graph build` for a pose graph), check and sign it with "
                        "`lwl2 model verify`, or remove it")


def sign_files(folder: Path, manifest: dict, keys: list[str] | tuple[str, ...]) -> dict:
    """`manifest` with files.<key> = {file, sha256, bytes} of each key's file as it is now (not written)."""
    files = dict(manifest.get("files") or {})
    for key in keys:
        path = Path(folder) / MODEL_FILES[key]
        files[key] = {"file": path.name, "sha256": sha256_file(path), "bytes": path.stat().st_size}
    return {**manifest, "files": files}
