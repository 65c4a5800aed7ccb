"""Checking a model folder's poses against a robot's current safety model: every pose bank entry and every pose
graph node must be feasible (`FeasibilityChecker.is_feasible`: limits, capsules with the robot's margin, the exact
geometry), and every graph edge's straight line free at control-period resolution (`segment_check.line_is_free`,
the check `lwl2 graph build` makes its edges with). `lwl2 model verify` reports the counts and, when nothing is
infeasible, records the safety model in the manifest; `drop_infeasible` gives the bank and graph without the
poses and edges that failed."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lwl2_ros.core.retarget.pose_graph import PoseGraph
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.segment_check import line_is_free

Progress = Callable[[int], None] | None


def infeasible_poses(checker: FeasibilityChecker, poses: np.ndarray, progress: Progress = None) -> np.ndarray:
    """Indices of the (M, n) poses that are not feasible (ascending)."""
    bad = []
    for i, q in enumerate(np.asarray(poses, dtype=float)):
        if not checker.is_feasible(q):
            bad.append(i)
        if progress is not None and (i + 1) % 1000 == 0:
            progress(1000)
    if progress is not None and len(poses) % 1000:
        progress(len(poses) % 1000)
    return np.array(bad, dtype=np.int64)


def control_step(checker: FeasibilityChecker) -> np.ndarray:
    """(n,) the largest joint step of one control period: velocity limits × the robot's control period."""
    kin = checker.kin
    return kin.velocity_limit * kin.spec.control_period_s


def infeasible_edges(checker: FeasibilityChecker, graph: PoseGraph, progress: Progress = None) -> np.ndarray:
    """Indices of the graph's edges whose straight line is not free at the robot's current control step (the
    samples between the ends: the ends are the nodes, checked as poses themselves)."""
    step = control_step(checker)
    bad = []
    for e, (i, j) in enumerate(graph.edges):
        if not line_is_free(checker, graph.nodes[i], graph.nodes[j], step):
            bad.append(e)
        if progress is not None and (e + 1) % 100 == 0:
            progress(100)
    if progress is not None and len(graph.edges) % 100:
        progress(len(graph.edges) % 100)
    return np.array(bad, dtype=np.int64)


@dataclass
class PoseCheck:
    """What failed: bank pose, graph node and graph edge indices; whether the graph was made for other velocity
    limits or another control period (its edge costs and checks then need `lwl2 graph build`)."""

    bank: np.ndarray
    nodes: np.ndarray
    edges: np.ndarray
    stale_step: bool = False

    @property
    def ok(self) -> bool:
        return not (len(self.bank) or len(self.nodes) or len(self.edges) or self.stale_step)


def check_poses(checker: FeasibilityChecker, bank_q: np.ndarray, graph: PoseGraph | None,
                progress: Callable[[str, int], None] | None = None) -> PoseCheck:
    """Check a bank (M, n) and an optional graph against `checker`; `progress(what, count)` as they go."""
    def tick(what: str) -> Progress:
        return None if progress is None else (lambda n: progress(what, n))

    bank = infeasible_poses(checker, bank_q, tick("bank"))
    if graph is None:
        return PoseCheck(bank, np.zeros(0, np.int64), np.zeros(0, np.int64))
    nodes = infeasible_poses(checker, graph.nodes, tick("nodes"))
    edges = infeasible_edges(checker, graph, tick("edges"))
    stale = graph.max_step.shape != control_step(checker).shape or not np.allclose(
        graph.max_step, control_step(checker), rtol=1e-12, atol=0.0)
    return PoseCheck(bank, nodes, edges, bool(stale))


def without_infeasible(graph: PoseGraph, nodes: np.ndarray, edges: np.ndarray) -> PoseGraph:
    """The graph without the given nodes, their edges and the given edges (nodes renumbered)."""
    keep_node = np.ones(graph.n_nodes, bool)
    keep_node[nodes] = False
    keep_edge = np.ones(len(graph.edges), bool)
    keep_edge[edges] = False
    keep_edge &= keep_node[graph.edges].all(axis=1) if len(graph.edges) else keep_edge
    new_index = np.cumsum(keep_node) - 1  # (N,) old → new node index
    return PoseGraph(graph.nodes[keep_node], new_index[graph.edges[keep_edge]], graph.costs[keep_edge], graph.max_step)
