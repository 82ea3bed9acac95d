"""Clip a sketch's strokes to the part of the canvas the document shows, on import.

A stroke drawn past the edge would otherwise keep its hidden part: the motion can carry it into
view and the optimiser spends points on it. Clipping once, when the sketch is read, makes every
later stage (editor round trip, rasterizer, SVG/Lottie/video exports) agree with what a browser or
cairosvg shows of the source.

Both cuts are exact for what is drawn:

* the outline is cut where the curve leaves the visible box grown by half the stroke width plus
  one pixel of antialiasing. A point of the box is painted only by curve points within half a
  width of it, all of which lie in the grown box, so the cut changes no painted pixel. Each kept
  run becomes an open stroke.
* the fill is clipped to the box one side at a time (Sutherland-Hodgman with curves): each
  segment is split where it crosses the side's line, and every run outside is replaced by the
  straight segment along the line between its two ends. The replaced run and the straight
  segment are homotopic outside the half-plane, so every winding number inside it is kept.

A filled and stroked shape that crosses the edge becomes its clipped fill (no outline) plus its
outline's kept runs (no fill); svg_import applies this to the strokes it reads. Only numbers here.
"""

from __future__ import annotations

import numpy as np

Box = tuple[float, float, float, float]  # x0, y0, x1, y1 in canvas pixels
_EPS = 1e-9


def _segments(points: np.ndarray, closed: bool) -> np.ndarray:
    """(n, 4, 2) control points of every cubic segment of one stroke."""
    n = len(points) // 3 if closed else (len(points) - 1) // 3
    idx = np.arange(n)[:, None] * 3 + np.arange(4)[None, :]
    return points[idx % len(points)]


def _split(seg: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """De Casteljau: the two halves of a cubic at ``t``."""
    a = seg[:-1] + t * (seg[1:] - seg[:-1])
    b = a[:-1] + t * (a[1:] - a[:-1])
    c = b[:-1] + t * (b[1:] - b[:-1])
    return np.array([seg[0], a[0], b[0], c[0]]), np.array([c[0], b[1], a[2], seg[3]])


def _crossings(seg: np.ndarray, axis: int, value: float) -> list[float]:
    """Parameters in (0, 1) where the cubic's ``axis`` coordinate equals ``value``."""
    p = seg[:, axis] - value
    if p.min() > 0 or p.max() < 0:
        return []
    # Bernstein to power basis: a t^3 + b t^2 + c t + d
    coeffs = [-p[0] + 3 * p[1] - 3 * p[2] + p[3], 3 * p[0] - 6 * p[1] + 3 * p[2], -3 * p[0] + 3 * p[1], p[0]]
    roots = np.roots(np.trim_zeros(np.array(coeffs), "f")) if np.any(coeffs[:3]) else []
    return [float(r.real) for r in roots if abs(r.imag) < 1e-9 and _EPS < r.real < 1 - _EPS]


def _cut(segs: np.ndarray, lines: list[tuple[int, float]]) -> list[np.ndarray]:
    """Every segment split at every crossing of the given axis-parallel lines, in order."""
    pieces = []
    for seg in segs:
        ts = sorted({t for axis, value in lines for t in _crossings(seg, axis, value)})
        done = 0.0
        for t in ts:
            head, seg = _split(seg, (t - done) / (1 - done))
            pieces.append(head)
            done = t
        pieces.append(seg)
    return pieces


def _midpoint(seg: np.ndarray) -> np.ndarray:
    return (seg[0] + 3 * seg[1] + 3 * seg[2] + seg[3]) / 8


def _inside(point: np.ndarray, box: Box) -> bool:
    return box[0] - _EPS <= point[0] <= box[2] + _EPS and box[1] - _EPS <= point[1] <= box[3] + _EPS


def _start_after_gap(pieces: list[np.ndarray], keep: list[bool]) -> tuple[list[np.ndarray], list[bool]]:
    """Rotate a closed loop of pieces so it starts right after a dropped piece."""
    k = next(i for i in range(len(keep)) if not keep[i - 1] and keep[i])
    return pieces[k:] + pieces[:k], keep[k:] + keep[:k]


def outline_runs(points: np.ndarray, closed: bool, box: Box) -> list[np.ndarray] | None:
    """The kept runs of a stroke's outline as open strokes, or None when it needs no cut."""
    pieces = _cut(_segments(points, closed), [(0, box[0]), (0, box[2]), (1, box[1]), (1, box[3])])
    keep = [_inside(_midpoint(p), box) for p in pieces]
    if all(keep):
        return None
    if not any(keep):
        return []
    if closed:
        pieces, keep = _start_after_gap(pieces, keep)
    runs, run = [], []
    for piece, kept in zip(pieces, keep):
        if kept:
            run.append(piece)
        elif run:
            runs.append(run)
            run = []
    if run:
        runs.append(run)
    return [np.concatenate([r[0][:1]] + [p[1:] for p in r]) for r in runs]


def _clip_side(segs: list[np.ndarray], axis: int, value: float, keep_below: bool) -> list[np.ndarray] | None:
    """One side of Sutherland-Hodgman on a closed loop of cubics; None when nothing is left."""
    pieces = _cut(np.array(segs), [(axis, value)])
    keep = [(_midpoint(p)[axis] <= value + _EPS) if keep_below else (_midpoint(p)[axis] >= value - _EPS) for p in pieces]
    if all(keep):
        return pieces
    if not any(keep):
        return None
    pieces, keep = _start_after_gap(pieces, keep)
    out: list[np.ndarray] = []
    gap_start = None
    for piece, kept in zip(pieces + [pieces[0]], keep + [True]):
        if not kept:
            gap_start = piece[0] if gap_start is None else gap_start
            continue
        if gap_start is not None:
            a, b = gap_start, piece[0]
            out.append(np.array([a, a + (b - a) / 3, a + 2 * (b - a) / 3, b]))
            gap_start = None
        out.append(piece)
    return out[:-1]  # the last entry repeats the first piece, which closed the final gap


def clip_fill(points: np.ndarray, box: Box) -> np.ndarray | None:
    """A closed stroke's fill clipped to ``box`` as closed-stroke points, or None when empty."""
    segs: list[np.ndarray] | None = list(_segments(points, True))
    for axis, value, keep_below in ((0, box[0], False), (0, box[2], True), (1, box[1], False), (1, box[3], True)):
        segs = _clip_side(segs, axis, value, keep_below)
        if segs is None:
            return None
    return np.concatenate([s[:3] for s in segs])


def crosses(points: np.ndarray, box: Box, margin: float) -> bool:
    lo, hi = points.min(axis=0), points.max(axis=0)  # the control polygon's box holds the curve
    return bool(lo[0] < box[0] - margin or lo[1] < box[1] - margin or hi[0] > box[2] + margin or hi[1] > box[3] + margin)
