"""The robot's capsules checked with python-fcl (GJK): a peer for the benchmark and a cross-check."""

from __future__ import annotations

import fcl
import numpy as np

from lwl2_ros.core.collision.capsules import CapsuleModel, rotation_onto


class FclCapsuleChecker:
    """Signed capsule distances of the checked pairs by python-fcl, same FK as `caps`."""

    def __init__(self, caps: CapsuleModel):
        self.caps = caps
        self._objects, self._local = [], []
        for a, b, r in zip(caps.local_a, caps.local_b, caps.radii):
            seg = b - a
            length = float(np.linalg.norm(seg))
            rot = rotation_onto(seg / length) if length > 1e-12 else np.eye(3)
            shape = fcl.Capsule(float(r), length) if length > 1e-12 else fcl.Sphere(float(r))
            self._objects.append(fcl.CollisionObject(shape, fcl.Transform()))
            local = np.eye(4)
            local[:3, :3], local[:3, 3] = rot, (a + b) / 2.0
            self._local.append(local)
        self._request = fcl.DistanceRequest(enable_signed_distance=True)

    def distances(self, q: np.ndarray) -> np.ndarray:
        """(n_pairs,) signed distances [m]."""
        kin = self.caps.kin
        kin.forward(q)
        oMf = kin.data.oMf
        for obj, fid, local in zip(self._objects, self.caps.frame_ids, self._local):
            m = oMf[fid].homogeneous @ local
            obj.setTransform(fcl.Transform(m[:3, :3], m[:3, 3]))
        out = np.empty(len(self.caps.pairs))
        for k, (i, j) in enumerate(self.caps.pairs):
            out[k] = fcl.distance(self._objects[i], self._objects[j], self._request, fcl.DistanceResult())
        return out
