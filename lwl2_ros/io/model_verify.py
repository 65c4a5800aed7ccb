"""Verifying a model folder against a robot's current safety model and signing it (`lwl2 model verify`,
`lwl2 graph build`).

`verify_folder` checks the files' checksums first (a changed or corrupt file is never re-signed: export it again),
then every bank pose, graph node and graph edge (`core/safety/model_check.py`). When all pass it records the robot's
current safety model in the manifest (`safety_model`, with the counts, the margin, the verdict path and the time);
when some fail it changes nothing, unless `drop_infeasible`: then the infeasible bank poses, graph nodes and
edges are removed, the files rewritten and signed, and the folder re-signed. A pose graph the manifest does not
list yet (folders written before graphs were signed) is checked in full like the rest and then listed.
"""

from __future__ import annotations

import datetime
import io
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lwl2_ros.core.data.model_manifest import (
    MANIFEST,
    MODEL_FILES,
    checked_file,
    listed,
    read_manifest,
    sign_files,
    write_manifest,
)
from lwl2_ros.core.retarget.pose_graph import PoseGraph
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.model_check import PoseCheck, check_poses, without_infeasible
from lwl2_ros.core.safety.safety_model import SafetyModelError, check_recorded, signed

from .model_artifacts import ModelArtifactError, load_model_folder, read_pose_bank


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def _verified(checker: FeasibilityChecker, by: str, bank: int | None, nodes: int | None, edges: int | None,
              dropped: dict | None = None) -> dict:
    return {"bank_poses": bank, "graph_nodes": nodes, "graph_edges": edges, "infeasible": 0,
            "dropped": dropped or {}, "margin_m": float(checker.capsules.margin),
            "verdict_path": "native" if checker.native is not None else "python", "by": by, "at": _now()}


@dataclass
class Verification:
    """The outcome of `verify_folder`: counts checked, what failed, whether the manifest was (re-)signed."""

    folder: Path
    bank_poses: int
    graph_nodes: int
    graph_edges: int
    check: PoseCheck
    signed: bool = False
    dropped: dict = field(default_factory=dict)
    digest: str = ""
    was_current: bool = False  # the manifest recorded this safety model already
    graph_was_listed: bool = True

    def summary(self) -> dict:
        c = self.check
        return {"folder": str(self.folder), "bank_poses": self.bank_poses, "graph_nodes": self.graph_nodes,
                "graph_edges": self.graph_edges, "infeasible_bank_poses": int(len(c.bank)),
                "infeasible_graph_nodes": int(len(c.nodes)), "infeasible_graph_edges": int(len(c.edges)),
                "graph_step_stale": bool(c.stale_step), "ok": c.ok, "signed": self.signed, "dropped": self.dropped,
                "digest": self.digest, "was_current": self.was_current, "graph_was_listed": self.graph_was_listed}


def _write_npz(path: Path, **arrays: np.ndarray) -> None:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(buf.getvalue())
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def verify_folder(folder: Path, checker: FeasibilityChecker, drop_infeasible: bool = False,
                  progress: Callable[[str, int], None] | None = None) -> Verification:
    """Check a model folder's bank and graph against `checker` (its robot's current safety model); sign on success
    (see the module docstring)."""
    folder = Path(folder)
    kin = checker.kin
    art = load_model_folder(folder, robot=kin, check_safety=False, with_graph=False)  # checksums, robot, joints
    manifest = art.manifest
    graph_file = folder / MODEL_FILES["pose_graph"]
    graph, graph_listed = None, listed(manifest, "pose_graph")
    if graph_listed:
        checked_file(folder, manifest, "pose_graph", ModelArtifactError)
    if graph_listed or graph_file.exists():
        graph = PoseGraph.load(graph_file, checker, verify=False)  # (checksum checked above when listed)
    try:
        check_recorded(manifest, kin, folder / MANIFEST, folder)
        was_current = True
    except SafetyModelError:
        was_current = False
    check = check_poses(checker, art.bank_q, graph, progress)
    out = Verification(folder, len(art.bank_q), graph.n_nodes if graph else 0, len(graph.edges) if graph else 0,
                       check, was_current=was_current, graph_was_listed=graph_listed or graph is None)
    if check.stale_step:
        return out  # edge costs and checks are for another control step: only `lwl2 graph build` mends that
    if not check.ok and not drop_infeasible:
        return out
    keys = []
    if len(check.bank):
        keep = np.ones(len(art.bank_q), bool)
        keep[check.bank] = False
        q, z = read_pose_bank(folder / MODEL_FILES["pose_bank"])
        _write_npz(folder / MODEL_FILES["pose_bank"], q=q[keep], z=z[keep])
        out.dropped["bank_poses"] = int(len(check.bank))
        manifest = {**manifest, "pose_bank": {**(manifest.get("pose_bank") or {}), "poses": int(keep.sum())}}
        keys.append("pose_bank")
    if graph is not None:
        if len(check.nodes) or len(check.edges):
            graph = without_infeasible(graph, check.nodes, check.edges)
            graph.save(graph_file)
            out.dropped.update({"graph_nodes": int(len(check.nodes)), "graph_edges": int(len(check.edges))})
        keys.append("pose_graph")
    manifest = sign_files(folder, manifest, keys)
    manifest = signed(manifest, kin, _verified(checker, "lwl2 model verify", int(len(art.bank_q) - len(check.bank)),
                                               graph.n_nodes if graph else None, len(graph.edges) if graph else None,
                                               out.dropped))
    write_manifest(folder, manifest)
    out.signed, out.digest = True, manifest["safety_model"]["digest"]
    return out


def sign_graph(path: Path, checker: FeasibilityChecker, by: str) -> Path:
    """Check a pose graph file's nodes and edges against `checker` and record its checksum in the manifest beside
    it (a model folder's, which must record the robot's current safety model; with no manifest there, a graph-only
    one is written). `ModelArtifactError` when a node or edge is infeasible. Returns the path."""
    path = Path(path)
    if path.name != MODEL_FILES["pose_graph"]:
        raise ModelArtifactError(f"{path}: a signed pose graph is named {MODEL_FILES['pose_graph']}")
    kin, folder = checker.kin, path.parent
    graph = PoseGraph.load(path, checker, verify=False)
    check = check_poses(checker, np.zeros((0, kin.n)), graph)
    if not check.ok:
        raise ModelArtifactError(f"{path}: {len(check.nodes)} infeasible nodes and {len(check.edges)} edges that are "
                                 "not free for the robot's current safety model; not signed")
    if (folder / MANIFEST).is_file():
        manifest = read_manifest(folder, ModelArtifactError)
        if manifest.get("robot") != kin.spec.name or list(manifest.get("joint_names") or []) != list(kin.joint_names):
            raise ModelArtifactError(f"{folder / MANIFEST} is for robot {manifest.get('robot')!r}, not "
                                     f"{kin.spec.name!r}")
        try:
            check_recorded(manifest, kin, folder / MANIFEST, folder)
        except SafetyModelError as err:
            raise ModelArtifactError(str(err)) from None
        verified = {**manifest["safety_model"].get("verified", {}), "graph_nodes": graph.n_nodes,
                    "graph_edges": int(len(graph.edges)), "graph_by": by, "graph_at": _now()}
        manifest = sign_files(folder, manifest, ["pose_graph"])
        manifest["safety_model"] = {**manifest["safety_model"], "verified": verified}
    else:
        manifest = {"schema_version": 1, "robot": kin.spec.name, "joint_names": list(kin.joint_names), "files": {},
                    "note": "graph-only manifest: the pose graph's checksum and safety model"}
        manifest = signed(sign_files(folder, manifest, ["pose_graph"]), kin,
                          _verified(checker, by, None, graph.n_nodes, int(len(graph.edges))))
    write_manifest(folder, manifest)
    return path
