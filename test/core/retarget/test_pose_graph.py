"""Pose graph: shortest-path properties on random graphs, and free edges on a real robot."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.sparse.csgraph import floyd_warshall

from lwl2_ros.core.retarget.pose_graph import PoseGraph, PoseGraphError, build_pose_graph
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.segment_check import line_is_free, steps_needed


def random_graph(rng, n=40, p=0.08) -> PoseGraph:
    nodes = rng.uniform(-1, 1, (n, 3))
    pairs = [(i, j) for i, j in itertools.combinations(range(n), 2) if rng.random() < p]
    costs = rng.integers(1, 9, len(pairs)).astype(float)
    return PoseGraph(nodes, np.array(pairs).reshape(-1, 2), costs, np.full(3, 0.05))


@pytest.mark.parametrize("seed", range(5))
def test_shortest_paths_are_valid_and_shortest(seed):
    rng = np.random.default_rng(seed)
    graph = random_graph(rng)
    dense = graph._adjacency.toarray()
    hops = floyd_warshall(dense > 0, directed=False, unweighted=True)
    weighted = floyd_warshall(dense, directed=False)
    edges = {frozenset(e) for e in graph.edges.tolist()}
    for start, goal in rng.integers(0, graph.n_nodes, (30, 2)):
        for use_weights, reference in ((False, hops), (True, weighted)):
            path = graph.shortest_path(int(start), int(goal), weighted=use_weights)
            if not np.isfinite(reference[start, goal]):
                assert path is None
                continue
            assert path[0] == start and path[-1] == goal
            assert all(frozenset((a, b)) in edges for a, b in zip(path, path[1:]))
            if use_weights:
                cost = sum(dense[a, b] for a, b in zip(path, path[1:]))
                assert cost == pytest.approx(reference[start, goal])
            else:
                assert len(path) - 1 == reference[start, goal]


def test_summary_and_errors(tmp_path):
    graph = random_graph(np.random.default_rng(0), n=30, p=0.3)
    info = graph.summary()
    assert info["nodes"] == 30 and info["edges"] == len(graph.edges) and info["components"] >= 1
    with pytest.raises(PoseGraphError, match="not in the graph"):
        graph.shortest_path(0, 99)
    path = graph.save(tmp_path / "graph.npz")
    with pytest.raises(PoseGraphError, match="has no manifest.json"):  # nothing to check its checksum against
        PoseGraph.load(path)
    again = PoseGraph.load(path, verify=False)
    np.testing.assert_array_equal(again.edges, graph.edges)
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(PoseGraphError, match="not a readable pose graph"):
        PoseGraph.load(tmp_path / "bad.npz", verify=False)
    data = path.read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(PoseGraphError, match="cut.npz: not a readable pose graph"):  # truncated: no traceback
        PoseGraph.load(tmp_path / "cut.npz", verify=False)


def test_signed_graph_loads_and_a_changed_one_or_another_safety_model_is_refused(models, rng, tmp_path):
    """`sign_graph` (what `lwl2 graph build` calls) puts the graph's sha256 and the safety model into the manifest
    beside it; a changed file, or a robot whose safety model differs (here: another clearance margin), is refused."""
    import shutil

    import yaml

    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.io.model_verify import sign_graph

    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    poses = kin.random_poses(300, rng)
    nodes = np.array([q for q in poses if checker.is_feasible(q)][:40])
    path = build_pose_graph(checker, nodes, neighbours=4).save(tmp_path / "pose_graph.npz")
    sign_graph(path, checker, "test")
    assert PoseGraph.load(path, checker).n_nodes == len(nodes)
    robot = tmp_path / "theo_wider"  # the same robot with a 30 mm clearance margin
    shutil.copytree(kin.spec.folder, robot, ignore=shutil.ignore_patterns("lwl2", "ale"))
    cfg = yaml.safe_load((robot / "robot.yaml").read_text())
    cfg["collision"]["clearance_margin_m"] = 0.03
    (robot / "robot.yaml").write_text(yaml.safe_dump(cfg))
    wider = FeasibilityChecker(RobotKinematics(str(robot)))
    with pytest.raises(PoseGraphError, match=r"another safety model .*collision section.*lwl2 model verify"):
        PoseGraph.load(path, wider)
    with open(path, "ab") as fh:
        fh.write(b"\0")
    with pytest.raises(PoseGraphError, match="pose_graph.npz: sha256 .* does not match"):
        PoseGraph.load(path, checker)


def test_real_graph_edges_are_free_at_control_resolution(models, rng):
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    poses = kin.random_poses(400, rng)
    nodes = np.array([q for q in poses if checker.is_feasible(q)][:120])
    graph = build_pose_graph(checker, nodes, neighbours=6)
    assert len(graph.edges) > 50
    for (i, j), cost in zip(graph.edges[:40], graph.costs[:40]):
        q0, q1 = nodes[i], nodes[j]
        assert cost == steps_needed(q0, q1, graph.max_step)
        for t in np.linspace(0, 1, int(cost) + 1):  # every command of the edge, one per control period
            assert checker.is_feasible(q0 + t * (q1 - q0))
    start, goal = graph.edges[0]
    path = graph.shortest_path(int(start), int(goal))
    assert path == [start, goal]


def test_line_check_agrees_with_dense_sampling(models):
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    step = kin.velocity_limit * kin.spec.control_period_s
    rng = np.random.default_rng(5)
    free = [q for q in kin.random_poses(200, rng) if checker.is_feasible(q)]
    verdicts = set()
    for q0, q1 in zip(free[::2], free[1::2]):
        dense = all(checker.is_feasible(q0 + t * (q1 - q0)) for t in np.linspace(0, 1, 400))
        fast = line_is_free(checker, q0, q1, step)
        assert dense or not fast  # a line called free is free at every dense sample too
        verdicts.add(fast)
    assert verdicts == {True, False}  # both kinds of line were met


def test_capsule_motion_bound_holds_and_line_checker_agrees(models):
    from lwl2_ros.core.safety.segment_check import LineChecker

    kin, caps, exact = models("coman")
    checker = FeasibilityChecker(kin, caps, exact)
    step = kin.velocity_limit * kin.spec.control_period_s
    lines = LineChecker(checker, step)
    rng = np.random.default_rng(9)
    free = [q for q in kin.random_poses(300, rng) if checker.is_feasible(q)]
    verdicts = set()
    for q0, q1 in zip(free[:40], free[40:80]):
        d0 = caps.distances(q0)
        for t in np.linspace(0, 1, 15):
            q = q0 + t * (q1 - q0)
            assert np.all(np.abs(caps.distances(q) - d0) <= lines.bounds @ np.abs(q - q0) + 1e-12)
        for scale in (0.05, 0.3, 1.0):
            end = q0 + scale * (q1 - q0)
            if checker.is_feasible(end):
                # a certified line is clear at every dense sample (between the control-period samples too)
                dense = all(caps.min_distance(q0 + t * (end - q0))[0] >= caps.margin for t in np.linspace(0, 1, 300))
                certified = lines.is_free(q0, end)
                assert dense or not certified
                verdicts.add(certified)
    assert verdicts == {True, False}


def test_bridging_joins_components(models):
    from lwl2_ros.core.retarget.pose_graph import bridge_components

    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    rng = np.random.default_rng(4)
    nodes = np.array([q for q in kin.random_poses(600, rng) if checker.is_feasible(q)][:200])
    sparse = build_pose_graph(checker, nodes, neighbours=1)  # deliberately under-connected
    before, _ = sparse.components()
    bridged = bridge_components(sparse, checker)
    after, _ = bridged.components()
    assert before > 1 and after < before and len(bridged.edges) > len(sparse.edges)
    step = kin.velocity_limit * kin.spec.control_period_s
    for i, j in bridged.edges[len(sparse.edges):]:
        assert line_is_free(checker, nodes[i], nodes[j], step)
