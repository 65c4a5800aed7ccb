"""The JSON-over-UDP skeleton format of `udp_bridge`: one frame per datagram, decoded, checked and arranged here.

Format, version 1. Each UDP datagram holds one UTF-8 JSON object (no framing, no trailing data):

    {"v": 1, "frame": 123, "time": 1734512345.123456, "frame_id": "world",
     "joints": {"hips": [0.0, 0.0, 0.95], "r_shoulder": [0.02, -0.18, 1.42], ...},
     "keypoints": {"hips": "pelvis", ...}}

- `v` (required): the format version, the integer 1.
- `joints` (required): joint name → `[x, y, z]`, three finite numbers: positions in metres in a right-handed
  world frame with z up (x forward, y left where the sender knows a facing direction). At most `MAX_JOINTS`
  joints, names of 1 to `MAX_NAME_CHARS` characters. A joint the sender does not see is not guessed: NaN,
  Infinity or null refuse the frame.
- `frame` (optional): the sender's frame counter, an integer >= 0. Only counted (gaps, out of order): frames are
  used in the order they arrive, whatever their number.
- `time` (optional): the capture time, UNIX epoch seconds (a number, e.g. `time.time()` at capture); it becomes
  the header stamp (the receive time when absent).
- `frame_id` (optional): the frame of the positions (a string of at most `MAX_FRAME_ID_CHARS`); the bridge's
  `frame_id` parameter when absent.
- `keypoints` (optional): keypoint name → joint name, for a sender that keeps its own joint names. Its keys are
  `KEYPOINTS` (`hips, r_shoulder, r_elbow, r_hand, l_shoulder, l_elbow, l_hand`) and the hip joints `r_hip`,
  `l_hip`; a key left out maps to the joint of the same name.
- Other top-level fields are ignored (a newer sender may add some).

Joint names. Without a `keypoints` map, the names are the project's: the seven `KEYPOINTS`, required, plus
optionally `r_hip` and `l_hip` (both: they give the facing direction); any other name is refused as a typo. A
packet with a `keypoints` map may name its joints freely: the map says which joints are the keypoints (and hips),
other joints are carried along. Send the map in every packet (a few hundred bytes), so the loss of one datagram
loses nothing.

Joint order (`JointLayout`). Fixed once: by the bridge's `joints` parameter (and `keypoints`), else by the first
valid packet: the keypoint joints in `KEYPOINTS` order, then the hip joints (right, left), then any other joints
sorted by name (so the order does not depend on how the sender's JSON library orders keys). Every later packet must
carry exactly that set of joints (in any order) and, when it carries a map, the same map; a packet that differs is
refused (`changed_joints`: restart the bridge to take a new skeleton).

Refusals (`PacketError.kind`, the bridge counts them by kind): `not_json` (not UTF-8, not JSON, not an object),
`version` (`v` missing or not 1), `wrong_type` (a field of the wrong type or out of range), `nan` (a non-finite or
null coordinate), `missing_joint` (a keypoint, or a joint of the `joints` parameter, absent), `unknown_joint` (a
name the layout does not know), `changed_joints` (another joint set or map than the one the first packet fixed).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lwl2_ros.core.errors import ConfigError, Lwl2Error
from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton

from .bags import INFO_SCHEMA, INFO_VERSION

FORMAT_VERSION = 1
HIP_JOINTS = ("r_hip", "l_hip")
STANDARD_JOINTS = (*KEYPOINTS, *HIP_JOINTS)
"""The project's joint names: a packet without a `keypoints` map uses only these."""
MAX_JOINTS = 256
MAX_NAME_CHARS = 64
MAX_FRAME_ID_CHARS = 256
MAX_TIME_S = 9.2e9  # the largest stamp an int64 of nanoseconds holds (year 2261)
PACKET_KINDS = ("not_json", "version", "wrong_type", "nan", "missing_joint", "unknown_joint", "changed_joints")


class PacketError(Lwl2Error):
    """A datagram that is not a usable skeleton frame; `kind` is one of `PACKET_KINDS`."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


@dataclass(frozen=True)
class Packet:
    """One decoded frame. `names` in the packet's order, `positions` (J, 3) [m] in that order (all finite)."""

    names: tuple[str, ...]
    positions: np.ndarray
    frame: int | None = None
    time_ns: int | None = None
    frame_id: str | None = None
    keypoints: dict[str, str] | None = None


def _number(value: Any) -> bool:
    return type(value) in (int, float)  # (bool is an int subclass: refused)


def decode_packet(data: bytes | bytearray | memoryview) -> Packet:
    """Decode and check one datagram; PacketError (with its kind) when it is not a valid version-1 frame."""
    try:
        obj = json.loads(bytes(data).decode("utf-8"))
    except UnicodeDecodeError as err:
        raise PacketError("not_json", f"not UTF-8: {err}") from None
    except (ValueError, RecursionError) as err:
        raise PacketError("not_json", f"not JSON: {err}") from None
    if not isinstance(obj, dict):
        raise PacketError("not_json", f"a JSON {type(obj).__name__}, not an object")
    if "v" not in obj:
        raise PacketError("version", f"no format version 'v' (this bridge reads \"v\": {FORMAT_VERSION})")
    if type(obj["v"]) is not int or obj["v"] != FORMAT_VERSION:
        raise PacketError("version", f"format version {obj['v']!r}; this bridge reads \"v\": {FORMAT_VERSION}")
    joints = obj.get("joints")
    if not isinstance(joints, dict) or not joints:
        raise PacketError("wrong_type", f"'joints' must be a non-empty object of name: [x, y, z], got "
                                        f"{_short(joints)}")
    if len(joints) > MAX_JOINTS:
        raise PacketError("wrong_type", f"{len(joints)} joints; at most {MAX_JOINTS}")
    rows = []
    not_finite = []
    for name, p in joints.items():
        if not 0 < len(name) <= MAX_NAME_CHARS:
            raise PacketError("wrong_type", f"joint name {_short(name)} must have 1 to {MAX_NAME_CHARS} characters")
        if p is None or (isinstance(p, list) and len(p) == 3 and any(c is None for c in p)):
            not_finite.append(name)
            continue
        if not (isinstance(p, list) and len(p) == 3 and all(_number(c) for c in p)):
            raise PacketError("wrong_type", f"joint {name!r}: a position is [x, y, z] (3 numbers), got {_short(p)}")
        if not all(math.isfinite(c) for c in p):
            not_finite.append(name)
        rows.append(p)
    if not_finite:
        raise PacketError("nan", f"no finite position for joints {not_finite}")
    frame = obj.get("frame")
    if frame is not None and not (type(frame) is int and frame >= 0):
        raise PacketError("wrong_type", f"'frame' must be an integer >= 0, got {_short(frame)}")
    time_s = obj.get("time")
    time_ns = None
    if time_s is not None:
        if not (_number(time_s) and 0 < time_s < MAX_TIME_S):
            raise PacketError("wrong_type", f"'time' must be UNIX time in seconds (0 < time < {MAX_TIME_S:g}), "
                                            f"got {_short(time_s)}")
        sec = math.floor(time_s)
        time_ns = int(sec) * 1_000_000_000 + round((time_s - sec) * 1e9)
    frame_id = obj.get("frame_id")
    if frame_id is not None and not (isinstance(frame_id, str) and len(frame_id) <= MAX_FRAME_ID_CHARS):
        raise PacketError("wrong_type", f"'frame_id' must be a string of at most {MAX_FRAME_ID_CHARS} characters, "
                                        f"got {_short(frame_id)}")
    keypoints = obj.get("keypoints")
    if keypoints is not None and not (isinstance(keypoints, dict)
                                      and all(isinstance(v, str) for v in keypoints.values())):
        raise PacketError("wrong_type", f"'keypoints' must be an object of keypoint: joint name, got "
                                        f"{_short(keypoints)}")
    return Packet(tuple(joints), np.array(rows, dtype=float).reshape(len(rows), 3), frame, time_ns, frame_id,
                  keypoints)


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def _full_map(given: Mapping[str, str] | None, names: Sequence[str]) -> dict[str, str]:
    """The keypoint (and hip) → joint map of a packet: `given`, the same name for every key it leaves out."""
    given = dict(given or {})
    unknown = sorted(set(given) - set(STANDARD_JOINTS))
    if unknown:
        raise PacketError("unknown_joint", f"keypoints map keys {unknown} are not among {list(STANDARD_JOINTS)}")
    out = {k: given.get(k, k) for k in STANDARD_JOINTS}
    present = set(names)
    missing = [k for k in KEYPOINTS if out[k] not in present]
    if missing:
        raise PacketError("missing_joint", f"no joint for keypoints {missing} (as {[out[k] for k in missing]}); "
                                           f"joints: {list(names)}")
    return {k: out[k] for k in KEYPOINTS} | {k: out[k] for k in HIP_JOINTS if out[k] in present}


@dataclass(frozen=True)
class JointLayout:
    """The fixed joint order of the published PoseArray, with the keypoints and hips among those joints.

    `names` (J,) in published order; `keypoints` the 7 KEYPOINTS → names; `hips` {r_hip, l_hip} → names, or {}
    (both or none); `fixed_by` says where the order came from (`parameter` or `first packet`)."""

    names: tuple[str, ...]
    keypoints: dict[str, str]
    hips: dict[str, str]
    fixed_by: str
    index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "index", {n: i for i, n in enumerate(self.names)})

    @classmethod
    def from_names(cls, names: Sequence[str], keypoints: Sequence[str] = ()) -> JointLayout:
        """The layout of the bridge's parameters: `names` in order; `keypoints` () (the keypoint names themselves),
        7 names (for KEYPOINTS) or 9 (KEYPOINTS, then r_hip, l_hip). ConfigError naming the problem."""
        names = tuple(names)
        if not names or len(set(names)) != len(names):
            raise ConfigError(f"joints must be distinct names, got {list(names)}")
        if len(keypoints) not in (0, len(KEYPOINTS), len(STANDARD_JOINTS)):
            raise ConfigError(f"keypoints takes 0, {len(KEYPOINTS)} ({', '.join(KEYPOINTS)}) or "
                              f"{len(STANDARD_JOINTS)} names (then r_hip, l_hip), got {len(keypoints)}")
        try:
            kp = _full_map(dict(zip(STANDARD_JOINTS, keypoints)), names)
        except PacketError as err:
            raise ConfigError(f"joints {list(names)}: {err}") from None
        return cls(names, {k: kp[k] for k in KEYPOINTS}, _hips(kp), "parameter")

    @classmethod
    def from_packet(cls, packet: Packet) -> JointLayout:
        """The layout a first packet fixes (see the module docstring); PacketError when it cannot."""
        if packet.keypoints is None:
            unknown = [n for n in packet.names if n not in STANDARD_JOINTS]
            if unknown:
                raise PacketError("unknown_joint", f"unknown joint names {unknown}: without a 'keypoints' map the "
                                                   f"names are {list(STANDARD_JOINTS)}")
        kp = _full_map(packet.keypoints, packet.names)
        hips = _hips(kp)
        first = [kp[k] for k in KEYPOINTS] + [hips[k] for k in HIP_JOINTS if k in hips]
        rest = sorted(set(packet.names) - set(first))
        return cls(tuple(dict.fromkeys(first)) + tuple(rest), {k: kp[k] for k in KEYPOINTS}, hips, "first packet")

    def arrange(self, packet: Packet) -> np.ndarray:
        """The packet's positions in this layout's order, (J, 3); PacketError when its joints (or its map) differ."""
        same_order = packet.names == self.names
        if not same_order:
            extra = [n for n in packet.names if n not in self.index]
            if extra or len(packet.names) != len(self.names):  # (names are distinct: JSON keeps one of each key)
                present = set(packet.names)
                missing = [n for n in self.names if n not in present]
                if self.fixed_by != "parameter":
                    raise PacketError("changed_joints", f"joints differ from the set the first packet fixed (missing "
                                                        f"{missing}, extra {extra}); restart the bridge for a new set")
                if missing:
                    raise PacketError("missing_joint", f"missing joints {missing} of parameter joints "
                                                       f"{list(self.names)}")
                raise PacketError("unknown_joint", f"unknown joints {extra}; parameter joints: {list(self.names)}")
        if packet.keypoints is not None:
            kp = _full_map(packet.keypoints, packet.names)
            if {k: kp[k] for k in KEYPOINTS} != self.keypoints or _hips(kp) != self.hips:
                raise PacketError("changed_joints", f"keypoints map {packet.keypoints} differs from the one fixed "
                                                    f"by the {self.fixed_by}: {self.keypoints | self.hips}")
        if same_order:
            return packet.positions
        where = {n: i for i, n in enumerate(packet.names)}
        return packet.positions[[where[n] for n in self.names]]

    def info(self, topic: str, frame_id: str, fps: float, source: str) -> dict[str, Any]:
        """The latched `<topic>_info` JSON object (the schema of `io/bags.py`'s `skeleton_info`)."""
        meta: dict[str, Any] = {"udp_format": FORMAT_VERSION, "joint_order": self.fixed_by}
        if self.hips:
            meta["hip_keypoints"] = dict(self.hips)
        return {"schema": INFO_SCHEMA, "version": INFO_VERSION, "topic": topic, "joints": list(self.names),
                "keypoints": dict(self.keypoints), "fps": float(fps), "source": source, "license": "unknown",
                "frame_id": frame_id, "meta": meta}


def _hips(kp: Mapping[str, str]) -> dict[str, str]:
    return {k: kp[k] for k in HIP_JOINTS} if all(k in kp for k in HIP_JOINTS) else {}


def encode_packet(names: Sequence[str], positions: np.ndarray, *, frame: int | None = None,
                  time_s: float | None = None, frame_id: str | None = None,
                  keypoints: Mapping[str, str] | None = None) -> bytes:
    """One datagram of `positions` (J, 3) [m] named `names` (J,); PacketError on a wrong shape or NaN."""
    pts = np.asarray(positions, dtype=float)
    if pts.shape != (len(names), 3):
        raise PacketError("wrong_type", f"positions have shape {pts.shape}, expected ({len(names)}, 3)")
    if not np.isfinite(pts).all():
        raise PacketError("nan", f"non-finite positions for joints "
                                 f"{[n for n, ok in zip(names, np.isfinite(pts).all(axis=1)) if not ok]}")
    obj: dict[str, Any] = {"v": FORMAT_VERSION}
    if frame is not None:
        obj["frame"] = int(frame)
    if time_s is not None:
        obj["time"] = float(time_s)
    if frame_id is not None:
        obj["frame_id"] = frame_id
    obj["joints"] = dict(zip(names, pts.tolist()))
    if keypoints is not None:
        obj["keypoints"] = dict(keypoints)
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode("utf-8")


def standard_frames(skeleton: Skeleton, include_hips: bool = True) -> tuple[tuple[str, ...], np.ndarray]:
    """A clip's frames under the project's joint names: (names (J,), positions (T, J, 3)): the KEYPOINTS, then
    r_hip, l_hip when `include_hips` and the clip has them (`meta["hip_keypoints"]`)."""
    names = list(KEYPOINTS)
    columns = [skeleton.names.index(skeleton.keypoints[k]) for k in KEYPOINTS]
    hips = skeleton.meta.get("hip_keypoints") or {}
    if include_hips and all(hips.get(k) in skeleton.names for k in HIP_JOINTS):
        names += HIP_JOINTS
        columns += [skeleton.names.index(hips[k]) for k in HIP_JOINTS]
    return tuple(names), skeleton.positions[:, columns]
