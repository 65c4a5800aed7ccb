"""OptiTrack Motive skeletons as NatNet streams them → keypoint positions (no rclpy, no sockets).

Motive describes a skeleton once (the NatNet model definition): bones with an id, a parent id (0 = none) and the
offset from the parent. Each frame then gives every bone's pose, by default relative to its parent (Motive's
"Local" skeleton coordinates; the root bone is relative to the world): p_global = p_parent + R_parent p_local,
R_global = R_parent R_local. Quaternions are (x, y, z, w).

Motive's world frame is y up (x, y, z)_Motive; ours is z up: (x, y, z)_Motive → (z, x, y), the same cyclic
permutation as the BVH reader's, a proper rotation.

Bone names differ with Motive's bone naming setting (Motive: `LUArm`; FBX: `LeftArm`; BVH: `LeftShoulder`) and
may carry the asset's name as a prefix (`Skeleton1_LUArm`); `BoneMap` maps keypoints to the first candidate name
a skeleton has (`config/natnet_bones.yaml`).

`ClockMap` maps Motive's capture times onto this computer's clock.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lwl2_ros.core.robot.skeleton import SkeletonError

BONE_MAP_SCHEMA = "lwl2_ros.natnet_bones"
BONE_MAP_FILE = "natnet_bones.yaml"


class MotiveSkeletonError(SkeletonError):
    """A skeleton description or frame that cannot be converted (bad tree, missing bones, wrong sizes)."""


@dataclass(frozen=True)
class Bone:
    """One bone of a skeleton description: `offset` (3,) from the parent bone [m], Motive's frame."""

    id: int
    name: str
    parent_id: int
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


class BoneTree:
    """The bones of one skeleton description, in description order, with their parents' indices.

    Attributes:
        bones: the bones, (B,).
        names: their names, (B,).
        parent: index of each bone's parent in `bones`, -1 for a root, (B,).
        order: bone indices with every parent before its children, (B,).
    """

    def __init__(self, bones: Sequence[Bone], name: str = "skeleton"):
        self.name = name
        self.bones = tuple(bones)
        if not self.bones:
            raise MotiveSkeletonError(f"skeleton {name!r} has no bones")
        self.names = tuple(b.name for b in self.bones)
        index = {b.id: i for i, b in enumerate(self.bones)}
        if len(index) != len(self.bones):
            raise MotiveSkeletonError(f"skeleton {name!r} repeats bone ids: {[b.id for b in self.bones]}")
        bad = [b.name for b in self.bones if b.parent_id != 0 and b.parent_id not in index]
        if bad:
            raise MotiveSkeletonError(f"skeleton {name!r}: bones {bad} name parents that are not bones; ids: "
                                      f"{sorted(index)}")
        self.index = index  # bone id → index
        self.parent = np.array([index[b.parent_id] if b.parent_id != 0 else -1 for b in self.bones], dtype=int)
        order: list[int] = []
        placed = np.zeros(len(self.bones), dtype=bool)
        while len(order) < len(self.bones):
            ready = [i for i in range(len(self.bones))
                     if not placed[i] and (self.parent[i] < 0 or placed[self.parent[i]])]
            if not ready:
                cycle = [self.names[i] for i in range(len(self.bones)) if not placed[i]]
                raise MotiveSkeletonError(f"skeleton {name!r}: the parents of bones {cycle} form a cycle")
            order += ready
            placed[ready] = True
        self.order = np.array(order, dtype=int)

    def rows(self, bone_ids: Sequence[int]) -> np.ndarray:
        """The indices in `bones` of streamed bone ids (a streamed id may carry the skeleton id in its upper 16
        bits, as Motive encodes it), (n,)."""
        try:
            return np.array([self.index[int(i) & 0xFFFF] for i in bone_ids], dtype=int)
        except KeyError as err:
            raise MotiveSkeletonError(f"skeleton {self.name!r}: a frame streams bone id {err.args[0]} that the "
                                      f"description lacks; ids: {sorted(self.index)}") from None

    def to_global(self, pos: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Parent-relative bone poses → world poses. `pos` (B, 3), `quat` (B, 4) xyzw in `bones` order; returns
        positions (B, 3) and rotation matrices (B, 3, 3)."""
        pos, quat = np.asarray(pos, dtype=float), np.asarray(quat, dtype=float)
        n = len(self.bones)
        if pos.shape != (n, 3) or quat.shape != (n, 4):
            raise MotiveSkeletonError(f"skeleton {self.name!r}: bone poses of shapes {pos.shape} and {quat.shape}, "
                                      f"expected ({n}, 3) and ({n}, 4)")
        local_r = quat_to_matrix(quat)  # (B, 3, 3)
        g_pos, g_rot = np.empty_like(pos), np.empty_like(local_r)
        for i in self.order:
            p = self.parent[i]
            if p < 0:
                g_pos[i], g_rot[i] = pos[i], local_r[i]
            else:
                g_pos[i] = g_pos[p] + g_rot[p] @ pos[i]
                g_rot[i] = g_rot[p] @ local_r[i]
        return g_pos, g_rot


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) xyzw (normalised here) → rotation matrices (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(~np.isfinite(norm)) or np.any(norm < 1e-9):
        raise MotiveSkeletonError("a bone quaternion is zero or not finite")
    x, y, z, w = np.moveaxis(q / norm, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) → unit quaternions (..., 4) xyzw, w >= 0."""
    r = np.asarray(r, dtype=float)
    m = r.reshape(-1, 3, 3)
    out = np.empty((len(m), 4))
    for k, a in enumerate(m):
        t = np.trace(a)
        if t > 0:
            s = 2.0 * np.sqrt(t + 1.0)
            out[k] = [(a[2, 1] - a[1, 2]) / s, (a[0, 2] - a[2, 0]) / s, (a[1, 0] - a[0, 1]) / s, s / 4]
        else:
            i = int(np.argmax(np.diag(a)))
            j, l = (i + 1) % 3, (i + 2) % 3
            s = 2.0 * np.sqrt(1.0 + a[i, i] - a[j, j] - a[l, l])
            v = np.empty(4)
            v[i], v[j], v[l] = s / 4, (a[j, i] + a[i, j]) / s, (a[l, i] + a[i, l]) / s
            v[3] = (a[l, j] - a[j, l]) / s
            out[k] = v
    out *= np.where(out[:, 3:] < 0, -1.0, 1.0)
    return out.reshape(r.shape[:-2] + (4,))


def y_up_to_z_up(p: np.ndarray) -> np.ndarray:
    """Motive's y-up coordinates (..., 3) → z up: (x, y, z) → (z, x, y)."""
    p = np.asarray(p, dtype=float)
    return p[..., [2, 0, 1]]


def z_up_to_y_up(p: np.ndarray) -> np.ndarray:
    """The inverse of `y_up_to_z_up`: (x, y, z) → (y, z, x)."""
    p = np.asarray(p, dtype=float)
    return p[..., [1, 2, 0]]


def _norm(name: str) -> str:
    return name.strip().lower()


def strip_prefix(bone: str, skeleton: str) -> str:
    """A bone name without its asset prefix (`Skeleton1_LUArm` or `Skeleton1:LUArm` of skeleton `Skeleton1` →
    `LUArm`)."""
    for sep in ("_", ":"):
        head = f"{skeleton}{sep}"
        if skeleton and bone.lower().startswith(head.lower()):
            return bone[len(head):]
    return bone.split(":")[-1]


class BoneMap:
    """Keypoint name → candidate Motive bone names, tried in order (case-insensitive, asset prefix dropped)."""

    def __init__(self, candidates: Mapping[str, Sequence[str]], source: str = "bone map"):
        self.source = source
        self.candidates = {str(k): tuple(str(n) for n in v) for k, v in candidates.items()}
        bad = [k for k, v in self.candidates.items() if not v]
        if not self.candidates or bad:
            raise MotiveSkeletonError(f"{source}: every keypoint needs at least one bone name; empty: "
                                      f"{bad or 'all'}")

    @classmethod
    def load(cls, path: str | Path) -> BoneMap:
        """Read a bone map file (`config/natnet_bones.yaml`: schema, version, `bones: {keypoint: [names]}`)."""
        import yaml

        p = Path(path)
        try:
            data = yaml.safe_load(p.read_text())
        except (OSError, yaml.YAMLError) as err:
            raise MotiveSkeletonError(f"bone map {p}: cannot read it: {err}") from None
        if not isinstance(data, dict) or data.get("schema") != BONE_MAP_SCHEMA or not isinstance(data.get("bones"),
                                                                                                   dict):
            raise MotiveSkeletonError(f"bone map {p}: expected a mapping with schema: {BONE_MAP_SCHEMA} and bones: "
                                      "{keypoint: [bone names]}")
        bones = {k: [v] if isinstance(v, str) else list(v or []) for k, v in data["bones"].items()}
        return cls(bones, source=str(p))

    def resolve(self, tree: BoneTree, keypoints: Sequence[str]) -> np.ndarray:
        """Indices in `tree.bones` of `keypoints`, in order, (K,); the error names the bones the skeleton has."""
        names = {_norm(strip_prefix(n, tree.name)): i for i, n in reversed(list(enumerate(tree.names)))}
        out, missing = [], []
        for k in keypoints:
            if k not in self.candidates:
                raise MotiveSkeletonError(f"{self.source} has no bones for keypoint {k!r}; it maps "
                                          f"{sorted(self.candidates)}")
            hit = next((names[_norm(c)] for c in self.candidates[k] if _norm(c) in names), None)
            if hit is None:
                missing.append(f"{k} ({'/'.join(self.candidates[k])})")
            else:
                out.append(hit)
        if missing:
            raise MotiveSkeletonError(f"skeleton {tree.name!r} lacks bones for {', '.join(missing)}; its bones: "
                                      f"{list(tree.names)} (bone map {self.source})")
        return np.array(out, dtype=int)


def keypoint_positions(tree: BoneTree, rows: np.ndarray, pos: np.ndarray, quat: np.ndarray, local: bool = True,
                       up: str = "y") -> np.ndarray:
    """One streamed frame → keypoint positions (K, 3) [m], z up. `pos` (B, 3) and `quat` (B, 4) in `tree.bones`
    order; `rows` (K,) from `BoneMap.resolve`; `local`: parent-relative poses (Motive's default); `up`: the
    streamed up axis (`y`, Motive's default, or `z`)."""
    g_pos = tree.to_global(pos, quat)[0] if local else np.asarray(pos, dtype=float)
    out = g_pos[rows]  # (K, 3)
    return y_up_to_z_up(out) if up == "y" else out


class ClockMap:
    """Capture times on the server's clock [s] → this computer's clock [ns].

    offset = the smallest (receive time − the frame's transmit time on the server clock) over the last `window_s`:
    the clock offset plus the least transport delay seen, so stamps keep the server's spacing exactly and lie
    within the transport jitter of the true capture instant. Times going backwards (a restarted server) restart
    the estimate."""

    def __init__(self, window_s: float = 10.0):
        if not window_s > 0:
            raise MotiveSkeletonError(f"clock window must be > 0 s, got {window_s}")
        self.window_s = window_s
        self._samples: deque[tuple[float, int]] = deque()  # (server transmit time [s], offset [ns]), increasing
        self._last = -np.inf
        self.resets = 0

    def reset(self) -> None:
        self._samples.clear()
        self._last = -np.inf

    def stamp_ns(self, capture_s: float, transmit_s: float, receive_ns: int) -> int:
        """The local time [ns] of capture `capture_s` (server clock) of a frame sent at `transmit_s` (server
        clock) and received at `receive_ns` (local clock)."""
        if transmit_s < self._last:
            self.reset()
            self.resets += 1
        self._last = transmit_s
        sample = receive_ns - int(round(transmit_s * 1e9))
        while self._samples and self._samples[-1][1] >= sample:
            self._samples.pop()  # keep the offsets increasing: the front is the window's minimum
        self._samples.append((transmit_s, sample))
        while self._samples[0][0] < transmit_s - self.window_s:
            self._samples.popleft()
        return int(round(capture_s * 1e9)) + self._samples[0][1]

    @property
    def offset_ns(self) -> int | None:
        return self._samples[0][1] if self._samples else None
