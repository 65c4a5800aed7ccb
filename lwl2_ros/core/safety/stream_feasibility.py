"""The feasibility verdict for a stream of nearby poses (commands, targets), with certified shortcuts.

Consecutive poses of a stream differ little, so most of the geometry can be skipped with a proof. For
every capsule pair and every collision-object pair the checker keeps a reference: the pose where it last
computed that pair exactly, and the pair's slack there (capsule signed distance − margin; bounding-sphere
centre distance − touching distance). At a new pose q the slack is at least the reference slack minus
B @ |q − q_ref| (`motion_bounds`). Pairs whose bound stays positive are certified; only the others are
computed again at q (a capsule pair: one coal distance; the object pairs: their bounding spheres), and
the exact checks (coal, and python-fcl when the checker has it) run on the object pairs whose spheres
touch. The verdict is always the checker's own (`FeasibilityChecker.feasible_clearance`); the clearance
returned is a lower bound of the capsule clearance, exact for the pairs computed again.

It pays where the exact check is slow: the collision guard's python-fcl second opinion (a stream of
commands: its verdict takes about 40% of the full check's time there). With coal alone the full check
is a few C++ calls, as fast as this bookkeeping, so the planner and the look-up use it directly.

The Python code of this module is the reference the tests compare the native extension with (`native.py`);
production runs the native path, and `LWL2_NATIVE=0` selects this one explicitly (reported as `verdict_path`)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from lwl2_ros.core.collision.bounding_spheres import BoundingSpheres
from lwl2_ros.core.collision.motion_bounds import capsule_motion_bounds
from lwl2_ros.core.errors import ConfigError, UrdfError
from lwl2_ros.core.safety.feasibility import FeasibilityChecker


class StreamFeasibility:
    """`feasible_clearance` with certified shortcuts between nearby poses (one stream per instance).

    Args:
        checker: the full check whose verdicts are reproduced.
    """

    def __init__(self, checker: FeasibilityChecker):
        self.checker = checker
        self.kin = checker.kin
        self.margin = checker.capsules.margin
        self._n_caps = len(checker.capsules.pairs)
        try:
            self.spheres: BoundingSpheres | None = BoundingSpheres(checker.kin, checker.exact)
            bounds = np.vstack([capsule_motion_bounds(checker), self.spheres.motion_bounds()])
        except (ConfigError, UrdfError):  # geometry or joints the bounds do not cover: no shortcut
            self.spheres, bounds = None, None
        self._bounds = bounds  # (P, n) P = capsule pairs, then object pairs; None: no shortcut
        self._q_ref: np.ndarray | None = None  # (P, n) per pair, where it was last computed
        self._slack_ref: np.ndarray | None = None  # (P,) its slack there
        self.calls = self.certified = self.exact_runs = 0  # counts, for tests and benchmarks

    def feasible_clearance(self, q: np.ndarray) -> float | None:
        """None when q is not feasible (limits, capsules, exact geometry); else a lower bound [m] of its
        smallest capsule signed distance (at least the margin)."""
        self.calls += 1
        if not self.checker.within_limits(q):
            return None
        bounds, spheres = self._bounds, self.spheres
        if bounds is None or spheres is None:
            return self.checker.feasible_clearance(q)
        q_ref, slack_ref = self._q_ref, self._slack_ref
        if q_ref is None or slack_ref is None:
            return self._compute_all(q, bounds, spheres)
        lb = slack_ref - np.einsum("pn,pn->p", bounds, np.abs(q - q_ref))  # (P,)
        redo = np.flatnonzero(lb <= 0.0)
        if not redo.size:
            self.certified += 1
            return self._result(lb)
        nc = self._n_caps
        caps_redo, objects_redo = redo[redo < nc], redo[-1] >= nc
        if caps_redo.size:  # those capsule pairs exactly, at q
            caps = self.checker.capsules
            model, data, gm, gd = self.kin.model, self.kin.data, caps.geometry_model, caps.geometry_data
            pin.updateGeometryPlacements(model, data, gm, gd, self.kin.to_pin(q))
            for k in caps_redo:
                lb[k] = pin.computeDistance(gm, gd, int(k)).min_distance - self.margin
            slack_ref[caps_redo], q_ref[caps_redo] = lb[caps_redo], q
            if lb[caps_redo].min() < 0.0:
                return None
        if objects_redo and self._objects_collide(q, lb, spheres, q_ref, slack_ref):
            return None
        return self._result(lb)

    def _result(self, lb: np.ndarray) -> float:
        return float(lb[:self._n_caps].min()) + self.margin

    def _compute_all(self, q: np.ndarray, bounds: np.ndarray, spheres: BoundingSpheres) -> float | None:
        """Every pair computed at q, which becomes every pair's reference (bounds: (P, n))."""
        nc = self._n_caps
        lb = np.empty(len(bounds))  # (P,) the slacks, also the new references
        lb[:nc] = self.checker.capsules.distances(q) - self.margin
        q_ref = np.tile(np.asarray(q, dtype=float), (len(lb), 1))  # (P, n)
        self._q_ref, self._slack_ref = q_ref, lb
        if lb[:nc].min() < 0.0:
            lb[nc:] = spheres.gaps(q)
            return None
        if self._objects_collide(q, lb, spheres, q_ref, lb):
            return None
        return self._result(lb)

    def _objects_collide(self, q: np.ndarray, lb: np.ndarray, spheres: BoundingSpheres, q_ref: np.ndarray,
                         slack_ref: np.ndarray) -> bool:
        """Compute every object pair's sphere gap at q (the new references in q_ref (P, n) and slack_ref (P,), into
        `lb` (P,) too); True when one whose spheres touch collides by an exact check."""
        nc = self._n_caps
        placements = spheres.placements(q)
        gaps = spheres.gaps(q, placements)
        lb[nc:] = slack_ref[nc:] = gaps
        q_ref[nc:] = q
        near = np.flatnonzero(gaps <= 0.0)
        if not near.size:
            return False
        self.exact_runs += 1
        checker = self.checker
        return checker.exact.pairs_in_collision(q, near) or (
            checker.fcl is not None and checker.fcl.pairs_in_collision(placements, near))
