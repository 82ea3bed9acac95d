"""Whether an animation stays on its canvas: the share of its ink outside, and the room a sketch has.

**Ink** is a proxy of the rendered stroke coverage, from the control points and widths alone: each
cubic segment is sampled at the 16 Gauss-Legendre nodes of :func:`~livesketch.metrics.geometry.
curve_samples`, and a sample at ``B(t_q)`` stands for the band of the stroke around it, of area
``w ds`` (the stroke's width times the arc length the sample stands for). A frame's ink outside is

    sum over samples outside [0, C]^2 of w ds  /  sum over all samples of w ds

on the ``C`` px canvas, over the strokes that are drawn (visible paint and a width). A segment
entirely outside or inside counts exactly (its samples' ``ds`` sum to its length); one cut by the
edge counts to within its length. It leaves out fills, caps and where strokes overlap (overlaps
count twice, as the band areas add), and a band that straddles the edge counts by its centre line.

**Margin** is the free space between a sketch's ink (the same samples and every segment's end
points: the drawn strokes' centre lines) and the canvas edges along the path of its motion, as % of
the side. A clip anchored at its mean pose (the toy prior's ``anchor`` ``mean``) passes the drawing
halfway, so a translation by ``d`` goes ``d / 2`` beyond it ahead and ``d / 2`` behind: the margin
of ``right`` is the least of the room to the right edge (``C - max x``) and to the left one (``min
x``), alike for ``left``, and for ``up`` and ``down`` with y (pointing down). Any other motion
gets the least of the four sides, since a turn or a change of size can leave by any of them.
"""

from __future__ import annotations

import numpy as np

from livesketch.metrics.geometry import curve_samples
from livesketch.sketch import Sketch

#: the motions that head for one edge -> (axis, +1 toward the far edge / -1 toward 0)
EDGES = {"right": (0, 1), "left": (0, -1), "down": (1, 1), "up": (1, -1)}
#: the edge behind each of them
BEHIND = {"right": "left", "left": "right", "down": "up", "up": "down"}


def _ink(sketch: Sketch, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F, K, 2) ink samples and (F, K) their ink ``w ds`` over the drawn strokes' segments."""
    points, lengths = curve_samples(sketch, frames)
    drawn = sketch.stroked[sketch.segment_stroke()]
    widths = np.asarray(sketch.widths, dtype=np.float64)[sketch.segment_stroke()]
    ink = lengths * np.where(drawn, widths, 0.0)[None, :, None]
    frames_count = points.shape[0]
    return points.reshape(frames_count, -1, 2), ink.reshape(frames_count, -1)


def ink_outside(sketch: Sketch, frames: np.ndarray) -> np.ndarray:
    """(F,) share in [0, 1] of every frame's ink outside the canvas (0 for a frame with no ink)."""
    points, ink = _ink(sketch, frames)
    side = float(sketch.canvas)
    outside = np.any((points < 0.0) | (points > side), axis=-1)
    total = ink.sum(axis=-1)
    return np.where(total > 0, (ink * outside).sum(axis=-1) / np.where(total > 0, total, 1.0), 0.0)


def margin_pct(sketch: Sketch, points: np.ndarray, motion: str) -> float:
    """The free space from the ink of ``sketch`` drawn at (N, 2) ``points`` to the canvas edges ahead
    of and behind ``motion``, the least, % of the side (of the four sides for a motion with no edge)."""
    points = np.asarray(points, dtype=np.float64)
    samples, ink = _ink(sketch, points[None])
    drawn = sketch.stroked[sketch.segment_stroke()]
    ends = points[sketch.segment_index()[drawn][:, [0, 3]]].reshape(-1, 2)
    where = np.concatenate([samples[0][ink[0] > 0], ends])
    side = float(sketch.canvas)
    if len(where) == 0:
        return 100.0
    room = {
        name: (side - where[:, axis].max()) if sign > 0 else where[:, axis].min()
        for name, (axis, sign) in EDGES.items()
    }
    free = min(room[motion], room[BEHIND[motion]]) if motion in EDGES else min(room.values())
    return float(free) / side * 100.0
