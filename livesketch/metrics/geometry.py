"""Length and area of every stroke in every frame, from the cubic Bezier control points alone.

Length: the integral of the speed ``|B'(t)|`` over each segment by 16-point Gauss-Legendre
quadrature (exact for straight segments with evenly spaced handles, and scaled exactly by
``s`` under a similarity transform, so relative drifts of rigid or scaled motion are exact).

Area: Green's theorem, ``A = 1/2 \\oint (x dy - y dx)``, in closed form. For one cubic segment with
control points ``P0..P3`` and the 2-D cross product ``Pi x Pj = xi yj - yi xj`` the integral is

    (6 P0xP1 + 3 P0xP2 + P0xP3 + 3 P1xP2 + 3 P1xP3 + 6 P2xP3) / 20

(integrate the Bernstein polynomials; the coefficients sum to 1, the shoelace term of a straight
segment). A filled stroke's area is the absolute sum over its segments; an open filled stroke is
closed by the straight line back to its first point, as SVG fills it.
"""

from __future__ import annotations

import numpy as np

from livesketch.sketch import Sketch

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)
_T = (_NODES + 1.0) / 2.0  # nodes on [0, 1]; the weights are halved below
_AREA_PAIRS = ((0, 1, 6), (0, 2, 3), (0, 3, 1), (1, 2, 3), (1, 3, 3), (2, 3, 6))


def _segments(sketch: Sketch, frames: np.ndarray) -> np.ndarray:
    """(F, M, 4, 2) control points of every segment in every frame."""
    frames = np.asarray(frames, dtype=np.float64)
    if frames.ndim == 2:
        frames = frames[None]
    return frames[:, sketch.segment_index()]


def _per_stroke(sketch: Sketch, values: np.ndarray) -> np.ndarray:
    """Sum (F, M) per-segment values into (F, S) per-stroke totals."""
    out = np.zeros((values.shape[0], sketch.num_strokes))
    np.add.at(out, (slice(None), sketch.segment_stroke()), values)
    return out


def curve_samples(sketch: Sketch, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every segment at the quadrature nodes: (F, M, Q, 2) points ``B(t_q)`` and (F, M, Q) the arc
    length each stands for, ``|B'(t_q)| w_q / 2`` (they sum to the segment's length)."""
    seg = _segments(sketch, frames)
    t = _T[:, None]
    bernstein = np.concatenate([(1 - t) ** 3, 3 * (1 - t) ** 2 * t, 3 * (1 - t) * t**2, t**3], axis=1)  # (Q, 4)
    points = np.einsum("qk,fmkd->fmqd", bernstein, seg)
    d = np.diff(seg, axis=2)  # (F, M, 3, 2): P1-P0, P2-P1, P3-P2
    basis = np.concatenate([(1 - t) ** 2, 2 * (1 - t) * t, t**2], axis=1)  # (Q, 3)
    velocity = 3.0 * np.einsum("qk,fmkd->fmqd", basis, d)
    return points, np.linalg.norm(velocity, axis=-1) * (_WEIGHTS / 2.0)


def stroke_lengths(sketch: Sketch, frames: np.ndarray) -> np.ndarray:
    """(F, S) arc length of every stroke of (F, N, 2) ``frames`` in canvas pixels."""
    _, lengths = curve_samples(sketch, frames)
    return _per_stroke(sketch, lengths.sum(axis=-1))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def stroke_areas(sketch: Sketch, frames: np.ndarray) -> np.ndarray:
    """(F, S) enclosed area of every stroke (px^2), filled or not; open strokes close with a line."""
    seg = _segments(sketch, frames)
    signed = sum(w * _cross(seg[:, :, i], seg[:, :, j]) for i, j, w in _AREA_PAIRS) / 20.0
    total = _per_stroke(sketch, signed)
    pts = np.asarray(frames, dtype=np.float64).reshape(-1, sketch.num_points, 2)
    first, last = sketch.offsets[:-1], sketch.offsets[1:] - 1
    closing = _cross(pts[:, last], pts[:, first]) / 2.0
    return np.abs(total + np.where(sketch.closed, 0.0, closing))


def relative_drift(values: np.ndarray) -> float | None:
    """Mean of ``|v(f) / v(0) - 1|`` over frames 1.. and columns with ``v(0) > 0``; None if none."""
    values = np.asarray(values, dtype=np.float64)
    keep = values[0] > 1e-12
    if len(values) < 2 or not np.any(keep):
        return 0.0 if np.any(keep) else None
    return float(np.mean(np.abs(values[1:, keep] / values[0, keep] - 1.0)))
