"""SVG geometry to cubic Bezier subpaths: path data (every command) and the basic shapes.

Every subpath becomes a list of complex control points ``[p0, c1, c2, p1, c1, c2, p2, ...]``
(an open subpath of ``n`` cubics has ``3n + 1`` points). Lines and quadratics are written as cubics
exactly; elliptical arcs are parameterised by svgpathtools and split into enough cubics that the
approximation stays within :data:`ARC_TOLERANCE` canvas pixels. A closed subpath drops its final
point (equal to its first), matching :class:`livesketch.sketch.Sketch`'s closed layout.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from svgpathtools import Arc

from livesketch.errors import SketchError

# Arcs are split until the cubic approximation is this close, in canvas pixels (the issue asks
# for 0.05 px; the margin covers the bound's looseness and later rounding).
ARC_TOLERANCE = 0.01
MAX_ARC_PIECES = 1024
# A path with more segments than this is not a sketch; refusing it keeps the loader fast.
MAX_SEGMENTS = 200_000

_TOKENS = re.compile(r"[MmZzLlHhVvCcSsQqTtAa]|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[^\s,]")
_ARGS_LETTERS = frozenset("MmZzLlHhVvCcSsQqTtAa")


@dataclass
class Subpath:
    """One subpath: complex control points and whether it was closed."""

    points: list[complex]
    closed: bool


@dataclass
class PathBuilder:
    """Accumulates cubic subpaths; ``tol_scale`` is canvas pixels per local unit (for arcs)."""

    tol_scale: float = 1.0
    subpaths: list[Subpath] = field(default_factory=list)
    segments: int = 0
    _points: list[complex] | None = None
    _start: complex = 0j

    def move(self, p: complex) -> None:
        """Start a new subpath at ``p``."""
        self._flush(closed=False)
        self._points = [p]
        self._start = p

    @property
    def current(self) -> complex:
        """The current point (the start of the last subpath after a close)."""
        return self._points[-1] if self._points else self._start

    def _ensure_open(self) -> None:
        # A drawing command right after Z starts a new subpath at the closed one's start.
        if self._points is None:
            self._points = [self._start]

    def cubic(self, c1: complex, c2: complex, end: complex) -> None:
        """Append a cubic segment from the current point."""
        self._ensure_open()
        self._points.extend((c1, c2, end))
        self.segments += 1
        if self.segments > MAX_SEGMENTS:
            raise SketchError(f"the SVG has more than {MAX_SEGMENTS} path segments; simplify the drawing")

    def line(self, end: complex) -> None:
        """Append a straight line as the exactly equivalent cubic."""
        p0 = self.current
        self.cubic(p0 + (end - p0) / 3.0, p0 + (end - p0) * (2.0 / 3.0), end)

    def quad(self, ctrl: complex, end: complex) -> None:
        """Append a quadratic as its exact cubic elevation."""
        p0 = self.current
        self.cubic(p0 + (ctrl - p0) * (2.0 / 3.0), end + (ctrl - end) * (2.0 / 3.0), end)

    def arc(self, radius: complex, rotation: float, large: bool, sweep: bool, end: complex) -> None:
        """Append an SVG elliptical arc (endpoint form) as cubics within the tolerance."""
        p0 = self.current
        if p0 == end:
            return  # the SVG spec omits an arc whose ends coincide
        rx, ry = abs(radius.real), abs(radius.imag)
        if rx == 0 or ry == 0:
            self.line(end)
            return
        arc = Arc(p0, complex(rx, ry), rotation, large, sweep, end)
        sweep_angle = abs(math.radians(arc.delta))
        extent = max(arc.radius.real, arc.radius.imag) * self.tol_scale
        pieces = max(1, math.ceil(sweep_angle / (math.pi / 2)))
        while pieces < MAX_ARC_PIECES and extent * _unit_arc_error(sweep_angle / pieces) > ARC_TOLERANCE:
            pieces *= 2
        for piece in arc.as_cubic_curves(min(pieces, MAX_ARC_PIECES)):
            self.cubic(piece.control1, piece.control2, piece.end)

    def close(self) -> None:
        """Close the current subpath (a closing line is added unless it would have zero length)."""
        if self._points is None:
            return
        if self.current != self._start:
            self.line(self._start)
        self._flush(closed=True)

    def finish(self) -> list[Subpath]:
        """End the last subpath and return them all."""
        self._flush(closed=False)
        return self.subpaths

    def _flush(self, closed: bool) -> None:
        pts = self._points
        self._points = None
        if pts is None or len(pts) < 4:
            return  # a lone moveto draws nothing
        if closed:
            pts = pts[:-1]  # the last point is the first one again
        self.subpaths.append(Subpath(pts, closed))


@lru_cache(maxsize=4096)  # shapes repeat the same few piece angles (ellipses: quarter turns)
def _unit_arc_error(angle: float) -> float:
    """Largest radial error of svgpathtools' cubic for a unit-circle arc of ``angle`` radians."""
    alpha = math.sin(angle) * (math.sqrt(4 + 3 * math.tan(angle / 2) ** 2) - 1) / 3
    t = np.linspace(0.0, 1.0, 33)[:, None]
    p0 = np.array([1.0, 0.0])
    p3 = np.array([math.cos(angle), math.sin(angle)])
    p1 = p0 + alpha * np.array([0.0, 1.0])
    p2 = p3 - alpha * np.array([-math.sin(angle), math.cos(angle)])
    curve = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * p3
    return float(np.max(np.abs(np.hypot(curve[:, 0], curve[:, 1]) - 1.0)))


class _PathDataError(Exception):
    """Path data stops being valid here; what came before is kept (as browsers do)."""


def parse_path_data(d: str, builder: PathBuilder) -> bool:
    """Feed SVG path data into ``builder``; return False when an error cut the data short."""
    tokens = _TOKENS.findall(d)
    pos = 0
    count = len(tokens)

    def number() -> float:
        nonlocal pos
        if pos >= count:
            raise _PathDataError
        tok = tokens[pos]
        if not (tok[0].isdigit() or tok[0] in "+-."):
            raise _PathDataError
        try:
            value = float(tok)
        except ValueError:  # a lone sign or dot ("L - 5"), or what a split flag left ("1.")
            raise _PathDataError from None
        pos += 1
        if not math.isfinite(value):
            raise SketchError("the SVG has a path coordinate too large to be a number; fix the path data")
        return value

    def flag() -> bool:
        # Arc flags are single characters and may run into the next number ("0110 0").
        nonlocal pos
        if pos >= count or tokens[pos][0] not in "01":
            raise _PathDataError
        tok = tokens[pos]
        if len(tok) > 1:
            tokens[pos] = tok[1:]
        else:
            pos += 1
        return tok[0] == "1"

    def point(relative: bool, origin: complex) -> complex:
        x = number()
        y = number()
        return complex(x, y) + origin if relative else complex(x, y)

    prev = ""  # the previous segment command, for S and T reflections
    last_ctrl = 0j
    started = False
    try:
        while pos < count:
            tok = tokens[pos]
            if tok not in _ARGS_LETTERS:
                raise _PathDataError
            pos += 1
            cmd = tok.upper()
            rel = tok != cmd
            if not started and cmd != "M":
                raise _PathDataError  # path data must begin with a moveto
            started = True
            first = True
            while first or (cmd != "Z" and pos < count and tokens[pos] not in _ARGS_LETTERS):
                first = False
                cur = builder.current
                if cmd == "M":
                    builder.move(point(rel, cur))
                    cmd = "L"  # further coordinate pairs are implicit linetos
                    prev = ""
                    continue
                if cmd == "Z":
                    builder.close()
                    prev = ""
                    continue
                if cmd == "L":
                    builder.line(point(rel, cur))
                elif cmd == "H":
                    x = number()
                    builder.line(complex(x + cur.real if rel else x, cur.imag))
                elif cmd == "V":
                    y = number()
                    builder.line(complex(cur.real, y + cur.imag if rel else y))
                elif cmd == "C":
                    c1, c2, end = point(rel, cur), point(rel, cur), point(rel, cur)
                    builder.cubic(c1, c2, end)
                    last_ctrl = c2
                elif cmd == "S":
                    c1 = 2 * cur - last_ctrl if prev in ("C", "S") else cur
                    c2, end = point(rel, cur), point(rel, cur)
                    builder.cubic(c1, c2, end)
                    last_ctrl = c2
                elif cmd == "Q":
                    ctrl, end = point(rel, cur), point(rel, cur)
                    builder.quad(ctrl, end)
                    last_ctrl = ctrl
                elif cmd == "T":
                    ctrl = 2 * cur - last_ctrl if prev in ("Q", "T") else cur
                    builder.quad(ctrl, point(rel, cur))
                    last_ctrl = ctrl
                elif cmd == "A":
                    rx, ry, rot = number(), number(), number()
                    large, sweep = flag(), flag()
                    builder.arc(complex(rx, ry), rot, large, sweep, point(rel, cur))
                prev = cmd
    except _PathDataError:
        return False
    return True


def polyline(builder: PathBuilder, points: list[complex], closed: bool) -> None:
    """A polyline or polygon: straight segments through ``points``."""
    if len(points) < 2:
        return
    builder.move(points[0])
    for p in points[1:]:
        builder.line(p)
    if closed:
        builder.close()
    builder.finish()


def ellipse(builder: PathBuilder, cx: float, cy: float, rx: float, ry: float) -> None:
    """A closed ellipse drawn clockwise from its rightmost point, as four quarter arcs."""
    r = complex(rx, ry)
    builder.move(complex(cx + rx, cy))
    for end in (complex(cx, cy + ry), complex(cx - rx, cy), complex(cx, cy - ry), complex(cx + rx, cy)):
        builder.arc(r, 0.0, False, True, end)
    builder.close()
    builder.finish()


def rect(builder: PathBuilder, x: float, y: float, w: float, h: float, rx: float, ry: float) -> None:
    """A closed rectangle, with elliptical corners when ``rx``/``ry`` are positive."""
    if rx <= 0 or ry <= 0:
        rx = ry = 0.0
    r = complex(rx, ry)
    builder.move(complex(x + rx, y))
    # Straight sides vanish when the corners meet; skipping them avoids zero-length segments.
    corners = (
        (complex(x + w - rx, y), complex(x + w, y + ry)),
        (complex(x + w, y + h - ry), complex(x + w - rx, y + h)),
        (complex(x + rx, y + h), complex(x, y + h - ry)),
        (complex(x, y + ry), complex(x + rx, y)),
    )
    for side_end, corner_end in corners:
        if side_end != builder.current:
            builder.line(side_end)
        if rx > 0 and ry > 0:
            builder.arc(r, 0.0, False, True, corner_end)
    builder.close()
    builder.finish()
