"""rosbag2 bags (mcap or sqlite3) of mocap skeletons and joint states, through `rosbags` (no ROS install needed).

Skeleton bags, as `write_skeleton_bag` writes them and `read_skeleton_bag` reads them:

- `topic` (default `/mocap/skeleton`): one geometry_msgs/msg/PoseArray per frame, joint positions [m] in
  `pose.position` in the order of the joint names, identity orientations, header stamps `start_ns + i / fps`
  (the bag timestamp is the header stamp), `header.frame_id` = `frame_id`.
- `topic + "_info"` (default `/mocap/skeleton_info`): one std_msgs/msg/String, written first, stamped like frame
  0 and offered transient local (latched), holding the JSON object
  `{"schema": "lwl2_ros.skeleton_info", "version": 1, "topic", "joints": [...], "keypoints": {keypoint: joint},
  "fps", "source", "license", "frame_id", "meta": {JSON-safe entries of Skeleton.meta}}`.
  rosbag2 has no per-bag free-form metadata that every tool keeps, so the side topic carries it.

Bags recorded from a live bridge hold only the PoseArray topic: pass `joint_names` (parameter `skeleton.joints`)
and, unless the names are the KEYPOINTS themselves, `keypoints`.

NaN policy: a frame with a NaN or infinite coordinate raises by default (naming the message index); with
`allow_nan=True` such frames are kept as they are and listed in `Skeleton.meta["nan_frames"]`
(`meta["has_nan"]` is True), for consumers that hold the last safe pose on them.

`iter_raw` yields the recorded CDR bytes, which rclpy publishers accept as they are (`publish(bytes)`).
"""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton, SkeletonError

if TYPE_CHECKING:  # rosbags is imported where it is used; these are for the annotations only
    from rosbags.interfaces import Connection
    from rosbags.rosbag2 import Writer

SKELETON_TOPIC = "/mocap/skeleton"
JOINT_COMMANDS_TOPIC = "/joint_commands"
INFO_SUFFIX = "_info"
INFO_SCHEMA = "lwl2_ros.skeleton_info"
INFO_VERSION = 1
POSE_ARRAY = "geometry_msgs/msg/PoseArray"
JOINT_STATE = "sensor_msgs/msg/JointState"
STRING = "std_msgs/msg/String"
STORAGES = ("mcap", "sqlite3")
BAG_VERSION: Literal[8, 9] = 9
"""rosbag2 metadata version written (the newest `rosbags` 0.11 writes; ROS 2 Jazzy's rosbag2 reads it)."""


class BagError(Lwl2Error):
    """A rosbag2 bag that is missing, unreadable, or does not hold what was asked for."""


class BagNotFoundError(BagError):
    """A path that is not a rosbag2 folder, .mcap or .db3 file."""


class BagCorruptError(BagError):
    """A bag whose files or messages cannot be decoded."""


class BagTopicError(BagError):
    """An unknown or ambiguous topic, or a topic of the wrong message type."""


class BagContentError(BagError):
    """A topic with no messages, messages whose sizes change, NaN positions, or bad skeleton info."""


# what rosbags and its storage back-ends raise on broken files or bytes, besides ReaderError and SerdeError
# (a corrupt length field makes the mcap reader overflow or try a huge allocation: MemoryError)
_LOW_LEVEL_ERRORS: tuple[type[BaseException], ...] = (OSError, ValueError, KeyError, IndexError, EOFError,
                                                      struct.error, AssertionError, TypeError, OverflowError,
                                                      MemoryError)


@lru_cache(maxsize=1)
def typestore():
    """The ROS 2 Jazzy message types of `rosbags` (cached)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


@lru_cache(maxsize=1)
def _read_errors() -> tuple[type[BaseException], ...]:
    """Library errors that mean a broken file or message (rosbags is imported lazily)."""
    import sqlite3

    import apsw  # the sqlite3 back-end of rosbags 0.11 raises apsw errors while iterating a damaged .db3
    from rosbags.rosbag2 import ReaderError
    from rosbags.serde import SerdeError

    return (ReaderError, SerdeError, apsw.Error, sqlite3.Error, *_LOW_LEVEL_ERRORS)


def _storage_plugin(storage: str):
    from rosbags.rosbag2 import StoragePlugin

    if storage not in STORAGES:
        raise BagError(f"unknown bag storage {storage!r}; choices: {', '.join(STORAGES)}")
    return StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3


def _latched_qos():
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, zero, zero,
               QosLiveliness.AUTOMATIC, zero, False)


def _full_msgtype(msgtype: str) -> str:
    """`pkg/Type` → `pkg/msg/Type`; other spellings unchanged."""
    parts = msgtype.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else msgtype


def _stamp(ns: int):
    t = typestore().types["builtin_interfaces/msg/Time"]
    return t(sec=int(ns) // 10**9, nanosec=int(ns) % 10**9)


def _header(ns: int, frame_id: str):
    return typestore().types["std_msgs/msg/Header"](stamp=_stamp(ns), frame_id=frame_id)


def _stamp_ns(header) -> int:
    return int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)


# ---------------------------------------------------------------------------------------------------- writing


class BagRecorder:
    """Writes a new rosbag2 bag: `add_topic`, then `write` messages or raw CDR bytes; a context manager.

    A recorder node can pass the bytes of an rclpy subscription created with `raw=True` (or of
    `rclpy.serialization.serialize_message`); `rosbags` message objects are serialized here.
    Leaving the `with` block closes the bag (also on an exception, keeping what was written).
    """

    def __init__(self, path: str | Path, storage: str = "mcap") -> None:
        self.path = Path(path)
        self.storage = storage
        self._plugin = _storage_plugin(storage)
        self._writer: Writer | None = None
        self._connections: dict[str, Connection] = {}
        self.counts: dict[str, int] = {}
        self._closed = False

    def open(self) -> BagRecorder:
        """Create the bag folder; the path must not exist yet."""
        from rosbags.rosbag2 import Writer, WriterError

        if self._writer is not None or self._closed:
            raise BagError(f"{self.path}: recorder was already opened")
        if self.path.exists():
            raise BagError(f"{self.path} exists already; choose a new path or delete it (a rosbag2 bag is a folder)")
        try:
            writer = Writer(self.path, version=BAG_VERSION, storage_plugin=self._plugin)
            writer.open()
        except (WriterError, OSError) as err:
            raise BagError(f"{self.path}: cannot create bag: {err}") from None
        self._writer = writer
        return self

    def add_topic(self, topic: str, msgtype: str, *, latched: bool = False) -> None:
        """Register `topic` with a ROS 2 message type (`pkg/msg/Type`; `pkg/Type` is accepted)."""
        writer = self._require_open()
        msgtype = _full_msgtype(msgtype)
        if topic in self._connections:
            raise BagError(f"{self.path}: topic {topic} was added already (as {self._connections[topic].msgtype})")
        if msgtype not in typestore().types:
            raise BagError(f"{self.path}: topic {topic}: {msgtype!r} is not a ROS 2 Jazzy message type known to "
                           f"rosbags (e.g. {POSE_ARRAY}, {JOINT_STATE}, {STRING})")
        qos = [_latched_qos()] if latched else []
        self._connections[topic] = writer.add_connection(topic, msgtype, typestore=typestore(),
                                                         offered_qos_profiles=qos)
        self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, msg: object) -> None:
        """Append one message (a `rosbags` message object, or its CDR bytes) received at `stamp_ns`."""
        writer = self._require_open()
        conn = self._connections.get(topic)
        if conn is None:
            raise BagError(f"{self.path}: topic {topic} was not added; added: {sorted(self._connections) or 'none'}")
        if stamp_ns < 0:
            raise BagError(f"{self.path}: topic {topic}: timestamp {stamp_ns} ns is negative")
        if isinstance(msg, bytes | bytearray | memoryview):
            data = msg
        else:
            found = getattr(msg, "__msgtype__", type(msg).__name__)
            if found != conn.msgtype:
                raise BagError(f"{self.path}: topic {topic} carries {conn.msgtype}, got a {found} message")
            data = typestore().serialize_cdr(msg, conn.msgtype)
        # rosbags annotates `data` bytes | memoryview, but both of its storages take any buffer: mcap copies it
        # with BytesIO.write, sqlite3 binds it as a BLOB; a bytearray is written as it is
        writer.write(conn, int(stamp_ns), data)  # type: ignore[arg-type]
        self.counts[topic] += 1

    def close(self) -> None:
        """Write the index and metadata.yaml. Closing twice is allowed."""
        if self._writer is not None:
            writer, self._writer = self._writer, None
            writer.close()
        self._closed = True

    def _require_open(self) -> Writer:
        if self._writer is None:
            raise BagError(f"{self.path}: recorder is {'closed' if self._closed else 'not open'}")
        return self._writer

    def __enter__(self) -> BagRecorder:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()


def _json_safe(meta: dict) -> dict:
    safe = {}
    for key, value in meta.items():
        try:
            json.dumps(value, allow_nan=False)
        except (TypeError, ValueError):
            continue
        safe[str(key)] = value
    return safe


def skeleton_info(skeleton: Skeleton, topic: str = SKELETON_TOPIC, frame_id: str = "world") -> dict:
    """The JSON object written on `topic + "_info"`."""
    return {"schema": INFO_SCHEMA, "version": INFO_VERSION, "topic": topic, "joints": list(skeleton.names),
            "keypoints": dict(skeleton.keypoints), "fps": float(skeleton.fps), "source": skeleton.source,
            "license": skeleton.license, "frame_id": frame_id, "meta": _json_safe(skeleton.meta)}


def write_skeleton_bag(skeleton: Skeleton, path: str | Path, storage: str = "mcap", topic: str = SKELETON_TOPIC,
                       frame_id: str = "world", start_ns: int = 0, *, allow_nan: bool = False) -> Path:
    """Write `skeleton` as one PoseArray per frame plus the `topic + "_info"` message; returns the bag folder.

    `start_ns` is the stamp of frame 0 (0 keeps the file reproducible; pass `time.time_ns()` for wall-clock).
    """
    pos = skeleton.positions  # (T, J, 3)
    where = skeleton.source or "skeleton"
    if start_ns < 0:
        raise BagError(f"{where}: start_ns must be >= 0, got {start_ns}")
    if len(pos) == 0:
        raise BagContentError(f"{where}: the skeleton has no frames to write")
    bad = np.flatnonzero(~np.all(np.isfinite(pos), axis=(1, 2)))
    if bad.size and not allow_nan:
        raise BagContentError(f"{where}: frame {bad[0]} has NaN/inf positions ({bad.size} of {len(pos)} frames); "
                              f"pass allow_nan=True to write them")
    types = typestore().types
    pose_array, pose = types[POSE_ARRAY], types["geometry_msgs/msg/Pose"]
    point, quat = types["geometry_msgs/msg/Point"], types["geometry_msgs/msg/Quaternion"]
    stamps = start_ns + np.round(np.arange(len(pos)) * (1e9 / skeleton.fps)).astype(np.int64)  # (T,)
    info_topic = topic + INFO_SUFFIX
    with BagRecorder(path, storage) as rec:
        rec.add_topic(info_topic, STRING, latched=True)
        rec.add_topic(topic, POSE_ARRAY)
        text = json.dumps(skeleton_info(skeleton, topic, frame_id))
        rec.write(info_topic, int(stamps[0]), types[STRING](data=text))
        for ns, frame in zip(stamps.tolist(), pos.tolist()):
            poses = [pose(position=point(x=x, y=y, z=z), orientation=quat(x=0.0, y=0.0, z=0.0, w=1.0))
                     for x, y, z in frame]
            rec.write(topic, ns, pose_array(header=_header(ns, frame_id), poses=poses))
    return Path(path)


def write_joint_state_bag(path: str | Path, names: Sequence[str], times_s: np.ndarray, positions: np.ndarray,
                          velocities: np.ndarray | None = None, topic: str = JOINT_COMMANDS_TOPIC,
                          storage: str = "mcap", start_ns: int = 0) -> Path:
    """Write one sensor_msgs/JointState per row, stamped `start_ns + times_s * 1e9`; returns the bag folder."""
    names = [str(n) for n in names]
    times_s = np.asarray(times_s, dtype=float)  # (T,)
    positions = np.asarray(positions, dtype=float)  # (T, n)
    where = f"{path} topic {topic}"
    if times_s.ndim != 1 or positions.shape != (len(times_s), len(names)):
        raise BagError(f"{where}: positions have shape {positions.shape}, expected (T, n) = "
                       f"({times_s.shape[0] if times_s.ndim == 1 else '?'}, {len(names)}) for {len(names)} names "
                       f"and times of shape {times_s.shape}")
    if velocities is not None:
        velocities = np.asarray(velocities, dtype=float)  # (T, n)
        if velocities.shape != positions.shape:
            raise BagError(f"{where}: velocities have shape {velocities.shape}, expected {positions.shape}")
    for label, arr in (("times_s", times_s), ("positions", positions), ("velocities", velocities)):
        if arr is not None and not np.all(np.isfinite(arr)):
            row = int(np.flatnonzero(~np.isfinite(arr.reshape(len(arr), -1)).all(axis=1))[0])
            raise BagContentError(f"{where}: {label} row {row} is NaN/inf")
    if np.any(np.diff(times_s) < 0):
        raise BagError(f"{where}: times_s must not decrease (row {int(np.flatnonzero(np.diff(times_s) < 0)[0]) + 1})")
    stamps = start_ns + np.round(times_s * 1e9).astype(np.int64)  # (T,)
    if stamps.size and stamps.min() < 0:
        raise BagError(f"{where}: stamps before the epoch (start_ns {start_ns} + times_s {times_s.min()} s)")
    joint_state = typestore().types[JOINT_STATE]
    empty = np.zeros(0)
    with BagRecorder(path, storage) as rec:
        rec.add_topic(topic, JOINT_STATE)
        for i, ns in enumerate(stamps.tolist()):
            vel = empty if velocities is None else velocities[i].copy()
            rec.write(topic, ns, joint_state(header=_header(ns, ""), name=names, position=positions[i].copy(),
                                             velocity=vel, effort=empty))
    return Path(path)


# ---------------------------------------------------------------------------------------------------- reading


def _resolve_path(path: str | Path) -> Path:
    p = Path(path)
    if not p.exists():
        raise BagNotFoundError(f"{p}: no such bag (expected a rosbag2 folder with metadata.yaml, or its .mcap or "
                               f".db3 file)")
    if p.is_dir():
        if (p / "metadata.yaml").exists():
            return p
        files = sorted(x for x in p.iterdir() if x.suffix in (".mcap", ".db3"))
        if len(files) == 1:  # a recording cut short leaves no metadata.yaml
            return files[0]
        raise BagNotFoundError(f"{p}: not a rosbag2 folder: no metadata.yaml and "
                               f"{len(files)} .mcap/.db3 files {[x.name for x in files]} (expected exactly one)")
    if p.suffix not in (".mcap", ".db3"):
        raise BagNotFoundError(f"{p}: not a rosbag2 file (expected a folder with metadata.yaml, .mcap or .db3)")
    return p


@contextmanager
def open_bag(path: str | Path):
    """An open `rosbags.rosbag2.Reader` on a bag folder or storage file; library errors become BagCorruptError."""
    from rosbags.rosbag2 import Reader

    p = _resolve_path(path)
    try:
        reader = Reader(p)
        reader.open()
    except _read_errors() as err:
        raise BagCorruptError(f"{p}: cannot read bag: {err}") from None
    try:
        yield reader
    finally:
        try:
            reader.close()
        except _read_errors():
            pass


def _topics(reader) -> dict[str, str]:
    """topic → message type ('mixed: a, b' where connections disagree)."""
    out = {}
    for topic, info in reader.topics.items():
        out[topic] = info.msgtype or "mixed: " + ", ".join(sorted({c.msgtype for c in info.connections}))
    return out


def _describe(topics: dict[str, str]) -> str:
    return ", ".join(f"{t} ({ty})" for t, ty in sorted(topics.items())) or "none"


def _pick_topic(reader, where: Path, msgtype: str, topic: str | None) -> str:
    topics = _topics(reader)
    if topic is not None:
        if topic not in topics:
            raise BagTopicError(f"{where}: no topic {topic}; topics: {_describe(topics)}")
        if topics[topic] != msgtype:
            raise BagTopicError(f"{where}: topic {topic} carries {topics[topic]}, expected {msgtype}")
        return topic
    found = sorted(t for t, ty in topics.items() if ty == msgtype)
    if len(found) == 1:
        return found[0]
    if not found:
        raise BagTopicError(f"{where}: no {msgtype} topic; topics: {_describe(topics)}")
    raise BagTopicError(f"{where}: {len(found)} {msgtype} topics, pass topic= one of: {', '.join(found)}")


def _messages(reader, topic: str, where: str) -> Iterator[tuple[int, int, str, bytes]]:
    """(index, timestamp_ns, msgtype, raw) of `topic`; decoding errors name the message index."""
    conns = [c for c in reader.connections if c.topic == topic]
    it = reader.messages(connections=conns)
    index = 0
    while True:
        try:
            conn, ns, raw = next(it)
        except StopIteration:
            return
        except _read_errors() as err:
            raise BagCorruptError(f"{where}: cannot read message {index}: {err}") from None
        yield index, ns, conn.msgtype, raw
        index += 1


def _deserialize(raw: bytes, msgtype: str, where: str, index: int):
    try:
        return typestore().deserialize_cdr(raw, msgtype)
    except _read_errors() as err:
        raise BagCorruptError(f"{where}: message {index} is not a valid {msgtype}: {err}") from None


def _non_empty(reader, topic: str, where: str) -> None:
    if reader.topics[topic].msgcount == 0:
        raise BagContentError(f"{where}: the topic has no messages")


def _read_info(reader, where: Path, topic: str) -> dict | None:
    """The skeleton info JSON of `topic`, or None when the bag has no info topic."""
    info_topic = topic + INFO_SUFFIX
    topics = _topics(reader)
    if info_topic not in topics:
        return None
    at = f"{where} topic {info_topic}"
    if topics[info_topic] != STRING:
        raise BagContentError(f"{at}: carries {topics[info_topic]}, expected {STRING}")
    first = next(_messages(reader, info_topic, at), None)
    if first is None:
        return None
    try:
        info = json.loads(_deserialize(first[3], STRING, at, 0).data)
    except json.JSONDecodeError as err:
        raise BagContentError(f"{at}: message 0 is not JSON: {err}") from None
    if not isinstance(info, dict) or info.get("schema") != INFO_SCHEMA:
        raise BagContentError(f"{at}: message 0 is not a {INFO_SCHEMA} object")
    joints, fps = info.get("joints"), info.get("fps")
    if not (isinstance(joints, list) and all(isinstance(j, str) for j in joints)):
        raise BagContentError(f"{at}: 'joints' must be a list of names, got {joints!r}")
    if not isinstance(fps, int | float) or not fps > 0:
        raise BagContentError(f"{at}: 'fps' must be a number > 0, got {fps!r}")
    if not isinstance(info.get("keypoints", {}), dict):
        raise BagContentError(f"{at}: 'keypoints' must be an object, got {info.get('keypoints')!r}")
    return info


def _frame_rate(header_ns: np.ndarray, bag_ns: np.ndarray) -> tuple[float | None, np.ndarray]:
    """(fps from the median stamp spacing or None, stamps used): header stamps if increasing, else bag time."""
    stamps = header_ns if np.all(np.diff(header_ns) > 0) else bag_ns
    steps = np.diff(stamps)
    steps = steps[steps > 0]
    return (1e9 / float(np.median(steps)) if steps.size else None), stamps


def read_skeleton_bag(path: str | Path, topic: str | None = None, joint_names: Sequence[str] | None = None,
                      keypoints: dict[str, str] | None = None, *, allow_nan: bool = False,
                      fps: float | None = None) -> Skeleton:
    """Read a PoseArray skeleton topic (the only one when `topic` is None) back into a Skeleton.

    Joint names, keypoints, source and license come from the `topic + "_info"` message when there is one;
    `joint_names`/`keypoints` override it (and are required without it). `fps` is the median spacing of the
    header stamps (bag timestamps when those do not increase); the info's fps when it agrees to 1e-6; `fps`
    overrides both. NaN frames raise unless `allow_nan` (then `meta["nan_frames"]` lists them).
    """
    with open_bag(path) as reader:
        p = reader.path
        topic = _pick_topic(reader, p, POSE_ARRAY, topic)
        where = f"{p} topic {topic}"
        _non_empty(reader, topic, where)
        info = _read_info(reader, p, topic)
        frames: list[list[tuple[float, float, float]]] = []
        header_ns, bag_ns, frame_id = [], [], ""
        for index, ns, _, raw in _messages(reader, topic, where):
            msg = _deserialize(raw, POSE_ARRAY, where, index)
            if frames and len(msg.poses) != len(frames[0]):
                raise BagContentError(f"{where}: message {index} has {len(msg.poses)} poses but message 0 has "
                                      f"{len(frames[0])}; the joint count must not change")
            frames.append([(q.position.x, q.position.y, q.position.z) for q in msg.poses])
            header_ns.append(_stamp_ns(msg.header))
            bag_ns.append(ns)
            frame_id = frame_id or msg.header.frame_id
    if not frames:
        raise BagContentError(f"{where}: the topic has no messages")
    n_poses = len(frames[0])
    pos = np.asarray(frames, dtype=float).reshape(len(frames), n_poses, 3)  # (T, J, 3)

    if joint_names is not None:
        names, origin = tuple(joint_names), "joint_names"
    elif info is not None:
        names, origin = tuple(info["joints"]), f"{topic + INFO_SUFFIX}"
    else:
        raise BagContentError(f"{where}: the bag has no {topic + INFO_SUFFIX} message naming the joints; pass "
                              f"joint_names (the order of parameter skeleton.joints, {n_poses} names)")
    if len(names) != n_poses:
        raise BagContentError(f"{where}: message 0 has {n_poses} poses but {len(names)} joint names come from "
                              f"{origin}: {list(names)}")
    if keypoints is None:
        if info is not None and tuple(info["joints"]) == names and info.get("keypoints"):
            keypoints = dict(info["keypoints"])
        else:
            keypoints = {k: k for k in KEYPOINTS if k in names}

    bad = np.flatnonzero(~np.all(np.isfinite(pos), axis=(1, 2)))
    if bad.size and not allow_nan:
        joint = names[int(np.flatnonzero(~np.all(np.isfinite(pos[bad[0]]), axis=1))[0])]
        raise BagContentError(f"{where}: message {bad[0]} has NaN/inf positions (joint {joint}; {bad.size} of "
                              f"{len(pos)} messages); pass allow_nan=True to keep them as NaN frames")

    measured, stamps = _frame_rate(np.asarray(header_ns, dtype=np.int64), np.asarray(bag_ns, dtype=np.int64))
    info_fps = float(info["fps"]) if info is not None else None
    if fps is None:
        if info_fps is not None and (measured is None or abs(measured / info_fps - 1.0) < 1e-6):
            fps = info_fps
        elif measured is not None:
            fps = measured
        else:
            raise BagContentError(f"{where}: one message and no {topic + INFO_SUFFIX}: the frame rate is unknown; "
                                  f"pass fps")

    meta = dict(info.get("meta", {})) if info is not None else {}
    meta.update({"bag": str(p), "topic": topic, "frame_id": frame_id, "stamps_ns": stamps, "info": info is not None})
    if info_fps is not None and fps != info_fps:
        meta["info_fps"] = info_fps
    if bad.size:
        meta.update({"has_nan": True, "nan_frames": bad.tolist()})
    source = (info.get("source") if info is not None else None) or f"{p}:{topic}"
    license_ = str(info.get("license", "unknown")) if info is not None else "unknown"
    try:
        return Skeleton(names, pos, float(fps), keypoints, source=source, license=license_, meta=meta)
    except SkeletonError as err:
        raise BagContentError(f"{where}: {err}") from None


def iter_raw(path: str | Path, topics: Sequence[str] | None = None) -> Iterator[tuple[str, int, str, bytes]]:
    """(topic, timestamp_ns, msgtype, raw CDR bytes) of every message (of `topics`), in time order.

    A generator: errors (unknown topic, corrupt file) are raised on the first iteration.
    """
    with open_bag(path) as reader:
        known = _topics(reader)
        if topics is not None:
            unknown = [t for t in topics if t not in known]
            if unknown:
                raise BagTopicError(f"{reader.path}: no topic {', '.join(unknown)}; topics: {_describe(known)}")
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        if not conns:
            return
        it = reader.messages(connections=conns)
        index = 0
        while True:
            try:
                conn, ns, raw = next(it)
            except StopIteration:
                return
            except _read_errors() as err:
                raise BagCorruptError(f"{reader.path}: cannot read message {index}: {err}") from None
            yield conn.topic, int(ns), conn.msgtype, bytes(raw)
            index += 1


def read_joint_state_bag(path: str | Path, topic: str | None = JOINT_COMMANDS_TOPIC
                         ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray | None]:
    """(names, times_s (T,), positions (T, n), velocities (T, n) or None) of a JointState topic.

    `topic=None` picks the only JointState topic. Times are the header stamps [s] (bag timestamps when every
    header stamp is zero). Velocities are None when no message carries them.
    """
    with open_bag(path) as reader:
        p = reader.path
        topic = _pick_topic(reader, p, JOINT_STATE, topic)
        where = f"{p} topic {topic}"
        _non_empty(reader, topic, where)
        names: tuple[str, ...] | None = None
        header_ns: list[int] = []
        bag_ns: list[int] = []
        pos: list[np.ndarray] = []
        vel: list[np.ndarray] = []
        for index, ns, _, raw in _messages(reader, topic, where):
            msg = _deserialize(raw, JOINT_STATE, where, index)
            if names is None:
                names = tuple(msg.name)
            elif tuple(msg.name) != names:
                raise BagContentError(f"{where}: message {index} names joints {list(msg.name)}, message 0 names "
                                      f"{list(names)}")
            if len(msg.position) != len(names):
                raise BagContentError(f"{where}: message {index} has {len(msg.position)} positions for "
                                      f"{len(names)} names")
            if len(msg.velocity) not in (0, len(names)):
                raise BagContentError(f"{where}: message {index} has {len(msg.velocity)} velocities for "
                                      f"{len(names)} names")
            if vel and (len(vel[0]) == 0) != (len(msg.velocity) == 0):
                raise BagContentError(f"{where}: message {index} {'has' if len(msg.velocity) else 'lacks'} "
                                      f"velocities, message 0 {'lacks' if len(msg.velocity) else 'has'} them")
            header_ns.append(_stamp_ns(msg.header))
            bag_ns.append(ns)
            pos.append(np.asarray(msg.position, dtype=float))
            vel.append(np.asarray(msg.velocity, dtype=float))
    if names is None:
        raise BagContentError(f"{where}: the topic has no messages")
    stamps = np.asarray(bag_ns if not any(header_ns) else header_ns, dtype=np.int64)  # (T,)
    positions = np.stack(pos).reshape(len(pos), len(names))  # (T, n)
    velocities = np.stack(vel).reshape(len(vel), len(names)) if len(vel[0]) else None  # (T, n)
    return names, stamps / 1e9, positions, velocities


# ---------------------------------------------------------------------------------------------------- summary


@dataclass(frozen=True)
class TopicSummary:
    topic: str
    msgtype: str
    count: int
    latched: bool = False


@dataclass(frozen=True)
class BagSummary:
    """What `lwl2 bag info` prints."""

    path: str
    storage: str
    files: tuple[str, ...]
    size_bytes: int
    messages: int
    start_ns: int
    end_ns: int
    topics: tuple[TopicSummary, ...] = ()
    skeletons: dict = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        """Time from the first to the last message [s]."""
        return (self.end_ns - self.start_ns) / 1e9 if self.messages else 0.0

    def to_dict(self) -> dict:
        return {"path": self.path, "storage": self.storage, "files": list(self.files), "size_bytes": self.size_bytes,
                "messages": self.messages, "start_ns": self.start_ns, "end_ns": self.end_ns,
                "duration_s": self.duration_s,
                "topics": [{"topic": t.topic, "type": t.msgtype, "count": t.count, "latched": t.latched}
                           for t in self.topics],
                "skeletons": self.skeletons}


def _size(p: Path) -> int:
    return sum(f.stat().st_size for f in p.rglob("*") if f.is_file()) if p.is_dir() else p.stat().st_size


def bag_info(path: str | Path) -> BagSummary:
    """Topics, types, message counts, time span and size of a bag, plus its skeleton info messages."""
    from rosbags.interfaces import QosDurability

    with open_bag(path) as reader:
        p = reader.path
        files = (tuple(sorted(f.name for f in p.iterdir() if f.suffix in (".mcap", ".db3"))) if p.is_dir()
                 else (p.name,))
        storage = ", ".join(sorted({"mcap" if f.endswith(".mcap") else "sqlite3" for f in files})) or "unknown"
        types = _topics(reader)
        topics = []
        for topic, tinfo in sorted(reader.topics.items()):
            latched = any(q.durability == QosDurability.TRANSIENT_LOCAL for c in tinfo.connections
                          for q in getattr(c.ext, "offered_qos_profiles", []) or [])
            topics.append(TopicSummary(topic, types[topic], int(tinfo.msgcount), latched))
        skeletons = {}
        for t in topics:
            if t.msgtype == POSE_ARRAY and t.topic + INFO_SUFFIX in types:
                info = _read_info(reader, p, t.topic)
                if info is not None:
                    skeletons[t.topic] = {"joints": len(info["joints"]), "fps": info["fps"],
                                          "source": info.get("source", ""), "license": info.get("license", "")}
        messages = int(reader.message_count)
        start, end = (int(reader.start_time), int(reader.end_time) - 1) if messages else (0, 0)
    return BagSummary(str(p), storage, files, _size(p), messages, start, end, tuple(topics), skeletons)
