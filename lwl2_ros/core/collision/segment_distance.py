"""The paper's segment–segment distance (§III), written independently in numpy as the reference that
the fast capsule checker is tested against. Closest points by clamped parameters (Ericson, Real-Time
Collision Detection §5.1.9), with the degenerate (point) and parallel cases handled explicitly."""

from __future__ import annotations

import numpy as np

EPS = 1e-12


def _clamp01(x: float) -> float:
    return min(max(x, 0.0), 1.0)


def closest_points(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> tuple[float, float, float]:
    """Distance between segments p1q1 and p2q2 and the parameters s, t in [0, 1] of the closest points
    c1 = p1 + s (q1 - p1), c2 = p2 + t (q2 - p2). One pair; plain Python floats."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = float(d1 @ d1), float(d2 @ d2), float(d2 @ r)
    if a <= EPS and e <= EPS:
        s = t = 0.0
    elif a <= EPS:
        s, t = 0.0, _clamp01(f / e)
    else:
        c = float(d1 @ r)
        if e <= EPS:
            s, t = _clamp01(-c / a), 0.0
        else:
            b = float(d1 @ d2)
            denom = a * e - b * b
            s = _clamp01((b * f - c * e) / denom) if denom > EPS * a * e else 0.0  # parallel: any s works
            t = (b * s + f) / e
            if t < 0.0:
                s, t = _clamp01(-c / a), 0.0
            elif t > 1.0:
                s, t = _clamp01((b - c) / a), 1.0
    c1, c2 = p1 + s * d1, p2 + t * d2
    return float(np.linalg.norm(c1 - c2)), s, t


def segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> float:
    """Distance between two segments [m]."""
    return closest_points(p1, q1, p2, q2)[0]


def capsule_signed_distance(seg1: np.ndarray, r1: float, seg2: np.ndarray, r2: float) -> float:
    """Segment distance − (r1 + r2): negative when the capsules penetrate. seg: (2, 3)."""
    return segment_distance(seg1[0], seg1[1], seg2[0], seg2[1]) - (r1 + r2)


def closest_points_batch(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray,
                         q2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised `closest_points` over (m, 3) arrays: distances (m,), s (m,), t (m,)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    a_ok, e_ok = a > EPS, e > EPS
    safe_a, safe_e = np.where(a_ok, a, 1.0), np.where(e_ok, e, 1.0)
    denom = a * e - b * b
    general = a_ok & e_ok
    s = np.where(general & (denom > EPS * a * e), np.clip((b * f - c * e) / np.where(denom > 0, denom, 1.0), 0, 1), 0.0)
    t = (b * s + f) / safe_e
    low, high = t < 0.0, t > 1.0
    s = np.where(general & low, np.clip(-c / safe_a, 0, 1), s)
    s = np.where(general & high, np.clip((b - c) / safe_a, 0, 1), s)
    t = np.clip(t, 0.0, 1.0)
    # degenerate segments
    only_b = ~a_ok & e_ok
    s = np.where(~a_ok, 0.0, s)
    t = np.where(only_b, np.clip(f / safe_e, 0, 1), t)
    only_a = a_ok & ~e_ok
    s = np.where(only_a, np.clip(-c / safe_a, 0, 1), s)
    t = np.where(~e_ok, 0.0, t)
    c1 = p1 + s[:, None] * d1
    c2 = p2 + t[:, None] * d2
    return np.linalg.norm(c1 - c2, axis=1), s, t
