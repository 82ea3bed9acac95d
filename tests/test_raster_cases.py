"""Small sketches the rasterizer tests share, built in code (this module holds no tests)."""

from __future__ import annotations

import numpy as np

from livesketch.sketch import Sketch


def line(p, q) -> np.ndarray:
    """A straight cubic from ``p`` to ``q`` (control points on the chord)."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    return np.array([p, p + (q - p) / 3, p + 2 * (q - p) / 3, q])


def two_strokes(canvas: int = 24) -> Sketch:
    """A black curve and a coloured, half-transparent, filled closed stroke on a tiny canvas."""
    s = canvas / 24
    curve = np.array([[3.3, 4.1], [10.2, 20.7], [15.1, 2.2], [20.6, 17.3]]) * s
    ring = np.array([[5.3, 18.1], [9.2, 12.7], [14.1, 9.2], [19.2, 6.3], [17.7, 3.1], [12.2, 3.3], [8.1, 5.3]]) * s
    ring = ring[:6]
    sketch = Sketch.from_strokes([curve, ring], closed=[False, True], width=2.2 * s, canvas=canvas)
    sketch.colors[1] = [0.9, 0.2, 0.1]
    sketch.opacities[1] = 0.7
    sketch.fills[1] = [0.1, 0.5, 0.9]
    sketch.fill_opacities[1] = 0.6
    return sketch


def corner(width: float = 2.2) -> Sketch:
    """A lopsided V of two straight cubics whose shared vertex (12.5, 6.5) is a pixel centre.

    Lopsided so that no pixel centre is equidistant from the two arms (a genuine kink of the
    distance, where a central difference averages two one-sided slopes).
    """
    a, v, b = (4.5, 18.5), (12.5, 6.5), (21.3, 17.1)
    pts = np.concatenate([line(a, v), line(v, b)[1:]])
    return Sketch.from_strokes([pts], width=width, canvas=24)


def curvy(canvas: int = 256, strokes: int = 16, seed: int = 0) -> Sketch:
    """Random curvy single-cubic strokes, like the paper's sketches (width 3)."""
    rng = np.random.default_rng(seed)
    centre = rng.uniform(0.3, 0.7, (strokes, 1, 2)) * canvas
    pts = centre + rng.normal(0, 0.12 * canvas, (strokes, 4, 2))
    return Sketch.from_strokes(list(np.clip(pts, 4, canvas - 4)), width=3.0 * canvas / 256, canvas=canvas)
