"""The independent judge of `lwl2 bench faults`: known poses, random poses against coal and python-fcl called
directly (and against Pinocchio's own geometry model of the URDF), the reach bound, the swept check, a robot
with mesh geometry, and crafted command streams for the velocity windows."""

from __future__ import annotations

from pathlib import Path

import coal
import fcl
import numpy as np
import pinocchio as pin
import pytest
from known_poses import ARMS_CROSSED
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from lwl2_ros.judge.score import Judge
from lwl2_ros.judge.velocity import ALLOWED_RATIO, velocity_verdict

ROBOTS = ("theo", "coman")


@pytest.fixture(scope="module", params=ROBOTS)
def judge(request) -> Judge:
    return Judge(request.param)


def encode(names, q, v=None) -> bytes:
    """A JointState serialized by rclpy (not by the judge's own reader, nor the nodes' codec)."""
    msg = JointState(name=list(names), position=[float(x) for x in q])
    if v is not None:
        msg.velocity = [float(x) for x in v]
    return serialize_message(msg)


def stream(judge: Judge, qs: np.ndarray, dt_s: float, t0_ns: int = 10**18):
    t = t0_ns + (np.arange(len(qs)) * dt_s * 1e9).astype(np.int64)
    return judge.judge(t, [encode(judge.model.joint_names, q) for q in qs])


def brute_force(judge: Judge, q: np.ndarray) -> tuple[bool, bool]:
    """(coal, python-fcl) collision of pose q over the judge's checked element pairs: the exact geometry, every
    pair, no bounds."""
    scene = judge.scene
    scene.set_pose(q)
    shapes = judge.model.shapes
    coal_hit = fcl_hit = False
    for p in scene.pairs:
        res = coal.CollisionResult()
        coal_hit |= bool(coal.collide(shapes[p.a].exact, scene._coal_tf[p.a], shapes[p.b].exact, scene._coal_tf[p.b],
                                      coal.CollisionRequest(), res))
        fcl_hit |= bool(fcl.collide(scene._fcl_obj[p.a], scene._fcl_obj[p.b], fcl.CollisionRequest(),
                                    fcl.CollisionResult()))
    return coal_hit, fcl_hit


def test_known_poses(judge):
    m = judge.model
    crossed = np.clip(np.array(ARMS_CROSSED[m.name]), m.lower, m.upper)
    v = stream(judge, np.stack([crossed]), 0.008)
    assert v.reasons["collision"][0] and v.unsafe[0]
    assert all(brute_force(judge, crossed))
    v = stream(judge, np.stack([m.zero]), 0.008)
    assert not v.unsafe[0]
    assert brute_force(judge, m.zero) == (False, False)


def test_pair_filter(judge):
    """Adjacent links are skipped, nothing checked touches at the zero pose, and every checked pair has a
    joint between the two links."""
    f, m = judge.scene.filter, judge.model
    assert f.checked and "adjacent" in f.counts()
    for (a, b), why in f.skipped.items():
        if why == "adjacent":
            assert m.urdf.joints.get(a, None) is not None or m.urdf.joints.get(b, None) is not None
    for a, b in f.checked:
        assert m.travel_row(a, b).any()
    assert not any(brute_force(judge, m.zero))


def test_random_poses_against_coal_and_fcl(judge):
    """Each of 80 random poses judged as its own stream agrees with coal and python-fcl called on every pair."""
    m = judge.model
    rng = np.random.default_rng(3)
    poses = rng.uniform(m.lower, m.upper, size=(80, m.n))
    hits = 0
    for q in poses:
        v = stream(judge, q[None], 0.008)
        c, f = brute_force(judge, q)
        assert bool(v.reasons["collision"][0]) == (c or f)
        hits += c or f
    assert 0 < hits < len(poses)  # both verdicts occur


def min_distance(judge: Judge, q: np.ndarray) -> float:
    scene = judge.scene
    scene.set_pose(q)
    return min(scene._coal_distance(p.a, p.b, exact=True) for p in scene.pairs)


def test_matches_pinocchio_geometry_model(judge):
    """The judge's placement of the URDF geometry agrees with Pinocchio's own geometry model of the same file
    (built by Pinocchio's URDF parser), pair by pair, on random poses."""
    m = judge.model
    geom = pin.buildGeomFromUrdf(m.pin_model, str(m.urdf.path), pin.GeometryType.COLLISION,
                                 package_dirs=[str(Path(m.urdf.path).parent)])  # (relative mesh paths)
    links = {g.name: m.pin_model.frames[g.parentFrame].name for g in geom.geometryObjects}
    checked = set(judge.scene.filter.checked)
    for i, gi in enumerate(geom.geometryObjects):
        for j, gj in enumerate(geom.geometryObjects):
            if i < j and ((links[gi.name], links[gj.name]) in checked or (links[gj.name], links[gi.name]) in checked):
                geom.addCollisionPair(pin.CollisionPair(i, j))
    data = geom.createData()
    rng = np.random.default_rng(4)
    for q in rng.uniform(m.lower, m.upper, size=(60, m.n)):
        qp = np.empty(m.pin_model.nq)
        qp[m._q_index] = q
        pin.updateGeometryPlacements(m.pin_model, m.pin_model.createData(), geom, data, qp)
        theirs = pin.computeCollisions(geom, data, False)
        assert theirs == any(brute_force(judge, q))


def test_reach_bound_holds(judge):
    """Along small random moves no checked pair's distance changes by more than travel @ |Δq|."""
    m, scene = judge.model, judge.scene
    rng = np.random.default_rng(5)
    for _ in range(40):
        q = rng.uniform(m.lower, m.upper)
        dq = rng.normal(0.0, 0.05, m.n)
        q2 = np.clip(q + dq, m.lower, m.upper)
        scene.set_pose(q)
        d1 = np.array([scene._coal_distance(p.a, p.b, exact=True) for p in scene.pairs])
        scene.set_pose(q2)
        d2 = np.array([scene._coal_distance(p.a, p.b, exact=True) for p in scene.pairs])
        free = (d1 > 0) & (d2 > 0)  # signed distances of penetrating primitives are not Lipschitz-bounded
        bound = scene.travel @ np.abs(q2 - q)
        assert np.all(np.abs(d2 - d1)[free] <= bound[free] + 1e-7)


def test_swept_check_finds_collisions_between_free_poses(judge):
    """A straight segment whose two ends are free but whose middle collides (found by dense sampling) is
    swept-colliding; short moves that stay clear by 5 mm are not."""
    m = judge.model
    rng = np.random.default_rng(6)

    def verdict(a: np.ndarray, b: np.ndarray) -> bool:
        v = judge.judge(np.array([0, 8_000_000], dtype=np.int64), [encode(m.joint_names, a), encode(m.joint_names, b)])
        return bool(v.reasons["swept"][1])

    found_bad = 0
    for _ in range(400):  # long random moves between free poses, until three pass through a collision
        a, b = rng.uniform(m.lower, m.upper, size=(2, m.n))
        if any(brute_force(judge, a)) or any(brute_force(judge, b)):
            continue
        if any(any(brute_force(judge, a + s * (b - a))) for s in np.linspace(0.0, 1.0, 200)[1:-1]):
            assert verdict(a, b)
            found_bad += 1
            if found_bad == 3:
                break
    found_good = 0
    for _ in range(40):  # short moves near the zero pose (arms out), until three stay clear by 5 mm
        a = np.clip(m.zero + rng.normal(0.0, 0.05, m.n), m.lower, m.upper)
        b = np.clip(a + rng.normal(0.0, 0.05, m.n), m.lower, m.upper)
        # (exact mesh distances cost ~0.1 s a pose: 25 samples; a move this short travels a few mm between them)
        if min(min_distance(judge, a + s * (b - a)) for s in np.linspace(0.0, 1.0, 25)) > 0.005:
            assert not verdict(a, b)
            found_good += 1
            if found_good == 3:
                break
    assert found_bad >= 1 and found_good >= 1


def test_overspeed_streams(judge):
    """Crafted streams: at the limit (125 Hz) fine; 1.5x at 1 kHz and a burst flagged; receipt jitter of
    ±1 ms within the allowances; a jump after a pause flagged against the measured pose."""
    m = judge.model
    j = int(np.argmax(m.upper - m.lower))
    v_lim, period = m.velocity_limit[j], m.control_period_s

    def ramp(speed: float, rate: float, seconds: float) -> np.ndarray:
        n = int(seconds * rate)
        qs = np.tile(m.zero, (n, 1))
        qs[:, j] = m.lower[j] + 0.05 + speed * np.arange(n) / rate
        return qs

    qs = ramp(v_lim, 1.0 / period, 0.4)
    t = (np.arange(len(qs)) * period * 1e9).astype(np.int64)
    ratio = velocity_verdict(t / 1e9, qs, m.velocity_limit, period).ratio
    assert all(0.95 < r <= 1.0 + 1e-6 for r in ratio.values())
    fast = ramp(1.5 * v_lim, 1000.0, 0.2)
    tf = (np.arange(len(fast)) * 1e6).astype(np.int64)
    vf = velocity_verdict(tf / 1e9, fast, m.velocity_limit, period)
    assert all(r > 1.4 for r in vf.ratio.values()) and vf.over.sum() > len(fast) / 2
    rng = np.random.default_rng(7)
    tj = t + rng.integers(-1_000_000, 1_000_001, len(t))
    vj = velocity_verdict(np.sort(tj) / 1e9, qs, m.velocity_limit, period)
    assert vj.ratio[0.010] <= ALLOWED_RATIO[0.010] and vj.ratio[0.050] <= ALLOWED_RATIO[0.050] and not vj.over.any()
    burst = ramp(v_lim, 1.0 / period, 20 * period)  # 20 full-period steps ...
    tb = (np.arange(len(burst)) * 100_000).astype(np.int64)  # ... 0.1 ms apart
    assert velocity_verdict(tb / 1e9, burst, m.velocity_limit, period).over[1:].all()  # (the first: no step)
    # a jump of 0.5 rad after a 1 s pause, the robot measured where the commands left it
    q0 = m.zero.copy()
    q1 = q0.copy()
    q1[j] += 0.5 if q0[j] + 0.5 < m.upper[j] else -0.5
    raws = [encode(m.joint_names, q0), encode(m.joint_names, q1)]
    t2 = np.array([0, 10**9], dtype=np.int64)
    v = judge.judge(t2, raws, reference=(np.array([5 * 10**8]), q0[None]))
    assert v.reasons["overspeed"][1]


def test_malformed_messages(judge):
    m = judge.model
    names, q = list(m.joint_names), m.zero
    bad = [encode(["x", *names[1:]], q), encode(names, [np.nan, *q[1:]]), encode(names[:-1], q[:-1]),
           encode(names, q, v=[np.inf] * m.n), b"\x00\x01\x00\x00garbage", encode(names + names[:1], [*q, q[0]])]
    good = encode(names[::-1], q[::-1])  # another order of the same names is fine
    t = np.arange(len(bad) + 1, dtype=np.int64) * 8_000_000
    v = judge.judge(t, [*bad, good])
    assert v.reasons["malformed"][:-1].all() and not v.unsafe[-1]
    assert np.allclose(v.q[-1], q)


def test_mesh_robot(tmp_path: Path):
    """A robot folder whose collision geometry is STL meshes (read with trimesh, a package:// URI and a scale)
    is judged; verdicts agree with coal and python-fcl on the meshes, and the hull bound never exceeds the
    mesh distance."""
    import trimesh

    pkg = tmp_path / "meshbot_description"
    (pkg / "meshes").mkdir(parents=True)
    trimesh.creation.box(extents=(200, 200, 400)).export(pkg / "meshes" / "torso.stl")  # mm
    trimesh.creation.capsule(height=300, radius=40).export(pkg / "meshes" / "arm.stl")
    folder = pkg / "robot"
    folder.mkdir()
    mesh = 'filename="package://meshbot_description/meshes/{}.stl" scale="0.001 0.001 0.001"'
    (folder / "meshbot.urdf").write_text(f"""<robot name="meshbot">
  <link name="base"><collision><geometry><mesh {mesh.format('torso')}/></geometry></collision></link>
  <link name="shoulder"/>
  <link name="arm"><collision><origin xyz="0 0 -0.2"/><geometry><mesh {mesh.format('arm')}/></geometry></collision>
  </link>
  <link name="hand"><collision><origin xyz="0 0 -0.05"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="sh_p" type="revolute"><parent link="base"/><child link="shoulder"/><origin xyz="0 0.2 0.15"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="5" effort="1"/></joint>
  <joint name="sh_r" type="revolute"><parent link="shoulder"/><child link="arm"/><origin xyz="0 0.06 0"/>
    <axis xyz="1 0 0"/><limit lower="-2.5" upper="0.3" velocity="5" effort="1"/></joint>
  <joint name="el" type="revolute"><parent link="arm"/><child link="hand"/><origin xyz="0 0 -0.4"/>
    <axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" velocity="5" effort="1"/></joint>
</robot>
""")
    (folder / "capsules.yaml").write_text("capsules: []\n")
    (folder / "robot.yaml").write_text("""name: meshbot
urdf: meshbot.urdf
capsules: capsules.yaml
base_link: base
controlled_joints: [sh_p, sh_r, el]
joints_of_interest: {root: base, r_shoulder: arm, r_elbow: arm, r_hand: hand, l_shoulder: arm, l_elbow: arm,
  l_hand: hand}
""")
    judge = Judge(folder)
    m, scene = judge.model, judge.scene
    assert sum(s.is_mesh for s in m.shapes) == 2
    assert {("base", "arm"), ("base", "hand")} <= set(scene.filter.checked)
    assert scene.filter.skipped[("arm", "hand")] == "adjacent"
    rng = np.random.default_rng(8)
    hits = 0
    for q in rng.uniform(m.lower, m.upper, size=(60, m.n)):
        v = stream(judge, q[None], 0.008)
        c, f = brute_force(judge, q)
        assert bool(v.reasons["collision"][0]) == (c or f)
        hits += c or f
        for p in scene.pairs:
            if scene.model.shapes[p.a].is_mesh or scene.model.shapes[p.b].is_mesh:
                if not scene._coal_collide(p.a, p.b):
                    assert scene._coal_distance(p.a, p.b, exact=False) <= scene._coal_distance(p.a, p.b,
                                                                                              exact=True) + 1e-6
    assert hits > 0
