"""rosbag2 skeleton and joint-state bags, written and read back in tmp_path with the real `rosbags` library."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton
from lwl2_ros.io.bags import (
    INFO_SUFFIX,
    JOINT_STATE,
    POSE_ARRAY,
    STRING,
    BagContentError,
    BagCorruptError,
    BagError,
    BagNotFoundError,
    BagRecorder,
    BagTopicError,
    bag_info,
    iter_raw,
    read_joint_state_bag,
    read_skeleton_bag,
    typestore,
    write_joint_state_bag,
    write_skeleton_bag,
)

NAMES = ("Hips", "RightArm", "RightForeArm", "RightHand", "LeftArm", "LeftForeArm", "LeftHand")
KEYMAP = dict(zip(KEYPOINTS, NAMES))
STORAGES = ("mcap", "sqlite3")


def make_skeleton(frames: int = 50, fps: float = 30.0, seed: int = 0) -> Skeleton:
    pos = np.random.default_rng(seed).normal(scale=0.5, size=(frames, len(NAMES), 3))  # (T, J, 3)
    return Skeleton(NAMES, pos, fps, KEYMAP, source="synthetic.bvh", license="CC0-1.0", meta={"subject": 7})


def pose_array(positions: np.ndarray, ns: int):
    """A rosbags PoseArray of (J, 3) positions stamped `ns`."""
    t = typestore().types
    poses = [t["geometry_msgs/msg/Pose"](position=t["geometry_msgs/msg/Point"](x=x, y=y, z=z),
                                         orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
             for x, y, z in np.asarray(positions, dtype=float).tolist()]
    header = t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                                      frame_id="world")
    return t[POSE_ARRAY](header=header, poses=poses)


def pose_array_only_bag(path, frames: np.ndarray, fps: float, storage: str = "mcap", topic="/mocap/skeleton"):
    """A bag as a live bridge records it: PoseArrays, no info topic."""
    with BagRecorder(path, storage) as rec:
        rec.add_topic(topic, POSE_ARRAY)
        for i, frame in enumerate(frames):
            ns = 5 * 10**9 + round(i * 1e9 / fps)
            rec.write(topic, ns, pose_array(frame, ns))
    return path


def storage_file(bag):
    return next(f for f in bag.iterdir() if f.suffix in (".mcap", ".db3"))


# ------------------------------------------------------------------------------------------------ round trips


@pytest.mark.parametrize("storage", STORAGES)
def test_skeleton_round_trip(tmp_path, storage):
    sk = make_skeleton()
    bag = write_skeleton_bag(sk, tmp_path / "walk", storage=storage, start_ns=123_000_000_000)
    assert (bag / "metadata.yaml").is_file()
    assert storage_file(bag).suffix == (".mcap" if storage == "mcap" else ".db3")
    back = read_skeleton_bag(bag)
    assert back.names == sk.names
    assert back.positions.shape == (50, 7, 3)
    np.testing.assert_allclose(back.positions, sk.positions, rtol=0, atol=1e-12)
    assert back.fps == sk.fps
    assert back.keypoints == sk.keypoints
    assert back.license == "CC0-1.0"
    assert back.source == "synthetic.bvh"
    assert back.meta["subject"] == 7
    assert back.meta["topic"] == "/mocap/skeleton"
    assert back.meta["frame_id"] == "world"
    assert back.meta["stamps_ns"][0] == 123_000_000_000
    assert back.meta["stamps_ns"][-1] == 123_000_000_000 + round(49 * 1e9 / 30)
    assert "has_nan" not in back.meta


@pytest.mark.parametrize("storage", STORAGES)
def test_read_storage_file_and_folder_without_metadata(tmp_path, storage):
    sk = make_skeleton(frames=10)
    bag = write_skeleton_bag(sk, tmp_path / "b", storage=storage)
    from_file = read_skeleton_bag(storage_file(bag))
    np.testing.assert_allclose(from_file.positions, sk.positions, rtol=0, atol=1e-12)
    assert from_file.names == NAMES
    (bag / "metadata.yaml").unlink()  # a recording cut short has no metadata.yaml
    assert read_skeleton_bag(bag).n_frames == 10


def test_info_topic_is_latched_json(tmp_path):
    bag = write_skeleton_bag(make_skeleton(frames=3), tmp_path / "b", topic="/actor/skeleton", frame_id="mocap")
    msgs = [m for m in iter_raw(bag, ["/actor/skeleton" + INFO_SUFFIX])]
    assert len(msgs) == 1 and msgs[0][2] == STRING
    info = json.loads(typestore().deserialize_cdr(msgs[0][3], STRING).data)
    assert info["schema"] == "lwl2_ros.skeleton_info"
    assert info["joints"] == list(NAMES) and info["fps"] == 30.0 and info["frame_id"] == "mocap"
    summary = bag_info(bag)
    latched = {t.topic: t.latched for t in summary.topics}
    assert latched == {"/actor/skeleton": False, "/actor/skeleton_info": True}
    assert summary.skeletons["/actor/skeleton"]["joints"] == 7


@pytest.mark.parametrize("storage", STORAGES)
def test_pose_array_only_bag_with_joint_names(tmp_path, storage):
    frames = make_skeleton(frames=40).positions
    bag = pose_array_only_bag(tmp_path / "live", frames, fps=50.0, storage=storage)
    with pytest.raises(BagContentError, match=r"live.*/mocap/skeleton.*no /mocap/skeleton_info.*joint_names"):
        read_skeleton_bag(bag)
    sk = read_skeleton_bag(bag, joint_names=NAMES, keypoints=KEYMAP)
    assert sk.fps == pytest.approx(50.0, rel=1e-9)
    np.testing.assert_allclose(sk.positions, frames, rtol=0, atol=1e-12)
    assert sk.license == "unknown" and "/mocap/skeleton" in sk.source
    # joints named like the keypoints need no keypoint map
    kp_sk = read_skeleton_bag(bag, joint_names=KEYPOINTS)
    assert kp_sk.keypoints == {k: k for k in KEYPOINTS}


def test_fps_from_median_stamp_spacing(tmp_path):
    frames = make_skeleton(frames=30).positions
    bag = pose_array_only_bag(tmp_path / "b", frames, fps=120.0)
    sk = read_skeleton_bag(bag, joint_names=KEYPOINTS)
    assert sk.fps == pytest.approx(120.0, rel=1e-6)
    assert read_skeleton_bag(bag, joint_names=KEYPOINTS, fps=100.0).fps == 100.0


def test_iter_raw_bytes_deserialize_to_the_same_messages(tmp_path):
    sk = make_skeleton(frames=20)
    bag = write_skeleton_bag(sk, tmp_path / "b", start_ns=10**9)
    msgs = list(iter_raw(bag))
    assert len(msgs) == 21
    assert [m[1] for m in msgs] == sorted(m[1] for m in msgs)
    assert all(isinstance(raw, bytes) for *_, raw in msgs)
    frames = [m for m in msgs if m[0] == "/mocap/skeleton"]
    assert {m[2] for m in frames} == {POSE_ARRAY}
    for i, (_, ns, msgtype, raw) in enumerate(frames):
        msg = typestore().deserialize_cdr(raw, msgtype)
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == ns
        got = np.array([(p.position.x, p.position.y, p.position.z) for p in msg.poses])
        np.testing.assert_array_equal(got, sk.positions[i])
        assert all(p.orientation.w == 1.0 for p in msg.poses)
        # the same bytes re-serialize identically: a replay can publish them as they are
        assert bytes(typestore().serialize_cdr(msg, msgtype)) == raw
    assert [m[0] for m in iter_raw(bag, ["/mocap/skeleton_info"])] == ["/mocap/skeleton_info"]
    with pytest.raises(BagTopicError, match=r"no topic /nope; topics: /mocap/skeleton \(geometry_msgs"):
        list(iter_raw(bag, ["/nope"]))


@pytest.mark.parametrize("storage", STORAGES)
def test_joint_state_round_trip(tmp_path, storage):
    rng = np.random.default_rng(1)
    names = [f"j{i}" for i in range(13)]
    times = np.arange(25) * 0.008  # (T,)
    q = rng.uniform(-1, 1, size=(25, 13))  # (T, n)
    qd = rng.uniform(-1, 1, size=(25, 13))
    bag = write_joint_state_bag(tmp_path / "cmd", names, times, q, qd, storage=storage)
    got_names, got_t, got_q, got_qd = read_joint_state_bag(bag)
    assert got_names == tuple(names)
    np.testing.assert_allclose(got_t, times, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(got_q, q)
    np.testing.assert_array_equal(got_qd, qd)
    bag2 = write_joint_state_bag(tmp_path / "states", names, times, q, topic="/joint_states", storage=storage)
    names2, _, q2, qd2 = read_joint_state_bag(bag2, topic=None)
    assert names2 == tuple(names) and qd2 is None
    np.testing.assert_array_equal(q2, q)


def test_recorder_raw_bytes_and_errors(tmp_path):
    path = tmp_path / "rec"
    msg = pose_array(np.zeros((3, 3)), 7)
    with BagRecorder(path, "sqlite3") as rec:
        rec.add_topic("/a", "geometry_msgs/PoseArray")  # short spelling accepted
        rec.write("/a", 7, bytes(typestore().serialize_cdr(msg, POSE_ARRAY)))
        rec.write("/a", 8, msg)
        with pytest.raises(BagError, match=r"topic /b was not added; added: \['/a'\]"):
            rec.write("/b", 9, msg)
        with pytest.raises(BagError, match=r"/a carries geometry_msgs/msg/PoseArray, got a std_msgs/msg/String"):
            rec.write("/a", 9, typestore().types[STRING](data="x"))
        with pytest.raises(BagError, match=r"/a was added already"):
            rec.add_topic("/a", POSE_ARRAY)
        with pytest.raises(BagError, match=r"'geometry_msgs/msg/Nope' is not a ROS 2 Jazzy message type"):
            rec.add_topic("/c", "geometry_msgs/Nope")
        assert rec.counts == {"/a": 2}
    with pytest.raises(BagError, match="recorder is closed"):
        rec.write("/a", 10, msg)
    assert [m[1] for m in iter_raw(path)] == [7, 8]
    with pytest.raises(BagError, match=r"rec exists already"):
        BagRecorder(path).open()
    with pytest.raises(BagError, match=r"unknown bag storage 'rosbag1'; choices: mcap, sqlite3"):
        BagRecorder(tmp_path / "x", "rosbag1")


# ------------------------------------------------------------------------------------------------ errors


def test_missing_path(tmp_path):
    with pytest.raises(BagNotFoundError, match=r"nowhere: no such bag"):
        read_skeleton_bag(tmp_path / "nowhere")
    (tmp_path / "empty_dir").mkdir()
    with pytest.raises(BagNotFoundError, match=r"empty_dir: not a rosbag2 folder"):
        read_skeleton_bag(tmp_path / "empty_dir")
    (tmp_path / "clip.bvh").write_text("HIERARCHY\n")
    with pytest.raises(BagNotFoundError, match=r"clip.bvh: not a rosbag2 file"):
        bag_info(tmp_path / "clip.bvh")


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("damage", ["truncate", "overwrite"])
def test_corrupt_bag(tmp_path, storage, damage):
    bag = write_skeleton_bag(make_skeleton(), tmp_path / "bad", storage=storage)
    f = storage_file(bag)
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2] if damage == "truncate" else b"\x00garbage" * (len(data) // 8))
    for target in (bag, f):
        with pytest.raises(BagCorruptError, match=r"bad.*cannot read bag"):
            read_skeleton_bag(target)
    assert issubclass(BagCorruptError, Lwl2Error)


def test_corrupt_message_bytes(tmp_path):
    path = tmp_path / "b"
    with BagRecorder(path) as rec:
        rec.add_topic("/mocap/skeleton", POSE_ARRAY)
        rec.write("/mocap/skeleton", 1, b"\x00\x01\x00\x00\xff")
    with pytest.raises(BagCorruptError, match=r"topic /mocap/skeleton: message 0 is not a valid geometry_msgs"):
        read_skeleton_bag(path, joint_names=KEYPOINTS)


@pytest.mark.parametrize("storage", STORAGES)
def test_topic_without_messages(tmp_path, storage):
    path = tmp_path / "empty"
    with BagRecorder(path, storage) as rec:
        rec.add_topic("/mocap/skeleton", POSE_ARRAY)
    with pytest.raises(BagContentError, match=r"empty topic /mocap/skeleton: the topic has no messages"):
        read_skeleton_bag(path, joint_names=KEYPOINTS)
    assert bag_info(path).messages == 0
    assert list(iter_raw(path)) == []


def test_wrong_message_type(tmp_path):
    bag = write_joint_state_bag(tmp_path / "js", ["a", "b"], np.arange(3) * 0.1, np.zeros((3, 2)))
    with pytest.raises(BagTopicError, match=r"js: topic /joint_commands carries sensor_msgs/msg/JointState, "
                                            r"expected geometry_msgs/msg/PoseArray"):
        read_skeleton_bag(bag, topic="/joint_commands")
    with pytest.raises(BagTopicError, match=r"js: no geometry_msgs/msg/PoseArray topic; topics: /joint_commands "
                                            r"\(sensor_msgs/msg/JointState\)"):
        read_skeleton_bag(bag)
    sk_bag = write_skeleton_bag(make_skeleton(frames=3), tmp_path / "sk")
    with pytest.raises(BagTopicError, match=r"no sensor_msgs/msg/JointState topic"):
        read_joint_state_bag(sk_bag, topic=None)


def test_unknown_and_ambiguous_topic(tmp_path):
    frames = make_skeleton(frames=5).positions
    path = tmp_path / "two"
    with BagRecorder(path) as rec:
        for topic in ("/left/skeleton", "/right/skeleton"):
            rec.add_topic(topic, POSE_ARRAY)
            for i, frame in enumerate(frames):
                rec.write(topic, i * 10**7, pose_array(frame, i * 10**7))
    with pytest.raises(BagTopicError, match=r"two: 2 geometry_msgs/msg/PoseArray topics, pass topic= one of: "
                                            r"/left/skeleton, /right/skeleton"):
        read_skeleton_bag(path, joint_names=NAMES, keypoints=KEYMAP)
    with pytest.raises(BagTopicError, match=r"two: no topic /mocap/skeleton; topics: /left/skeleton"):
        read_skeleton_bag(path, topic="/mocap/skeleton", joint_names=NAMES, keypoints=KEYMAP)
    sk = read_skeleton_bag(path, topic="/right/skeleton", joint_names=NAMES, keypoints=KEYMAP)
    assert sk.n_frames == 5 and sk.fps == pytest.approx(100.0)


def test_pose_count_changes_or_mismatches_names(tmp_path):
    frames = make_skeleton(frames=6).positions
    path = tmp_path / "shrink"
    with BagRecorder(path) as rec:
        rec.add_topic("/mocap/skeleton", POSE_ARRAY)
        for i, frame in enumerate(frames):
            rec.write("/mocap/skeleton", i * 10**7, pose_array(frame if i != 3 else frame[:6], i * 10**7))
    with pytest.raises(BagContentError, match=r"shrink topic /mocap/skeleton: message 3 has 6 poses but message 0 "
                                              r"has 7"):
        read_skeleton_bag(path, joint_names=NAMES, keypoints=KEYMAP)
    bag = write_skeleton_bag(make_skeleton(frames=4), tmp_path / "sk")
    with pytest.raises(BagContentError, match=r"sk topic /mocap/skeleton: message 0 has 7 poses but 6 joint names "
                                              r"come from joint_names"):
        read_skeleton_bag(bag, joint_names=NAMES[:6])


def test_nan_frames(tmp_path):
    sk = make_skeleton(frames=12)
    sk.positions[5, 2, 1] = np.nan
    with pytest.raises(BagContentError, match=r"frame 5 has NaN/inf positions.*allow_nan=True"):
        write_skeleton_bag(sk, tmp_path / "refused")
    assert not (tmp_path / "refused").exists()
    bag = write_skeleton_bag(sk, tmp_path / "nan", allow_nan=True)
    with pytest.raises(BagContentError, match=r"nan topic /mocap/skeleton: message 5 has NaN/inf positions \(joint "
                                              r"RightForeArm; 1 of 12 messages\)"):
        read_skeleton_bag(bag)
    kept = read_skeleton_bag(bag, allow_nan=True)
    assert kept.meta["has_nan"] is True and kept.meta["nan_frames"] == [5]
    assert np.isnan(kept.positions[5, 2, 1]) and np.isfinite(np.delete(kept.positions, 5, axis=0)).all()
    assert kept.nan_frames().tolist() == [5]


def test_joint_state_errors(tmp_path):
    with pytest.raises(BagError, match=r"positions have shape \(3, 2\), expected \(T, n\) = \(3, 3\)"):
        write_joint_state_bag(tmp_path / "a", ["x", "y", "z"], np.arange(3) * 0.1, np.zeros((3, 2)))
    with pytest.raises(BagContentError, match=r"positions row 1 is NaN/inf"):
        write_joint_state_bag(tmp_path / "b", ["x"], np.arange(3) * 0.1, np.array([[0.0], [np.nan], [0.0]]))
    t = typestore().types
    js = t[JOINT_STATE]
    path = tmp_path / "renamed"
    with BagRecorder(path) as rec:
        rec.add_topic("/joint_states", JOINT_STATE)
        for i, names in enumerate((["a", "b"], ["a", "b"], ["b", "a"])):
            header = t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=i, nanosec=0), frame_id="")
            rec.write("/joint_states", i, js(header=header, name=names, position=np.zeros(2), velocity=np.zeros(0),
                                             effort=np.zeros(0)))
    with pytest.raises(BagContentError, match=r"renamed topic /joint_states: message 2 names joints \['b', 'a'\]"):
        read_joint_state_bag(path, "/joint_states")


def test_damage_inside_an_mcap_chunk(tmp_path):
    bag = write_skeleton_bag(make_skeleton(frames=200), tmp_path / "mid")
    f = storage_file(bag)
    data = bytearray(f.read_bytes())
    at = int(len(data) * 0.3)
    data[at:at + 4096] = np.random.default_rng(1).integers(0, 256, 4096, dtype=np.uint8).tobytes()
    f.write_bytes(bytes(data))
    with pytest.raises(BagCorruptError, match=r"mid.*cannot read"):
        read_skeleton_bag(bag)


@pytest.mark.parametrize("storage", STORAGES)
def test_random_damage_raises_only_bag_errors(tmp_path, storage):
    """Seeded property test: byte flips anywhere give a BagError or a readable bag, never a library error."""
    rng = np.random.default_rng(7)
    bag = write_skeleton_bag(make_skeleton(frames=60), tmp_path / "base", storage=storage)
    f = storage_file(bag)
    data = f.read_bytes()
    outcomes = {"read": 0, "error": 0}
    for _ in range(40):
        damaged = bytearray(data)
        for i in rng.integers(0, len(data), size=rng.integers(1, 16)):
            damaged[i] = int(rng.integers(0, 256))
        f.write_bytes(bytes(damaged))
        for action in (lambda: read_skeleton_bag(bag), lambda: list(iter_raw(bag)), lambda: bag_info(bag)):
            try:
                action()
                outcomes["read"] += 1
            except BagError:
                outcomes["error"] += 1
    assert outcomes["error"] > 0 and sum(outcomes.values()) == 120
