"""The pose graph of paper §IV-C: nodes are feasible poses (an LA-DPP subset of the bank), edges join
near neighbours in joint space whose straight line is collision-free at control-period resolution;
an edge costs the control periods the velocity limits need. Shortest paths by BFS (hops, as in the
paper) or Dijkstra (control periods)."""

from __future__ import annotations

import zipfile
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, dijkstra
from scipy.spatial import cKDTree

from lwl2_ros.core.data.model_manifest import MANIFEST, checked_file, read_manifest
from lwl2_ros.core.errors import ConfigError, Lwl2Error
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.safety_model import SafetyModelError, check_recorded
from lwl2_ros.core.safety.segment_check import line_is_free, steps_needed

SCHEMA_VERSION = 1


class PoseGraphError(Lwl2Error):
    """A pose graph that cannot be built, loaded or searched."""


@dataclass
class PoseGraph:
    """Nodes (N, n) in controlled-joint order, undirected edges (E, 2) with costs (E,) in control periods."""

    nodes: np.ndarray
    edges: np.ndarray
    costs: np.ndarray
    max_step: np.ndarray  # (n,) largest joint step of one control period used to check the edges

    def __post_init__(self) -> None:
        n_nodes = len(self.nodes)
        self.edges = np.asarray(self.edges, dtype=np.int64).reshape(-1, 2)
        self.costs = np.asarray(self.costs, dtype=float).reshape(-1)
        if len(self.costs) != len(self.edges):
            raise PoseGraphError(f"{len(self.edges)} edges but {len(self.costs)} costs")
        if self.edges.size and (self.edges.min() < 0 or self.edges.max() >= n_nodes):
            raise PoseGraphError(f"edge indices outside 0..{n_nodes - 1}")
        both = np.vstack([self.edges, self.edges[:, ::-1]])
        weights = np.concatenate([self.costs, self.costs])
        self._adjacency: csr_matrix = coo_matrix((weights, (both[:, 0], both[:, 1])), shape=(n_nodes, n_nodes)).tocsr()
        self._tree = cKDTree(self.nodes / self.max_step)

    # ----------------------------------------------------------------- structure
    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    def components(self) -> tuple[int, np.ndarray]:
        """Number of connected components and the label of each node."""
        return connected_components(self._adjacency, directed=False)

    def largest_component_share(self) -> float:
        _, labels = self.components()
        return float(np.bincount(labels).max() / self.n_nodes) if self.n_nodes else 0.0

    def neighbours(self, i: int) -> np.ndarray:
        row = self._adjacency.getrow(i)
        return row.indices

    def summary(self) -> dict:
        count, labels = self.components()
        degree = np.diff(self._adjacency.indptr)
        return {"nodes": self.n_nodes, "edges": int(len(self.edges)), "components": int(count),
                "largest_component_share": float(np.bincount(labels).max() / max(self.n_nodes, 1)),
                "mean_degree": float(degree.mean()) if self.n_nodes else 0.0,
                "isolated_nodes": int((degree == 0).sum())}

    # ----------------------------------------------------------------- search
    def shortest_path(self, start: int, goal: int, weighted: bool = False) -> list[int] | None:
        """Node indices start → goal: fewest hops (BFS) or fewest control periods (Dijkstra); None if
        they are not connected."""
        for i in (start, goal):
            if not 0 <= i < self.n_nodes:
                raise PoseGraphError(f"node {i} is not in the graph (0..{self.n_nodes - 1})")
        if start == goal:
            return [start]
        if weighted:
            _, pred = dijkstra(self._adjacency, directed=False, indices=start, return_predecessors=True)
        else:
            _, pred = breadth_first_order(self._adjacency, start, directed=False, return_predecessors=True)
        if pred[goal] < 0:
            return None
        path = [goal]
        while path[-1] != start:
            path.append(int(pred[path[-1]]))
        return path[::-1]

    def nearest_nodes(self, q: np.ndarray, k: int = 8) -> np.ndarray:
        """Indices of the k nodes nearest to q in control periods (joint steps scaled by max_step)."""
        k = min(k, self.n_nodes)
        _, idx = self._tree.query(np.asarray(q) / self.max_step, k=k)
        return np.atleast_1d(idx)

    def connect(self, checker: FeasibilityChecker, q: np.ndarray, k: int = 8) -> int | None:
        """The nearest node reachable from q by a free straight line, or None."""
        for i in self.nearest_nodes(q, k):
            if line_is_free(checker, q, self.nodes[i], self.max_step):
                return int(i)
        return None

    # ----------------------------------------------------------------- files
    def save(self, path: Path) -> Path:
        path = Path(path)
        tmp = path.with_name(f".{path.name}.tmp.npz")
        np.savez(tmp, schema_version=SCHEMA_VERSION, nodes=self.nodes, edges=self.edges, costs=self.costs,
                 max_step=self.max_step)
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: Path, checker: FeasibilityChecker | None = None, *, verify: bool = True) -> PoseGraph:
        """Load a pose graph file; every problem is a `PoseGraphError` naming the file, never a traceback.

        With `verify` (default) the file must be listed with its sha256 in the `manifest.json` beside it (the model
        folder's, signed by `lwl2 graph build` or `lwl2 model verify`). With `checker` that manifest must be for the
        checker's robot and record its current safety model (`safety_model.check_recorded`), the graph must fit the
        robot's joints, and its nodes are clipped into the joint limits (stored bank poses that float32 rounding put
        up to ~1e-7 rad outside a limit they lie on). `verify=False` only for graphs built in the same process."""
        path = Path(path)
        if verify:
            _verify_file(path, checker)
        try:
            with np.load(path) as data:
                if int(data["schema_version"]) != SCHEMA_VERSION:
                    raise PoseGraphError(f"{path}: pose graph schema {int(data['schema_version'])}, "
                                         f"expected {SCHEMA_VERSION}")
                nodes, edges, costs, max_step = (np.asarray(data[k]) for k in ("nodes", "edges", "costs", "max_step"))
        except (OSError, ValueError, KeyError, EOFError, TypeError, zipfile.BadZipFile, zlib.error) as err:
            raise PoseGraphError(f"{path}: not a readable pose graph ({type(err).__name__}: {err})") from None
        nodes, max_step = nodes.astype(float), max_step.astype(float)
        if nodes.ndim != 2 or len(nodes) < 1 or max_step.shape != nodes.shape[1:]:
            raise PoseGraphError(f"{path}: nodes {nodes.shape} and max_step {max_step.shape} do not fit together")
        if not (np.isfinite(nodes).all() and np.isfinite(max_step).all() and (max_step > 0).all()
                and np.isfinite(costs.astype(float)).all()):
            raise PoseGraphError(f"{path}: non-finite nodes or costs, or a max_step that is not > 0")
        if checker is not None:
            kin = checker.kin
            if nodes.shape[1] != kin.n:
                raise PoseGraphError(f"{path}: poses of {nodes.shape[1]} joints, robot {kin.spec.name!r} has {kin.n}")
            nodes = kin.clip(nodes)
        return cls(nodes, edges, costs, max_step)


def _verify_file(path: Path, checker: FeasibilityChecker | None) -> None:
    """The graph file's sha256 against the manifest beside it; with `checker`, its robot and safety model."""
    folder = path.parent
    manifest = read_manifest(folder, PoseGraphError)
    listed = checked_file(folder, manifest, "pose_graph", PoseGraphError)
    if listed.name != path.name:
        raise PoseGraphError(f"{folder / MANIFEST} lists the pose graph {listed.name!r}, not {path.name!r}; load the "
                             "graph of a model folder, or rebuild it with `lwl2 graph build`")
    if checker is None:
        return
    kin = checker.kin
    robot, joints = manifest.get("robot"), manifest.get("joint_names")
    if robot != kin.spec.name or list(joints or []) != list(kin.joint_names):
        raise PoseGraphError(f"{folder / MANIFEST}: the pose graph is for robot {robot!r} with joints {joints}, not "
                             f"{kin.spec.name!r} with {list(kin.joint_names)}")
    try:
        check_recorded(manifest, kin, path, folder)
    except SafetyModelError as err:
        raise PoseGraphError(str(err)) from None


def build_pose_graph(checker: FeasibilityChecker, nodes: np.ndarray, neighbours: int = 10,
                     radius: float | None = None, period_s: float | None = None,
                     progress: Callable[[int], None] | None = None) -> PoseGraph:
    """Join every node to its `neighbours` nearest nodes (within `radius` control periods if given)
    whose straight line is free, checked at the joint step of one control period."""
    kin = checker.kin
    nodes = np.asarray(nodes, dtype=float)
    if nodes.ndim != 2 or nodes.shape[1] != kin.n or len(nodes) < 2:
        raise ConfigError(f"pose graph nodes must be (N >= 2, {kin.n}), got {nodes.shape}")
    if neighbours < 1:
        raise ConfigError(f"neighbours must be >= 1, got {neighbours}")
    period = kin.spec.control_period_s if period_s is None else float(period_s)
    max_step = kin.velocity_limit * period  # (n,)
    tree = cKDTree(nodes / max_step)
    k = min(neighbours + 1, len(nodes))
    dist, idx = tree.query(nodes / max_step, k=k, distance_upper_bound=np.inf if radius is None else radius)
    edges, costs, seen = [], [], set()
    for i in range(len(nodes)):
        for d, j in zip(np.atleast_1d(dist[i]), np.atleast_1d(idx[i])):
            if j == i or j >= len(nodes) or not np.isfinite(d):
                continue
            key = (min(i, j), max(i, j))
            if key in seen:
                continue
            seen.add(key)
            if line_is_free(checker, nodes[i], nodes[j], max_step):
                edges.append(key)
                costs.append(steps_needed(nodes[i], nodes[j], max_step))
        if progress is not None:
            progress(1)
    return PoseGraph(nodes, np.array(edges, dtype=np.int64).reshape(-1, 2), np.array(costs, float), max_step)


def bridge_components(graph: PoseGraph, checker: FeasibilityChecker, candidates: int = 30,
                      progress: Callable[[int], None] | None = None) -> PoseGraph:
    """Join smaller components to the largest: for each node outside it, try free straight lines to its
    `candidates` nearest nodes inside it (nearest first) until its component is joined."""
    count, labels = graph.components()
    if count <= 1:
        return graph
    main = int(np.bincount(labels).argmax())
    inside = np.flatnonzero(labels == main)
    tree = cKDTree(graph.nodes[inside] / graph.max_step)
    joined = {main}
    new_edges, new_costs = [], []
    for i in np.flatnonzero(labels != main):
        if labels[i] in joined:
            if progress is not None:
                progress(1)
            continue
        _, near = tree.query(graph.nodes[i] / graph.max_step, k=min(candidates, len(inside)))
        for j in inside[np.atleast_1d(near)]:
            if line_is_free(checker, graph.nodes[i], graph.nodes[j], graph.max_step):
                new_edges.append((min(i, j), max(i, j)))
                new_costs.append(steps_needed(graph.nodes[i], graph.nodes[j], graph.max_step))
                joined.add(int(labels[i]))
                break
        if progress is not None:
            progress(1)
    if not new_edges:
        return graph
    return PoseGraph(graph.nodes, np.vstack([graph.edges, np.array(new_edges)]),
                     np.concatenate([graph.costs, new_costs]), graph.max_step)
