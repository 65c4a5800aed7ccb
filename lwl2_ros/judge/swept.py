"""Poses and the motion between them, certified free or found colliding (conservative advancement).

Along a straight joint-space segment a → b the distance of a checked pair changes by at most
T = travel @ |b - a| (the reach bounds of `model.py`), and it changes continuously: if its lower bounds at
the two ends add up to more than T, no point of the segment collides (at a fraction t of the way the
distance is at least max(L_a - t T, L_b - (1 - t) T) > 0). A segment that does not pass is bisected: the
distance at its middle is asked, and each half must pass with half the travel, down to `max_depth` halvings
(a pair that stays within microns of touching cannot be certified and counts as swept-colliding).

Along a stream the lower bound of every pair is carried from pose to pose (less each segment's travel), and
asked again only when it has fallen below `refresh_m`: far pairs cost nothing per pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .collision import Scene

DEFAULT_REFRESH_M = 0.01
DEFAULT_MAX_DEPTH = 12


@dataclass
class StreamCollisions:
    """Per pose of a stream: colliding (coal or python-fcl), swept-colliding (the segment from the pose
    before it), and the pairs found; `evaluations`: pair distance queries made."""

    colliding: np.ndarray  # (N,) bool
    swept: np.ndarray  # (N,) bool
    coal: np.ndarray  # (N,) bool
    fcl: np.ndarray  # (N,) bool
    pairs: dict[tuple[str, str], int] = field(default_factory=dict)  # link pair → poses or segments it hit
    evaluations: int = 0
    bisections: int = 0


class StreamChecker:
    """Pose and swept collision verdicts of a sequence of poses, the robot moving straight between them."""

    def __init__(self, scene: Scene, refresh_m: float = DEFAULT_REFRESH_M, max_depth: int = DEFAULT_MAX_DEPTH,
                 fcl_every_pose: bool = True):
        self.scene, self.refresh, self.max_depth = scene, float(refresh_m), int(max_depth)
        self.fcl_every_pose = fcl_every_pose
        self._all = np.arange(len(scene.pairs))

    def _hit(self, out: StreamCollisions, pairs) -> None:
        for p in pairs:
            key = self.scene.pairs[int(p)].links
            out.pairs[key] = out.pairs.get(key, 0) + 1

    def segment_free(self, qa: np.ndarray, qb: np.ndarray) -> bool:
        """Is the straight segment qa → qb free of collisions (both ends included)?"""
        out = StreamCollisions(*(np.zeros(2, dtype=bool) for _ in range(4)))
        self.run(np.stack([qa, qb]), out)
        return not (out.colliding.any() or out.swept.any())

    def run(self, qs: np.ndarray, out: StreamCollisions | None = None) -> StreamCollisions:
        """Verdicts of poses qs (N, n), in order."""
        scene, travel = self.scene, self.scene.travel
        n_poses = len(qs)
        if out is None:
            out = StreamCollisions(*(np.zeros(n_poses, dtype=bool) for _ in range(4)))
        if n_poses == 0 or not len(scene.pairs):
            return out
        scene.set_pose(qs[0])
        bound, hit = scene.lower_bounds(self._all)
        out.evaluations += len(self._all)
        fcl_hit = scene.fcl_colliding()
        self._mark(out, 0, hit, fcl_hit)
        for k in range(1, n_poses):
            step = np.abs(qs[k] - qs[k - 1])  # (n,)
            if not step.any():
                out.coal[k], out.fcl[k], out.colliding[k] = out.coal[k - 1], out.fcl[k - 1], out.colliding[k - 1]
                continue
            t = travel @ step  # (P,)
            carried = bound - t
            scene.set_pose(qs[k])
            ask = np.flatnonzero((carried <= self.refresh) | hit)
            new_hit = np.zeros_like(hit)
            if ask.size:
                fresh, fresh_hit = scene.lower_bounds(ask)
                out.evaluations += ask.size
                new_hit[ask] = fresh_hit
                # segments the carried bound does not cover, between two free ends
                open_ = (carried[ask] <= 0) & ~hit[ask] & ~fresh_hit
                if open_.any():
                    p = ask[open_]
                    bad = self._bisect(p, qs[k - 1], bound[p], qs[k], fresh[open_], 0, out)
                    if bad:
                        out.swept[k] = True
                        self._hit(out, bad)
                    scene.set_pose(qs[k])
                carried[ask] = fresh
            fcl_hit = scene.fcl_colliding(None if self.fcl_every_pose else np.flatnonzero(carried < 0.05))
            self._mark(out, k, new_hit, fcl_hit)
            bound, hit = np.maximum(carried, 0.0), new_hit
        return out

    def _mark(self, out: StreamCollisions, k: int, hit: np.ndarray, fcl_hit: list[int]) -> None:
        out.coal[k], out.fcl[k] = bool(hit.any()), bool(fcl_hit)
        out.colliding[k] = out.coal[k] or out.fcl[k]
        if out.colliding[k]:
            self._hit(out, sorted(set(np.flatnonzero(hit).tolist()) | set(fcl_hit)))

    def _bisect(self, pairs: np.ndarray, qa: np.ndarray, la: np.ndarray, qb: np.ndarray, lb: np.ndarray,
                depth: int, out: StreamCollisions) -> list[int]:
        """The pairs (of `pairs`) the segment qa → qb cannot be certified free for (lower bounds la, lb at its
        ends, both ends free)."""
        t = self.scene.travel[pairs] @ np.abs(qb - qa)  # (k,)
        fail = la + lb <= t
        if not fail.any():
            return []
        pairs, la, lb, t = pairs[fail], la[fail], lb[fail], t[fail]
        if depth >= self.max_depth:
            return pairs.tolist()
        out.bisections += 1
        mid = 0.5 * (qa + qb)
        self.scene.set_pose(mid)
        lm, hm = self.scene.lower_bounds(pairs, want=0.5 * t)
        out.evaluations += pairs.size
        bad = pairs[hm].tolist()
        ok = ~hm
        if ok.any():
            p, a, m, b = pairs[ok], la[ok], lm[ok], lb[ok]
            bad += self._bisect(p, qa, a, mid, m, depth + 1, out)
            rest = np.array([x for x in p.tolist() if x not in set(bad)], dtype=int)
            if rest.size:
                keep = np.isin(p, rest)
                bad += self._bisect(rest, mid, m[keep], qb, b[keep], depth + 1, out)
        return sorted(set(bad))
