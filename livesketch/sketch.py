"""The vector sketch: strokes of cubic Bezier segments on a square working canvas.

All control points of all strokes live in one ``(N, 2)`` array in canvas pixels, so the
displacement field and the rasterizer can treat the sketch as one tensor. Consecutive segments of
a stroke share their end point: an open stroke of ``n`` segments owns ``3n + 1`` points, a closed
one ``3n`` (its last segment ends on the stroke's first point).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

DEFAULT_CANVAS = 256


@dataclass(frozen=True)
class ViewBox:
    """The source document's coordinate system, so outputs go back to the user's own units.

    ``x, y, width, height`` is the user's viewBox; ``doc_width``/``doc_height`` the document size
    in CSS px. Canvas pixels map to user units by ``user = canvas * scale + (offset_x, offset_y)``.
    ``preserve_aspect_ratio`` is the document's validated viewBox-to-viewport rule, written back
    on export so the browser places the drawing exactly as the source did.
    """

    x: float
    y: float
    width: float
    height: float
    doc_width: float
    doc_height: float
    scale: float
    offset_x: float
    offset_y: float
    preserve_aspect_ratio: str = "xMidYMid meet"

    @classmethod
    def identity(cls, size: float = DEFAULT_CANVAS) -> ViewBox:
        """A viewBox equal to a ``size`` x ``size`` canvas."""
        return cls(0.0, 0.0, size, size, size, size, 1.0, 0.0, 0.0)

    def to_user(self, points: np.ndarray) -> np.ndarray:
        """Map canvas-pixel points (..., 2) to the user's coordinates."""
        return points * self.scale + np.array([self.offset_x, self.offset_y])

    def to_canvas(self, points: np.ndarray) -> np.ndarray:
        """Map user-coordinate points (..., 2) to canvas pixels."""
        return (points - np.array([self.offset_x, self.offset_y])) / self.scale


@dataclass
class Sketch:
    """A still vector sketch.

    Attributes:
        points: (N, 2) float64 control points in canvas pixels.
        offsets: (S + 1,) int64; stroke ``s`` owns ``points[offsets[s]:offsets[s + 1]]``.
        closed: (S,) bool, whether each stroke is a closed subpath.
        widths: (S,) stroke widths in canvas pixels (full width, as SVG's stroke-width).
        colors: (S, 3) stroke RGB in [0, 1].
        opacities: (S,) stroke opacity in [0, 1] (element opacity folded in).
        fills: (S, 3) fill RGB in [0, 1]; only meaningful where ``fill_opacities > 0``.
        fill_opacities: (S,) fill opacity in [0, 1]; 0 means not filled.
        canvas: side of the square working canvas in pixels.
        viewbox: how canvas pixels map back to the source document.
        warnings: what the loader skipped or changed, for the user.
    """

    points: np.ndarray
    offsets: np.ndarray
    closed: np.ndarray
    widths: np.ndarray
    colors: np.ndarray
    opacities: np.ndarray
    fills: np.ndarray
    fill_opacities: np.ndarray
    canvas: int = DEFAULT_CANVAS
    viewbox: ViewBox = field(default_factory=ViewBox.identity)
    warnings: list[str] = field(default_factory=list)

    @classmethod
    def from_strokes(
        cls,
        strokes: list[np.ndarray],
        closed: list[bool] | None = None,
        width: float = 3.0,
        color: tuple[float, float, float] = (0.0, 0.0, 0.0),
        opacity: float = 1.0,
        canvas: int = DEFAULT_CANVAS,
    ) -> Sketch:
        """Build a sketch from per-stroke control points in canvas pixels, all in one style.

        Each array is (3n + 1, 2) for an open stroke or (3n, 2) for a closed one.
        """
        s = len(strokes)
        closed_arr = np.zeros(s, dtype=bool) if closed is None else np.asarray(closed, dtype=bool)
        sizes = [len(p) for p in strokes]
        sketch = cls(
            points=np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in strokes])
            if strokes
            else np.zeros((0, 2)),
            offsets=np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
            closed=closed_arr,
            widths=np.full(s, float(width)),
            colors=np.tile(np.asarray(color, dtype=np.float64), (s, 1)),
            opacities=np.full(s, float(opacity)),
            fills=np.zeros((s, 3)),
            fill_opacities=np.zeros(s),
            canvas=canvas,
            viewbox=ViewBox.identity(canvas),
        )
        sketch.validate()
        return sketch

    @property
    def num_strokes(self) -> int:
        """Number of strokes S."""
        return len(self.offsets) - 1

    @property
    def num_points(self) -> int:
        """Number of control points N."""
        return len(self.points)

    def stroke_points(self, s: int) -> np.ndarray:
        """The control points of stroke ``s``, a view into ``points``."""
        return self.points[self.offsets[s] : self.offsets[s + 1]]

    def segments_per_stroke(self) -> np.ndarray:
        """(S,) number of cubic segments of each stroke."""
        counts = np.diff(self.offsets)
        return np.where(self.closed, counts // 3, (counts - 1) // 3)

    def segment_index(self) -> np.ndarray:
        """(M, 4) indices into ``points`` of every cubic segment, stroke by stroke.

        Closed strokes wrap: their last segment ends on the stroke's first point.
        """
        rows = []
        for s, n in enumerate(self.segments_per_stroke().tolist()):
            start, count = int(self.offsets[s]), int(self.offsets[s + 1] - self.offsets[s])
            k = np.arange(n)[:, None] * 3 + np.arange(4)[None, :]
            if self.closed[s]:
                k = k % count
            rows.append(start + k)
        if not rows:
            return np.zeros((0, 4), dtype=np.int64)
        return np.concatenate(rows).astype(np.int64)

    def segment_stroke(self) -> np.ndarray:
        """(M,) the stroke index of every segment, aligned with :meth:`segment_index`."""
        return np.repeat(np.arange(self.num_strokes), self.segments_per_stroke())

    @property
    def filled(self) -> np.ndarray:
        """(S,) whether each stroke is drawn with a fill."""
        return self.fill_opacities > 0

    @property
    def stroked(self) -> np.ndarray:
        """(S,) whether each stroke's outline is drawn (visible paint and a width)."""
        return (self.opacities > 0) & (self.widths > 0)

    def centre(self) -> np.ndarray:
        """(2,) the mean of all control points, the centre the global transforms act about."""
        return self.points.mean(axis=0)

    def with_points(self, points: np.ndarray) -> Sketch:
        """A copy of this sketch whose control points are ``points`` (N, 2)."""
        points = np.asarray(points, dtype=np.float64)
        if points.shape != self.points.shape:
            raise ValueError(f"points must have shape {self.points.shape}, got {points.shape}")
        return replace(self, points=points, warnings=list(self.warnings))

    def validate(self) -> None:
        """Check the arrays agree with each other; raise ValueError naming the first mismatch."""
        s = self.num_strokes
        if self.points.ndim != 2 or self.points.shape[1] != 2:
            raise ValueError("points must be (N, 2)")
        if self.offsets[0] != 0 or self.offsets[-1] != len(self.points) or np.any(np.diff(self.offsets) < 1):
            raise ValueError("offsets must rise from 0 to N")
        for name in ("closed", "widths", "opacities", "fill_opacities"):
            if len(getattr(self, name)) != s:
                raise ValueError(f"{name} must have one entry per stroke")
        for name in ("colors", "fills"):
            if getattr(self, name).shape != (s, 3):
                raise ValueError(f"{name} must be (S, 3)")
        counts = np.diff(self.offsets)
        bad = np.where(self.closed, counts % 3 != 0, counts % 3 != 1)
        if np.any(bad):
            raise ValueError(f"stroke {int(np.argmax(bad))} has a point count that is not a whole number of segments")
        if not np.all(np.isfinite(self.points)):
            raise ValueError("points must be finite")
