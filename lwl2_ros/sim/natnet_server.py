"""A NatNet server that streams a clip as an OptiTrack Motive skeleton, so the bridge can be tried without Motive.

It speaks the NatNet protocol (versions 3.0, 3.1, 4.0, 4.1) over UDP as Motive does:
- the command port answers NAT_CONNECT with NAT_SERVERINFO, NAT_REQUEST_MODELDEF with NAT_MODELDEF (one skeleton
  description: bones named as Motive's "Motive" bone naming does, parent ids, offsets from the parent),
  NAT_REQUEST_FRAMEOFDATA with the latest frame, NAT_REQUEST commands with NAT_RESPONSE, anything else with
  NAT_UNRECOGNIZED_REQUEST; NAT_KEEPALIVE keeps a unicast client that connected;
- frames (NAT_FRAMEOFDATA) go to the multicast group's data port, or in unicast to every client that connected
  or sent a keep-alive in the last `client_timeout_s`, from the command port (as Motive sends them);
- bone poses are parent-relative (Motive's default "Local" coordinates), y up, metres; the frame suffix carries
  the capture time (`timestamp`, s since the server started) and the host clock ticks of mid-exposure and
  transmit (`HOST_CLOCK_HZ`).

The skeleton is built from a clip's keypoints (any BVH or DeepMimic clip `lwl2_ros.io.mocap.load_clip` reads):
Hip → Ab → Chest → Neck, Chest → [LR]Shoulder → [LR]UArm → [LR]FArm → [LR]Hand, Hip → [LR]Thigh. Hip, the arm
bones and the thighs sit at the clip's keypoints; Ab and Chest at 1/3 and 2/3 from the hips to the shoulder
midpoint (Neck), the clavicles a quarter of the way from Neck to the shoulders. Each bone's rotation turns its
rest direction (to its first child, first frame) onto the current one, so the offsets from the parents keep the
bone lengths and the rotations carry the motion, as Motive streams them.
"""

from __future__ import annotations

import socket
import struct
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton
from lwl2_ros.io.motive_skeleton import Bone, matrix_to_quat, z_up_to_y_up

NAT_CONNECT, NAT_SERVERINFO, NAT_REQUEST, NAT_RESPONSE = 0, 1, 2, 3
NAT_REQUEST_MODELDEF, NAT_MODELDEF, NAT_REQUEST_FRAMEOFDATA, NAT_FRAMEOFDATA = 4, 5, 6, 7
NAT_MESSAGESTRING, NAT_DISCONNECT, NAT_KEEPALIVE, NAT_UNRECOGNIZED_REQUEST = 8, 9, 10, 100
DATASET_SKELETON = 2

DEFAULT_COMMAND_PORT, DEFAULT_DATA_PORT = 1510, 1511
DEFAULT_MULTICAST = "239.255.42.99"
HOST_CLOCK_HZ = 10_000_000
"""The host clock the high-resolution stamps count in (Windows' QueryPerformanceCounter runs at 10 MHz)."""
VERSIONS = ("3.0", "3.1", "4.0", "4.1")
SERVER_VERSIONS = {"3": (2, 3, 0, 0), "4": (3, 1, 0, 0)}  # the Motive version that streams each NatNet major

# (bone, parent, keypoint or how it is placed): the Motive names of a clip's keypoints
SIM_BONES: tuple[tuple[str, str, str], ...] = (
    ("Hip", "", "hips"), ("Ab", "Hip", "spine:1/3"), ("Chest", "Ab", "spine:2/3"), ("Neck", "Chest", "neck"),
    ("LShoulder", "Chest", "clavicle:l_shoulder"), ("LUArm", "LShoulder", "l_shoulder"), ("LFArm", "LUArm", "l_elbow"),
    ("LHand", "LFArm", "l_hand"),
    ("RShoulder", "Chest", "clavicle:r_shoulder"), ("RUArm", "RShoulder", "r_shoulder"), ("RFArm", "RUArm", "r_elbow"),
    ("RHand", "RFArm", "r_hand"),
    ("LThigh", "Hip", "l_hip"), ("RThigh", "Hip", "r_hip"),
)
CAPTURES_KEPT = 100_000  # frames whose capture time the server remembers (for tests and benches)
CLAVICLE = 0.25  # the clavicle bone's origin: this fraction of the way from the neck to the shoulder


class NatNetServerError(Lwl2Error):
    """A simulator setting that cannot work (unknown protocol version, a port in use, a clip without keypoints)."""


def _version(text: str) -> tuple[int, int]:
    if text not in VERSIONS:
        raise NatNetServerError(f"NatNet version {text!r} is not one this simulator speaks; choose from "
                                f"{list(VERSIONS)}")
    major, minor = text.split(".")
    return int(major), int(minor)


def clip_points(skel: Skeleton) -> tuple[list[str], np.ndarray]:
    """(keypoint names, positions (T, K, 3) z up) of a clip: KEYPOINTS plus `r_hip`, `l_hip` when it has them."""
    names = list(KEYPOINTS)
    idx = [skel.names.index(skel.keypoints[k]) for k in KEYPOINTS]
    hips = skel.meta.get("hip_keypoints") or {}
    if all(hips.get(k) in skel.names for k in ("r_hip", "l_hip")):
        names += ["r_hip", "l_hip"]
        idx += [skel.names.index(hips["r_hip"]), skel.names.index(hips["l_hip"])]
    return names, skel.positions[:, idx]


def _swing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation (3, 3) turning direction `a` (3,) onto `b` (3,)."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    v, c = np.cross(a, b), float(np.dot(a, b))
    if c < -1 + 1e-9:  # opposite: half a turn about any axis across a
        axis = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


@dataclass
class MotiveRig:
    """A clip as a Motive skeleton: the bones, their world positions per clip frame and the rest directions."""

    bones: list[Bone]
    parent: np.ndarray  # (B,) index of each bone's parent, -1 for the root
    first_child: np.ndarray  # (B,) index of each bone's first child, -1 for a leaf
    world: np.ndarray  # (T, B, 3) bone origins, Motive's frame (y up) [m]
    fps: float
    keypoints: dict[str, str]  # keypoint → bone name
    rest_dir: np.ndarray = field(init=False)  # (B, 3) first child's offset at frame 0

    def __post_init__(self) -> None:
        w0 = self.world[0]
        self.rest_dir = np.array([w0[c] - w0[i] if c >= 0 else np.zeros(3) for i, c in enumerate(self.first_child)])

    @classmethod
    def from_clip(cls, skel: Skeleton) -> MotiveRig:
        names, pts = clip_points(skel)  # (T, K, 3)
        at = {k: pts[:, i] for i, k in enumerate(names)}
        neck = (at["l_shoulder"] + at["r_shoulder"]) / 2
        spine = neck - at["hips"]
        placed = {"spine:1/3": at["hips"] + spine / 3, "spine:2/3": at["hips"] + 2 * spine / 3, "neck": neck,
                  "clavicle:l_shoulder": neck + CLAVICLE * (at["l_shoulder"] - neck),
                  "clavicle:r_shoulder": neck + CLAVICLE * (at["r_shoulder"] - neck), **at}
        rows = [b for b in SIM_BONES if b[2] in placed]
        ids = {b[0]: i + 1 for i, b in enumerate(rows)}
        world = z_up_to_y_up(np.stack([placed[b[2]] for b in rows], axis=1))  # (T, B, 3)
        parent = np.array([ids[b[1]] - 1 if b[1] else -1 for b in rows])
        first_child = np.array([next((j for j, p in enumerate(parent) if p == i), -1) for i in range(len(rows))])
        offsets = [world[0, i] - world[0, p] if p >= 0 else world[0, i] for i, p in enumerate(parent)]
        bones = [Bone(ids[b[0]], b[0], ids[b[1]] if b[1] else 0, (float(o[0]), float(o[1]), float(o[2])))
                 for b, o in zip(rows, offsets, strict=True)]
        kp = {b[2]: b[0] for b in rows if b[2] in names}
        return cls(bones, parent, first_child, world, skel.fps, kp)

    @property
    def n_frames(self) -> int:
        return self.world.shape[0]

    def world_at(self, t: float, loop: bool) -> np.ndarray | None:
        """Bone origins (B, 3) at clip time `t` [s], linear between frames; None past the end without `loop`."""
        x = t * self.fps
        n = self.n_frames
        if not loop and x > n - 1 + 1e-9:
            return None
        if loop:
            x = x % n  # the last frame joins the first
        i = int(np.floor(x + 1e-9))
        a = x - i
        i0, i1 = i % n, (i + 1) % n
        return self.world[i0] if a < 1e-9 else (1 - a) * self.world[i0] + a * self.world[i1]

    def local_poses(self, world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World bone origins (B, 3) → parent-relative positions (B, 3) and quaternions (B, 4) xyzw."""
        n = len(self.bones)
        g_rot = np.empty((n, 3, 3))
        pos, rot = np.empty((n, 3)), np.empty((n, 3, 3))
        for i in range(n):  # parents come first (SIM_BONES order)
            p, c = self.parent[i], self.first_child[i]
            if c >= 0 and np.linalg.norm(self.rest_dir[i]) > 1e-9 and np.linalg.norm(world[c] - world[i]) > 1e-9:
                g_rot[i] = _swing(self.rest_dir[i], world[c] - world[i])
            else:
                g_rot[i] = g_rot[p] if p >= 0 else np.eye(3)
            if p < 0:
                pos[i], rot[i] = world[i], g_rot[i]
            else:
                pos[i] = g_rot[p].T @ (world[i] - world[p])
                rot[i] = g_rot[p].T @ g_rot[i]
        return pos, matrix_to_quat(rot)


# ---------------------------------------------------------------------------------------------- packets
def _packet(message_id: int, payload: bytes) -> bytes:
    return struct.pack("<HH", message_id, len(payload)) + payload


def _cstr(text: str) -> bytes:
    return text.encode("utf-8") + b"\0"


def server_info_packet(version: str, data_port: int, multicast: str | None) -> bytes:
    """NAT_SERVERINFO: application name, server and NatNet versions, host clock, data port, multicast group."""
    major, minor = _version(version)
    name = b"lwl2_ros NatNet simulator".ljust(256, b"\0")
    group = socket.inet_aton(multicast) if multicast else bytes(4)
    payload = (name + bytes(SERVER_VERSIONS[str(major)]) + bytes((major, minor, 0, 0))
               + struct.pack("<QHB", HOST_CLOCK_HZ, data_port, 1 if multicast else 0) + group)
    return _packet(NAT_SERVERINFO, payload)


def model_def_packet(name: str, skeleton_id: int, bones: list[Bone], version: str) -> bytes:
    """NAT_MODELDEF with one skeleton description: bones (name, id, parent id, offset, no markers)."""
    major, minor = _version(version)
    body = _cstr(name) + struct.pack("<II", skeleton_id, len(bones))
    for b in bones:
        body += _cstr(b.name) + struct.pack("<II3f", b.id, b.parent_id, *b.offset)
        body += struct.pack("<I", 0)  # markers of the bone (3.0 and later): none
    head = struct.pack("<II", 1, DATASET_SKELETON)
    if (major, minor) >= (4, 1):
        head += struct.pack("<I", len(body))
    return _packet(NAT_MODELDEF, head + body)


def _section(count: int, body: bytes, sized: bool) -> bytes:
    return struct.pack("<I", count) + (struct.pack("<I", len(body)) if sized else b"") + body


def frame_packet(frame_number: int, skeleton_id: int, bone_ids: list[int], pos: np.ndarray, quat: np.ndarray,
                 timestamp_s: float, mid_exposure_ticks: int, transmit_ticks: int, version: str) -> bytes:
    """NAT_FRAMEOFDATA with one skeleton: bone ids (skeleton id in the upper 16 bits), positions (B, 3) and
    quaternions (B, 4) xyzw, tracking valid; the suffix with the capture time and the host clock ticks."""
    major, minor = _version(version)
    sized = (major, minor) >= (4, 1)
    bones = b"".join(struct.pack("<I3f4ffH", (skeleton_id << 16) | bid, *p, *q, 0.0, 0x01)
                     for bid, p, q in zip(bone_ids, pos.tolist(), quat.tolist(), strict=True))
    skel = struct.pack("<II", skeleton_id, len(bone_ids)) + bones
    out = struct.pack("<I", frame_number)
    out += _section(0, b"", sized)  # marker sets
    out += _section(0, b"", sized)  # unlabeled markers
    out += _section(0, b"", sized)  # rigid bodies
    out += _section(1, skel, sized)  # skeletons
    if sized:
        out += _section(0, b"", sized)  # assets (4.1 and later)
    out += _section(0, b"", sized)  # labeled markers
    out += _section(0, b"", sized)  # force plates
    out += _section(0, b"", sized)  # devices
    out += struct.pack("<IId", 0, 0, timestamp_s)
    out += struct.pack("<QQQ", mid_exposure_ticks, transmit_ticks, transmit_ticks)
    if sized:
        out += struct.pack("<II", 0, 0)  # precision (PTP) timestamp: none
    out += struct.pack("<H", 0)
    return _packet(NAT_FRAMEOFDATA, out)


# ---------------------------------------------------------------------------------------------- server
@dataclass
class ServerConfig:
    """Where and how the simulator streams."""

    rate: float = 0.0  # frames per second; 0 = the clip's rate
    command_port: int = DEFAULT_COMMAND_PORT
    data_port: int = DEFAULT_DATA_PORT
    multicast: str | None = None  # multicast group, or None for unicast
    local_ip: str = "127.0.0.1"
    version: str = "4.1"
    loop: bool = False
    seconds: float = 0.0  # stop after this long; 0 = at the clip's end (never with `loop`)
    latency_s: float = 0.0  # capture (mid-exposure) to transmit, as Motive's processing would take
    skeleton_name: str = "Skeleton1"
    skeleton_id: int = 1
    client_timeout_s: float = 5.0


class NatNetServer:
    """Streams a `MotiveRig` as NatNet frames from two threads (commands, frames) until `stop()` or the end."""

    def __init__(self, rig: MotiveRig, config: ServerConfig):
        _version(config.version)
        if config.rate < 0 or config.seconds < 0 or config.latency_s < 0:
            raise NatNetServerError(f"rate, seconds and latency must be >= 0, got {config.rate}, {config.seconds}, "
                                    f"{config.latency_s}")
        self.rig, self.config = rig, config
        self.rate = config.rate or rig.fps
        self.version = config.version
        self.sent = 0  # frames sent (to anyone)
        self.frames = 0  # frames made
        self.skipped = 0  # frames never made because the server fell behind its schedule (a stalled process)
        self.captures: dict[int, tuple[int, float]] = {}  # frame number → (capture wall time [ns], clip time [s])
        self.clients: dict[tuple[str, int], float] = {}  # unicast client → last heard (monotonic)
        self.requests: dict[int, int] = {}  # message id → count
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._last_frame: bytes | None = None
        self.cmd = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        self.cmd.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.cmd.bind((config.local_ip, config.command_port))
        except OSError as err:
            self.cmd.close()
            raise NatNetServerError(f"cannot open the command port {config.local_ip}:{config.command_port}: {err}") \
                from None
        self.cmd.settimeout(0.1)
        self.data: socket.socket | None = None
        if config.multicast:
            self.data = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
            self.data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(config.local_ip))
            self.data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
            self.data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        self.t0_ns = time.time_ns()
        self._threads = [threading.Thread(target=self._serve_commands, name="natnet_commands", daemon=True),
                         threading.Thread(target=self._stream, name="natnet_frames", daemon=True)]

    def start(self) -> NatNetServer:
        for t in self._threads:
            t.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        for t in self._threads:
            if t.is_alive() and t is not threading.current_thread():
                t.join(timeout=2.0)
        self.cmd.close()
        if self.data is not None:
            self.data.close()

    @property
    def finished(self) -> bool:
        return not self._threads[1].is_alive()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait until the stream ends; whether it did."""
        self._threads[1].join(timeout)
        return self.finished

    def __enter__(self) -> NatNetServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ------------------------------------------------------------------ commands
    def _reply(self, packet: bytes, addr: tuple[str, int]) -> None:
        try:
            self.cmd.sendto(packet, addr)
        except OSError:
            pass  # the client went away: it asks again when it comes back

    def _serve_commands(self) -> None:
        cfg = self.config
        while not self._stop.is_set():
            try:
                data, addr = self.cmd.recvfrom(65536)
            except (TimeoutError, BlockingIOError):
                continue
            except OSError:  # an ICMP error of an earlier send (a client that left), or the socket closed
                if self._stop.is_set():
                    return
                continue
            if len(data) < 4:
                continue
            message_id, size = struct.unpack_from("<HH", data)
            self.requests[message_id] = self.requests.get(message_id, 0) + 1
            text = data[4:4 + size].split(b"\0")[0].decode("utf-8", "replace")
            if message_id == NAT_CONNECT:
                self._reply(server_info_packet(self.version, cfg.data_port, cfg.multicast), addr)
                if not cfg.multicast:  # frames only after the server info, which the client needs to read them
                    with self._lock:
                        self.clients[addr] = time.monotonic()
            elif message_id == NAT_KEEPALIVE:
                with self._lock:
                    if addr in self.clients:
                        self.clients[addr] = time.monotonic()
            elif message_id == NAT_REQUEST_MODELDEF:
                self._reply(model_def_packet(cfg.skeleton_name, cfg.skeleton_id, self.rig.bones, self.version), addr)
            elif message_id == NAT_REQUEST_FRAMEOFDATA:
                if self._last_frame is not None:
                    self._reply(self._last_frame, addr)
            elif message_id == NAT_REQUEST:
                self._reply(_packet(NAT_RESPONSE, struct.pack("<i", self._command(text))), addr)
            elif message_id == NAT_DISCONNECT:
                with self._lock:
                    self.clients.pop(addr, None)
            else:
                self._reply(_packet(NAT_UNRECOGNIZED_REQUEST, b""), addr)

    def _command(self, text: str) -> int:
        """A NAT_REQUEST command's result: 0 done, -1 refused. `Bitstream,X.Y` switches the protocol version."""
        if text.startswith("Bitstream,"):
            want = text.split(",", 1)[1].strip()
            want = ".".join(want.split(".")[:2])
            if want in VERSIONS and want[0] == self.version[0]:
                self.version = want
                return 0
            return -1
        return 0

    # ------------------------------------------------------------------ frames
    def _targets(self) -> list[tuple[str, int]]:
        cfg = self.config
        if cfg.multicast:
            return [(cfg.multicast, cfg.data_port)]
        now = time.monotonic()
        with self._lock:
            for addr in [a for a, t in self.clients.items() if now - t > cfg.client_timeout_s]:
                del self.clients[addr]
            return list(self.clients)

    def _stream(self) -> None:
        cfg = self.config
        start = time.monotonic()
        bone_ids = [b.id for b in self.rig.bones]
        n = 0
        while not self._stop.is_set():
            t = n / self.rate
            if cfg.seconds and t >= cfg.seconds:
                break
            world = self.rig.world_at(t, cfg.loop)
            if world is None:
                break
            due = start + t + cfg.latency_s
            behind = time.monotonic() - due
            if behind > 1.0 / self.rate:  # this process stalled: cameras do not wait, the missed frames are gone
                missed = int(behind * self.rate)
                n += missed
                self.skipped += missed
                continue
            if self._stop.wait(max(0.0, due - time.monotonic())):
                break
            pos, quat = self.rig.local_poses(world)
            now_ns = time.time_ns()
            capture_ns = now_ns - int(cfg.latency_s * 1e9)
            since = capture_ns - self.t0_ns
            n += 1
            packet = frame_packet(n, cfg.skeleton_id, bone_ids, pos, quat, since / 1e9,
                                  since * HOST_CLOCK_HZ // 1_000_000_000,
                                  (time.time_ns() - self.t0_ns) * HOST_CLOCK_HZ // 1_000_000_000, self.version)
            self.captures[n] = (capture_ns, t)
            self.captures.pop(n - CAPTURES_KEPT, None)
            self._last_frame = packet
            self.frames = n
            targets = self._targets()
            sock = self.data if cfg.multicast and self.data is not None else self.cmd
            for addr in targets:
                try:
                    sock.sendto(packet, addr)
                except OSError:
                    continue
            if targets:
                self.sent += 1
