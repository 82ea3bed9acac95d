"""The vector sketch: strokes of cubic Bezier segments on a square working canvas.

All control points of all strokes live in one ``(N, 2)`` array in canvas pixels, so the
displacement field and the rasterizer can treat the sketch as one tensor. Consecutive segments of
a stroke share their end point: an open stroke of ``n`` segments owns ``3n + 1`` points, a closed
one ``3n`` (its last segment ends on the stroke's first point).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from livesketch import checks, groups
from livesketch.errors import SketchError
from livesketch.limits import LIMITS

DEFAULT_CANVAS = 256
#: the widest stroke :meth:`Sketch.from_strokes` draws, in canvas pixels
MAX_WIDTH = 1e6
#: the line caps, line joins and fill rules a stroke can have (SVG's keywords, the only ones written back)
LINECAPS = ("butt", "round", "square")
LINEJOINS = ("miter", "round", "bevel")
FILL_RULES = ("nonzero", "evenodd")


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
        linecaps, linejoins: (S,) str, each stroke's :data:`LINECAPS` / :data:`LINEJOINS` keyword
            (default round, what the rasterizer draws).
        miter_limits: (S,) stroke-miterlimit of each stroke (default 4, SVG's).
        dashes: one tuple per stroke of dash and gap lengths in canvas pixels, an even count;
            ``()`` is solid (the default). The rasterizer draws every stroke solid.
        dash_offsets: (S,) stroke-dashoffset in canvas pixels (default 0).
        fill_rules: (S,) str, each stroke's :data:`FILL_RULES` keyword (default nonzero).
        group_names: the names of the sketch's groups (objects of a scene), each safe to write
            into an output (:mod:`livesketch.groups`) and distinct; ``()`` is an ungrouped sketch.
        stroke_groups: (S,) int, each stroke's index into ``group_names``, -1 for a stroke in no
            group (those form the group :meth:`rest_name`). A group's strokes are consecutive, so
            writing each group's paths inside its own ``<g>`` keeps the drawing order.

    The line styles default when not given, so a sketch built from points alone draws and exports
    round, solid and by the non-zero rule, and ungrouped.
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
    linecaps: np.ndarray | None = None
    linejoins: np.ndarray | None = None
    miter_limits: np.ndarray | None = None
    dashes: tuple[tuple[float, ...], ...] | None = None
    dash_offsets: np.ndarray | None = None
    fill_rules: np.ndarray | None = None
    group_names: tuple[str, ...] = ()
    stroke_groups: np.ndarray | None = None

    def __post_init__(self) -> None:
        """Fill in the line styles left out (round, solid, non-zero, in no group), one entry per stroke."""
        s = len(self.offsets) - 1
        defaults = {
            "linecaps": lambda: np.full(s, "round"),
            "linejoins": lambda: np.full(s, "round"),
            "miter_limits": lambda: np.full(s, 4.0),
            "dashes": lambda: ((),) * s,
            "dash_offsets": lambda: np.zeros(s),
            "fill_rules": lambda: np.full(s, "nonzero"),
            "stroke_groups": lambda: np.full(s, -1, dtype=np.int64),
        }
        for name, default in defaults.items():
            if getattr(self, name) is None:
                setattr(self, name, default())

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

        Each array is (3n + 1, 2) for an open stroke or (3n, 2) for a closed one. Raises
        SketchError (one line) for anything else, or a style or canvas out of range.
        """
        arrays = _stroke_arrays(strokes)
        s = len(arrays)
        closed_arr = _closed_flags(closed, s)
        width = checks.number(width, "width", 0, MAX_WIDTH, error=SketchError)
        rgb = _colour(color)
        opacity = checks.number(opacity, "opacity", 0, 1, error=SketchError)
        canvas = checks.whole(canvas, "canvas", 1, LIMITS.canvas, error=SketchError)
        sizes = [len(p) for p in arrays]
        sketch = cls(
            points=np.concatenate(arrays) if arrays else np.zeros((0, 2)),
            offsets=np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
            closed=closed_arr,
            widths=np.full(s, width),
            colors=np.tile(rgb, (s, 1)),
            opacities=np.full(s, opacity),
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

    @property
    def grouped(self) -> bool:
        """Whether the sketch has named groups."""
        return bool(self.group_names)

    @property
    def rest_name(self) -> str:
        """The name of the group of strokes in no group (``rest`` unless a group has it)."""
        return groups.rest_name(self.group_names)

    def groups(self) -> list[tuple[str, np.ndarray]]:
        """(name, stroke indices) of every group in drawing order of its first stroke, the strokes
        in no group last as :attr:`rest_name` (when there are any); ``[]`` for an ungrouped sketch."""
        if not self.grouped:
            return []
        out = [(name, np.flatnonzero(self.stroke_groups == g)) for g, name in enumerate(self.group_names)]
        out.sort(key=lambda item: int(item[1][0]))
        rest = np.flatnonzero(self.stroke_groups < 0)
        if len(rest):
            out.append((self.rest_name, rest))
        return out

    def point_index(self, strokes: np.ndarray) -> np.ndarray:
        """The indices into ``points`` of the control points of ``strokes`` (stroke indices), in order."""
        parts = [np.arange(self.offsets[s], self.offsets[s + 1]) for s in np.asarray(strokes, dtype=np.int64)]
        return np.concatenate(parts).astype(np.int64) if parts else np.zeros(0, dtype=np.int64)

    def subsketch(self, strokes: np.ndarray) -> Sketch:
        """The sketch of ``strokes`` only (stroke indices, in order), ungrouped, same canvas and viewBox."""
        idx = np.asarray(strokes, dtype=np.int64)
        sizes = np.diff(self.offsets)[idx]
        return replace(
            self,
            points=self.points[self.point_index(idx)],
            offsets=np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
            closed=self.closed[idx],
            widths=self.widths[idx],
            colors=self.colors[idx],
            opacities=self.opacities[idx],
            fills=self.fills[idx],
            fill_opacities=self.fill_opacities[idx],
            warnings=list(self.warnings),
            linecaps=self.linecaps[idx],
            linejoins=self.linejoins[idx],
            miter_limits=self.miter_limits[idx],
            dashes=tuple(self.dashes[int(s)] for s in idx),
            dash_offsets=self.dash_offsets[idx],
            fill_rules=self.fill_rules[idx],
            group_names=(),
            stroke_groups=None,
        )

    def with_groups(self, names: list[str], assignment: np.ndarray) -> Sketch:
        """This sketch grouped: stroke ``s`` in group ``names[assignment[s]]`` (-1: in none).

        Names are sanitised and made distinct (:mod:`livesketch.groups`). Strokes are reordered,
        stably, so each group's strokes are consecutive (groups in the order of their first
        stroke, the ungrouped strokes where they were relative to each other, after the groups);
        ``names == []`` ungroups. Raises SketchError for an assignment that is not one index per stroke.
        """
        assignment = np.asarray(assignment)
        if (
            assignment.shape != (self.num_strokes,)
            or not np.issubdtype(assignment.dtype, np.integer)
            or (len(assignment) and (assignment.min() < -1 or assignment.max() >= len(names)))
        ):
            raise SketchError(f"the group assignment must be one index from -1 to {len(names) - 1} per stroke")
        if len(names) > LIMITS.groups:
            raise SketchError(f"a sketch has at most {LIMITS.groups} groups, not {len(names)}; merge some")
        if not names:
            return replace(self, warnings=list(self.warnings), group_names=(), stroke_groups=None)
        first = {int(g): k for k, g in reversed(list(enumerate(assignment.tolist())))}
        used = sorted((g for g in first if g >= 0), key=first.get)
        rank = {g: r for r, g in enumerate(used)}
        key = np.array([rank.get(int(g), len(used)) for g in assignment])
        order = np.argsort(key, kind="stable")
        out = self.subsketch(order)
        safe = groups.unique([groups.sanitise(names[g]) for g in used])
        out.group_names = tuple(safe)
        out.stroke_groups = np.array([rank.get(int(g), -1) for g in assignment[order]], dtype=np.int64)
        out.validate()
        return out

    def with_points(self, points: np.ndarray) -> Sketch:
        """A copy of this sketch whose control points are ``points`` (N, 2), finite numbers."""
        try:
            points = np.asarray(points, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):  # text, None in a list, ragged lists
            raise SketchError(f"points must be numbers of shape {self.points.shape}") from None
        if points.shape != self.points.shape:
            raise SketchError(f"points must have shape {self.points.shape}, got {points.shape}")
        if not np.all(np.isfinite(points)):
            raise SketchError("points must be finite")
        return replace(self, points=points, warnings=list(self.warnings))

    def validate(self) -> None:
        """Check the arrays agree with each other; raise SketchError (one line) naming the first mismatch."""
        s = self.num_strokes
        if self.points.ndim != 2 or self.points.shape[1] != 2:
            raise SketchError("points must be (N, 2)")
        if self.offsets[0] != 0 or self.offsets[-1] != len(self.points) or np.any(np.diff(self.offsets) < 1):
            raise SketchError("offsets must rise from 0 to N")
        for name in ("closed", "widths", "opacities", "fill_opacities", "miter_limits", "dashes", "dash_offsets"):
            if len(getattr(self, name)) != s:
                raise SketchError(f"{name} must have one entry per stroke")
        for name, allowed in (("linecaps", LINECAPS), ("linejoins", LINEJOINS), ("fill_rules", FILL_RULES)):
            values = getattr(self, name)
            if len(values) != s or not all(str(v) in allowed for v in values):
                raise SketchError(f"{name} must be one of {allowed} per stroke")
        if any(len(d) % 2 or not all(np.isfinite(v) and v >= 0 for v in d) for d in self.dashes):
            raise SketchError("dashes must be an even count of finite lengths >= 0 per stroke")
        for name in ("colors", "fills"):
            if getattr(self, name).shape != (s, 3):
                raise SketchError(f"{name} must be (S, 3)")
        counts = np.diff(self.offsets)
        bad = np.where(self.closed, counts % 3 != 0, counts % 3 != 1)
        if np.any(bad):
            raise SketchError(f"stroke {int(np.argmax(bad))} has a point count that is not a whole number of segments")
        if not np.all(np.isfinite(self.points)):
            raise SketchError("points must be finite")
        self._validate_groups()

    def _validate_groups(self) -> None:
        """Group names safe, distinct and at most ``LIMITS.groups``; one index per stroke; every
        group non-empty and its strokes consecutive."""
        names, g = self.group_names, np.asarray(self.stroke_groups)
        if not isinstance(names, tuple) or not all(groups.is_safe(n) for n in names) or len(set(names)) < len(names):
            raise SketchError(
                "group_names must be distinct safe names (letters, digits, _ and -); see livesketch.groups"
            )
        if len(names) > LIMITS.groups:
            raise SketchError(f"a sketch has at most {LIMITS.groups} groups, not {len(names)}; merge some")
        if g.shape != (self.num_strokes,) or not np.issubdtype(g.dtype, np.integer):
            raise SketchError("stroke_groups must have one group index per stroke")
        if len(g) and (g.min() < -1 or g.max() >= len(names)):
            raise SketchError(f"stroke_groups must be indices from -1 to {len(names) - 1}")
        for k in range(len(names)):
            where = np.flatnonzero(g == k)
            if len(where) == 0 or where[-1] - where[0] + 1 != len(where):
                raise SketchError(f"group {k} must have at least one stroke, all of them consecutive")


def _stroke_arrays(strokes: object) -> list[np.ndarray]:
    """Each stroke's points as an (n, 2) float array (:meth:`Sketch.from_strokes`)."""
    if not isinstance(strokes, (list, tuple)):
        raise SketchError(f"strokes must be a list of (n, 2) point arrays, not {checks.shown(strokes)}")
    arrays = []
    for points in strokes:
        try:
            array = np.asarray(points, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):  # text, None in a list, ragged lists
            array = None
        if array is None or array.size == 0 or array.size % 2:
            raise SketchError("each stroke must be an (n, 2) array of point coordinates")
        arrays.append(array.reshape(-1, 2))
    return arrays


def _closed_flags(closed: object, count: int) -> np.ndarray:
    """``closed`` as (S,) bools, one per stroke; None means every stroke is open."""
    if closed is None:
        return np.zeros(count, dtype=bool)
    if not isinstance(closed, (list, tuple, np.ndarray)) or len(closed) != count:
        raise SketchError(f"closed must be one True or False per stroke ({count}), or None")
    if not all(isinstance(flag, (bool, np.bool_)) for flag in closed):
        raise SketchError("closed must hold True or False for each stroke")
    return np.asarray(closed, dtype=bool)


def _colour(color: object) -> np.ndarray:
    """``color`` as three numbers in [0, 1] (RGB)."""
    if not isinstance(color, (list, tuple, np.ndarray)) or len(color) != 3:
        raise SketchError(f"color must be three numbers from 0 to 1 (RGB), not {checks.shown(color)}")
    return np.array([checks.number(c, "each channel of color", 0, 1, error=SketchError) for c in color])
