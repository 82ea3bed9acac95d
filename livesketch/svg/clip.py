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
#: samples per segment where crossings are looked for (see _crossings)
SAMPLES = 32


def _segments(points: np.ndarray, closed: bool) -> np.ndarray:
    """(n, 4, 2) control points of every cubic segment of one stroke."""
    n = len(points) // 3 if closed else (len(points) - 1) // 3
    idx = np.arange(n)[:, None] * 3 + np.arange(4)[None, :]
    return points[idx % len(points)]


def _bezier(c: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values and derivatives of m scalar cubics (m, 4) at their own parameters t (m,)."""
    u = 1 - t
    value = u**3 * c[:, 0] + 3 * u * u * t * c[:, 1] + 3 * u * t * t * c[:, 2] + t**3 * c[:, 3]
    slope = 3 * (u * u * (c[:, 1] - c[:, 0]) + 2 * u * t * (c[:, 2] - c[:, 1]) + t * t * (c[:, 3] - c[:, 2]))
    return value, slope


_GRID = np.linspace(0.0, 1.0, SAMPLES + 1)
#: Bernstein weights of the grid: (SAMPLES + 1, 4)
_WEIGHTS = np.stack([(1 - _GRID) ** 3, 3 * (1 - _GRID) ** 2 * _GRID, 3 * (1 - _GRID) * _GRID**2, _GRID**3], axis=1)


def _crossings(segs: np.ndarray, lines: list[tuple[int, float]]) -> tuple[np.ndarray, np.ndarray]:
    """Where the segments (n, 4, 2) cross the axis-parallel lines ``(axis, value)``: (segment
    index, parameter in (0, 1)) pairs, ordered by segment, then parameter.

    Vectorised over all segments: each coordinate is sampled at SAMPLES parameters and every sign
    change is solved by Newton's method kept inside its bracket (a cubic is nearly straight over
    1/SAMPLES of its parameter). Two crossings closer than 1/SAMPLES (a sliver outside and back)
    are found only as no crossing: the sliver stays, a pixel or so.
    """
    which, params = [np.empty(0, np.int64)], [np.empty(0)]
    for axis, value in lines:
        coords = segs[:, :, axis] - value
        near = np.flatnonzero((coords.min(axis=1) < 0) & (coords.max(axis=1) > 0))  # only these can cross
        if not len(near):
            continue
        c = coords[near]
        v = c @ _WEIGHTS.T  # (k, SAMPLES + 1)
        rows, cols = np.nonzero(np.sign(v[:, :-1]) * np.sign(v[:, 1:]) < 0)
        lo, hi, f_lo, f_hi = _GRID[cols], _GRID[cols + 1], v[rows, cols], v[rows, cols + 1]
        t = lo + (hi - lo) * f_lo / (f_lo - f_hi)  # the secant, then Newton
        c = c[rows]
        for _ in range(6):
            f, df = _bezier(c, t)
            step = np.divide(f, df, out=np.zeros_like(f), where=df != 0)
            t = np.clip(t - step, lo, hi)
        which.append(near[rows])
        params.append(t)
    which, ts = np.concatenate(which), np.concatenate(params)
    keep = (ts > _EPS) & (ts < 1 - _EPS)
    order = np.lexsort((ts[keep], which[keep]))
    return which[keep][order], ts[keep][order]


def _blossom(segs: np.ndarray, u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(m, 2): the polar forms of m cubics (m, 4, 2) at (u, v, w): de Casteljau, one parameter a level."""
    l1 = segs[:, :-1] + u[:, None, None] * (segs[:, 1:] - segs[:, :-1])
    l2 = l1[:, :-1] + v[:, None, None] * (l1[:, 1:] - l1[:, :-1])
    return l2[:, 0] + w[:, None] * (l2[:, 1] - l2[:, 0])


def _cut(segs: np.ndarray, lines: list[tuple[int, float]]) -> np.ndarray:
    """(P, 4, 2): every segment split at every crossing of the given lines, in order.

    A piece over [a, b] of a cubic has the control points B(a,a,a), B(a,a,b), B(a,b,b), B(b,b,b)
    of its polar form B, so all pieces are computed at once; uncut segments are copied exactly.
    """
    which, ts = _crossings(segs, lines)
    counts = np.bincount(which, minlength=len(segs)) + 1  # pieces per segment
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    total = int(counts.sum())
    lo, hi = np.zeros(total), np.ones(total)
    rank = np.arange(len(which)) - np.searchsorted(which, which)  # the crossing's place in its segment
    ends = start[which] + rank
    hi[ends], lo[ends + 1] = ts, ts
    source = np.repeat(np.arange(len(segs)), counts)
    out = segs[source]
    cut = np.flatnonzero(counts[source] > 1)
    if len(cut):
        s, a, b = segs[source[cut]], lo[cut], hi[cut]
        out[cut] = np.stack(
            [_blossom(s, a, a, a), _blossom(s, a, a, b), _blossom(s, a, b, b), _blossom(s, b, b, b)], axis=1
        )
    return out


def _midpoints(pieces: np.ndarray) -> np.ndarray:
    return (pieces[:, 0] + 3 * pieces[:, 1] + 3 * pieces[:, 2] + pieces[:, 3]) / 8


def _inside(points: np.ndarray, box: Box) -> np.ndarray:
    x, y = points[:, 0], points[:, 1]
    return (box[0] - _EPS <= x) & (x <= box[2] + _EPS) & (box[1] - _EPS <= y) & (y <= box[3] + _EPS)


def _start_after_gap(pieces: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotate a closed loop of pieces so it starts right after a dropped piece."""
    k = int(np.flatnonzero(~np.roll(keep, 1) & keep)[0])
    return np.roll(pieces, -k, axis=0), np.roll(keep, -k)


def _runs(keep: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) of every run of True."""
    edges = np.diff(np.concatenate([[0], keep.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))


def outline_runs(points: np.ndarray, closed: bool, box: Box) -> list[np.ndarray] | None:
    """The kept runs of a stroke's outline as open strokes, or None when it needs no cut."""
    pieces = _cut(_segments(points, closed), [(0, box[0]), (0, box[2]), (1, box[1]), (1, box[3])])
    keep = _inside(_midpoints(pieces), box)
    if keep.all():
        return None
    if not keep.any():
        return []
    if closed:
        pieces, keep = _start_after_gap(pieces, keep)
    return [np.concatenate([pieces[a, :1], pieces[a:b, 1:].reshape(-1, 2)]) for a, b in _runs(keep)]


def _clip_side(segs: np.ndarray, axis: int, value: float, keep_below: bool) -> np.ndarray | None:
    """One side of Sutherland-Hodgman on a closed loop of cubics; None when nothing is left."""
    pieces = _cut(segs, [(axis, value)])
    mid = _midpoints(pieces)[:, axis]
    keep = mid <= value + _EPS if keep_below else mid >= value - _EPS
    if keep.all():
        return pieces
    if not keep.any():
        return None
    pieces, keep = _start_after_gap(pieces, keep)
    out = []
    runs = _runs(keep)
    for (a, b), (next_a, _) in zip(runs, runs[1:] + runs[:1]):
        out.append(pieces[a:b])
        p, q = pieces[b, 0], pieces[next_a, 0]  # the gap's ends, both on the line
        out.append(np.array([[p, p + (q - p) / 3, p + 2 * (q - p) / 3, q]]))  # straight along it
    return np.concatenate(out)


def clip_fill(points: np.ndarray, box: Box) -> np.ndarray | None:
    """A closed stroke's fill clipped to ``box`` as closed-stroke points, or None when empty."""
    segs: np.ndarray | None = _segments(points, True)
    for axis, value, keep_below in ((0, box[0], False), (0, box[2], True), (1, box[1], False), (1, box[3], True)):
        segs = _clip_side(segs, axis, value, keep_below)
        if segs is None:
            return None
    return segs[:, :3].reshape(-1, 2)


def crosses(points: np.ndarray, box: Box, margin: float) -> bool:
    """Whether the stroke may reach ``margin`` beyond ``box`` (its control points' box does)."""
    lo, hi = points.min(axis=0), points.max(axis=0)  # the control polygon's box holds the curve
    return bool(
        lo[0] < box[0] - margin or lo[1] < box[1] - margin or hi[0] > box[2] + margin or hi[1] > box[3] + margin
    )
