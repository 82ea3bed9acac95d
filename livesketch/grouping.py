"""Automatic grouping (``--groups auto``): a flat scene split into its objects by the strokes' layout.

Strokes of one drawn object touch or nearly touch (an eye sits inside a head, a wheel under a
car's body); two objects of a scene stand apart. So the strokes are the nodes of a graph whose edge
between two strokes is their *gap*, the least distance between points sampled along the two
curves (minus half of both widths, so thick strokes touching at their edges are at gap 0), and
objects are what single-linkage clustering keeps together: the minimum spanning tree of the gaps
(scipy) is cut at every edge longer than the cut length, and each remaining tree is one object.

The cut length is relative to the drawing, not fixed in pixels: the largest of ``MIN_CUT`` of the
drawing's size (the diagonal of its box) and ``SPREAD`` times the median tree edge (how far apart
the strokes of this drawing usually are). A long tree edge is a gap well beyond this drawing's
usual spacing. Then a piece much smaller than the largest (by ink: the summed lengths of its
strokes, below ``SMALL`` of the largest piece's) is no object of its own (a stray dot, a motion
line) and joins the piece it is nearest to. Pieces are named ``object-1``, ``object-2``... in the
order of their first stroke.

Gaps are found with a k-d tree over the samples within a search radius of a quarter of the
drawing's size (strokes farther apart are never joined directly), so the cost grows with the
samples' close pairs, not with the square of the strokes.
"""

from __future__ import annotations

import numpy as np

from livesketch.sketch import Sketch

#: points sampled per cubic segment to measure gaps
SAMPLES = 12
#: the least cut length, as a share of the drawing's box diagonal
MIN_CUT = 0.04
#: the cut length as a multiple of the median edge of the minimum spanning tree
SPREAD = 4.0
#: a piece with less ink than this share of the largest piece's joins its nearest piece
SMALL = 0.12
#: the search radius of the gaps, as a share of the drawing's box diagonal
SEARCH = 0.25


def samples(sketch: Sketch, points: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(K, 2) points sampled along every stroke (its cubic segments at ``SAMPLES`` parameters each,
    a stroke's lone point for a dot) and the (K,) stroke of each."""
    pts = sketch.points if points is None else np.asarray(points, dtype=np.float64)
    index = sketch.segment_index()
    t = np.linspace(0.0, 1.0, SAMPLES)[:, None]
    basis = np.concatenate([(1 - t) ** 3, 3 * (1 - t) ** 2 * t, 3 * (1 - t) * t**2, t**3], axis=1)  # (T, 4)
    curves = np.einsum("tk,mkd->mtd", basis, pts[index])  # (M, T, 2)
    owner = np.repeat(sketch.segment_stroke(), SAMPLES)
    lone = np.flatnonzero(sketch.segments_per_stroke() == 0)  # a stroke of one point
    out = np.concatenate([curves.reshape(-1, 2), pts[sketch.offsets[lone]]])
    return out, np.concatenate([owner, lone]).astype(np.int64)


def stroke_gaps(sketch: Sketch, radius: float) -> dict[tuple[int, int], float]:
    """(i, j) with i < j -> the gap between strokes i and j, for the pairs closer than ``radius``."""
    from scipy.spatial import cKDTree

    pts, owner = samples(sketch)
    pairs = cKDTree(pts).query_pairs(radius, output_type="ndarray")
    a, b = owner[pairs[:, 0]], owner[pairs[:, 1]]
    keep = a != b
    a, b, pairs = a[keep], b[keep], pairs[keep]
    dist = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
    half = np.where(sketch.stroked, sketch.widths / 2.0, 0.0)
    dist = np.maximum(dist - half[a] - half[b], 0.0)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    gaps: dict[tuple[int, int], float] = {}
    order = np.lexsort((dist, hi, lo))
    for k in order.tolist():  # the first of each pair in this order is its least distance
        key = (int(lo[k]), int(hi[k]))
        if key not in gaps:
            gaps[key] = float(dist[k])
    return gaps


def stroke_lengths(sketch: Sketch) -> np.ndarray:
    """(S,) each stroke's length along its sampled curve (its ink, for telling small pieces)."""
    pts, owner = samples(sketch)
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    same = owner[1:] == owner[:-1]
    return np.bincount(owner[1:][same], weights=steps[same], minlength=sketch.num_strokes)


def auto_groups(sketch: Sketch) -> np.ndarray:
    """(S,) the object index of every stroke, objects numbered in the order of their first stroke."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

    s = sketch.num_strokes
    if s < 2:
        return np.zeros(s, dtype=np.int64)
    size = float(np.linalg.norm(sketch.points.max(axis=0) - sketch.points.min(axis=0))) or 1.0
    gaps = stroke_gaps(sketch, SEARCH * size)
    if not gaps:
        return _numbered(np.arange(s))
    keys = np.array(list(gaps), dtype=np.int64)
    # A gap of 0 is no edge to scipy's sparse graph: strokes that touch get a tiny positive length.
    values = np.maximum(np.array(list(gaps.values())), 1e-9 * size)
    tree = minimum_spanning_tree(coo_matrix((values, (keys[:, 0], keys[:, 1])), shape=(s, s))).tocoo()
    cut = max(MIN_CUT * size, SPREAD * float(np.median(tree.data))) if tree.nnz else MIN_CUT * size
    keep = tree.data <= cut
    graph = coo_matrix((tree.data[keep], (tree.row[keep], tree.col[keep])), shape=(s, s))
    _, labels = connected_components(graph, directed=False)
    return _numbered(_absorb_small(labels, stroke_lengths(sketch), gaps))


def _absorb_small(labels: np.ndarray, lengths: np.ndarray, gaps: dict[tuple[int, int], float]) -> np.ndarray:
    """Pieces with less than ``SMALL`` of the largest piece's ink join the piece nearest to them
    (smallest first; a piece with no neighbour within the search radius stays)."""
    labels = labels.copy()
    while True:
        ink = {int(k): float(lengths[labels == k].sum()) for k in np.unique(labels)}
        largest = max(ink.values())
        small = sorted((v, k) for k, v in ink.items() if v < SMALL * largest)
        moved = False
        for _, piece in small:
            best, target = np.inf, None
            for (i, j), gap in gaps.items():
                li, lj = int(labels[i]), int(labels[j])
                if (li == piece) != (lj == piece) and gap < best:
                    best, target = gap, lj if li == piece else li
            if target is not None:
                labels[labels == piece] = target
                moved = True
                break
        if not moved:
            return labels


def _numbered(labels: np.ndarray) -> np.ndarray:
    """Labels renumbered 0, 1, ... in the order of each label's first stroke."""
    order: dict[int, int] = {}
    for label in labels.tolist():
        order.setdefault(int(label), len(order))
    return np.array([order[int(v)] for v in labels.tolist()], dtype=np.int64)


def group_automatically(sketch: Sketch) -> Sketch:
    """``sketch`` grouped into the objects :func:`auto_groups` finds (``object-1``...), its strokes
    reordered so each object's are consecutive (:meth:`Sketch.with_groups`). A scene of more
    objects than ``LIMITS.groups`` keeps the largest and puts the rest in the rest group."""
    from livesketch.limits import LIMITS

    labels = auto_groups(sketch)
    count = int(labels.max()) + 1 if len(labels) else 0
    if count > LIMITS.groups:
        ink = np.bincount(labels, weights=stroke_lengths(sketch), minlength=count)
        kept = sorted(np.argsort(-ink, kind="stable")[: LIMITS.groups].tolist())
        rank = {k: r for r, k in enumerate(kept)}
        labels = np.array([rank.get(int(v), -1) for v in labels], dtype=np.int64)
        count = len(kept)
    return sketch.with_groups([f"object-{k + 1}" for k in range(count)], labels)
