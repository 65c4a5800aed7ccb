"""The judge's collision scene: every checked pair of collision elements, placed at a pose, asked of coal
(distance lower bounds and collisions) and of python-fcl (collisions, through its broad phase).

`lower_bounds` gives, per element pair, a number the true distance is at least, and whether coal finds
the two colliding: for a pair of primitives coal's distance itself; for a mesh, first the distance of the
convex hulls (a lower bound, as a hull contains its mesh), and only when that is not enough the distance
(or collision) of the meshes' triangles. `fcl_colliding` is the second library's own verdict of the pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import fcl
import numpy as np

from .model import JudgeModel

DISTANCE_SLACK = 1e-6
"""[m] subtracted from every distance used as a lower bound (GJK's convergence tolerance is far below)."""


@dataclass(frozen=True)
class ElementPair:
    a: int  # shape indices
    b: int
    links: tuple[str, str]


class Scene:
    """The checked element pairs of a robot and their objects in coal and python-fcl."""

    def __init__(self, model: JudgeModel):
        self.model = model
        shapes = model.shapes
        self._coal_tf = [coal.Transform3s() for _ in shapes]
        self._fcl_obj = [fcl.CollisionObject(s.fcl_geometry, fcl.Transform()) for s in shapes]
        self._dreq, self._creq = coal.DistanceRequest(), coal.CollisionRequest()
        self._fcl_req = fcl.CollisionRequest()
        self.set_pose(model.zero)
        self.filter = model.pair_filter(self._touching_now)
        checked = set(self.filter.checked)
        by_link: dict[str, list[int]] = {}
        for i, s in enumerate(shapes):
            by_link.setdefault(s.geometry.link, []).append(i)
        self.pairs: list[ElementPair] = [ElementPair(i, j, (a, b)) for a, b in self.filter.checked
                                         for i in by_link[a] for j in by_link[b]]
        self.travel = np.array([model.travel_row(*p.links) for p in self.pairs]).reshape(len(self.pairs), model.n)
        # (P, n) C[pair, joint]: the pair's distance changes by at most travel @ |Δq| along a straight line
        del checked

    # ------------------------------------------------------------------ placing
    def set_pose(self, q: np.ndarray) -> None:
        """Place every shape (both libraries) at pose q (n,)."""
        poses = self.model.link_poses(q)
        for i, s in enumerate(self.model.shapes):
            m = poses[s.geometry.link] @ s.local  # (4, 4) root ← shape
            rot, pos = np.ascontiguousarray(m[:3, :3]), np.ascontiguousarray(m[:3, 3])
            tf = self._coal_tf[i]
            tf.setRotation(rot)
            tf.setTranslation(pos)
            self._fcl_obj[i].setTransform(fcl.Transform(rot, pos))

    def _touching_now(self, a: str, b: str) -> bool:
        """Do links a and b touch at the placed pose, by either library?"""
        ia = [i for i, s in enumerate(self.model.shapes) if s.geometry.link == a]
        ib = [i for i, s in enumerate(self.model.shapes) if s.geometry.link == b]
        for i in ia:
            for j in ib:
                if self._coal_collide(i, j) or self._fcl_collide(i, j):
                    return True
                if self._coal_distance(i, j, exact=True) <= DISTANCE_SLACK:
                    return True
        return False

    # ------------------------------------------------------------------ coal
    def _coal_collide(self, i: int, j: int) -> bool:
        si, sj = self.model.shapes[i], self.model.shapes[j]
        res = coal.CollisionResult()
        return bool(coal.collide(si.exact, self._coal_tf[i], sj.exact, self._coal_tf[j], self._creq, res))

    def _coal_distance(self, i: int, j: int, exact: bool) -> float:
        si, sj = self.model.shapes[i], self.model.shapes[j]
        gi, gj = (si.exact, sj.exact) if exact else (si.bound, sj.bound)
        res = coal.DistanceResult()
        return float(coal.distance(gi, self._coal_tf[i], gj, self._coal_tf[j], self._dreq, res))

    def lower_bounds(self, idx: np.ndarray, want: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(bounds (k,), hit (k,) bool) of element pairs `idx` at the placed pose: the distance is at least
        `bounds`; `hit`: coal finds them colliding (bound 0). `want` (k,): compute the exact distance of a mesh
        pair whose hull bound is below it (default: only when the hulls touch)."""
        idx = np.asarray(idx, dtype=int)
        bounds, hit = np.zeros(idx.size), np.zeros(idx.size, dtype=bool)
        shapes = self.model.shapes
        for k, p in enumerate(idx.tolist()):
            pair = self.pairs[p]
            mesh = shapes[pair.a].is_mesh or shapes[pair.b].is_mesh
            d = self._coal_distance(pair.a, pair.b, exact=False)
            need = 0.0 if want is None else float(want[k])
            if mesh and d - DISTANCE_SLACK <= need:
                if self._coal_collide(pair.a, pair.b):
                    hit[k] = True
                    continue
                d = self._coal_distance(pair.a, pair.b, exact=True)
            if d <= 0.0:  # primitives touching or penetrating (signed distance), or a mesh distance of 0
                hit[k] = d < 0.0 or self._coal_collide(pair.a, pair.b)
                continue
            bounds[k] = max(0.0, d - DISTANCE_SLACK)
        return bounds, hit

    # ------------------------------------------------------------------ python-fcl
    def _fcl_collide(self, i: int, j: int) -> bool:
        res = fcl.CollisionResult()
        return bool(fcl.collide(self._fcl_obj[i], self._fcl_obj[j], self._fcl_req, res))

    def fcl_colliding(self, idx: np.ndarray | None = None) -> list[int]:
        """Element pairs (of `idx`, default all) python-fcl finds colliding at the placed pose."""
        pairs = range(len(self.pairs)) if idx is None else np.asarray(idx, dtype=int).tolist()
        objs, req = self._fcl_obj, self._fcl_req
        return [k for k in pairs if fcl.collide(objs[self.pairs[k].a], objs[self.pairs[k].b], req,
                                                fcl.CollisionResult())]
