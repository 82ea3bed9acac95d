"""SVG geometry to cubic Bezier subpaths: path data (every command) and the basic shapes.

Every subpath becomes a list of complex control points ``[p0, c1, c2, p1, c1, c2, p2, ...]``
(an open subpath of ``n`` cubics has ``3n + 1`` points). Lines and quadratics are written as cubics
exactly; an elliptical arc is brought to centre form (SVG 1.1 appendix F.6.5, radii scaled up
when too small, F.6.6) and split into enough pieces that the cubic of each piece (Maisonobe's,
as svgpathtools draws it: control arms ``sin(a) (sqrt(4 + 3 tan^2(a / 2)) - 1) / 3`` times the
tangents, for a piece of ``a`` radians) stays within :data:`ARC_TOLERANCE` canvas pixels.
The centre form is a few scalar operations per arc; the pieces' control points of a whole subpath
are computed in one numpy batch when the subpath ends (arcs are most of the work of circles and
of arc-heavy drawings). A closed subpath drops its final point (equal to its first), matching
:class:`livesketch.sketch.Sketch`'s closed layout.
"""

from __future__ import annotations

import cmath
import math
import re
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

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
    _arcs: list[tuple] = field(default_factory=list)  # arcs of the current subpath, filled in at its end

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
        self.extend([c1, c2, end])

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
        phi = math.radians(rotation % 360.0)
        turn = complex(math.cos(phi), math.sin(phi))
        half = (p0 - end) / 2 / turn  # the start in the ellipse's own axes, from the chord's middle
        scale = math.hypot(half.real / rx, half.imag / ry) if rx > 0 and ry > 0 else math.inf
        if not 1e-9 < scale < math.inf:
            # Zero radii (the spec's straight line), radii beyond float range, or radii so large
            # that the arc bulges less than a billionth of its chord: a straight line.
            self.line(end)
            return
        if scale > 1:  # radii too small to reach: scaled up until the arc is a half ellipse
            rx, ry, scale = rx * scale, ry * scale, 1.0
        coef = math.sqrt(max(0.0, 1 / (scale * scale) - 1)) * (-1 if large == sweep else 1)
        centre_own = complex(coef * rx * half.imag / ry, -coef * ry * half.real / rx)
        centre = turn * centre_own + (p0 + end) / 2
        start = math.atan2((half.imag - centre_own.imag) / ry, (half.real - centre_own.real) / rx)
        stop = math.atan2((-half.imag - centre_own.imag) / ry, (-half.real - centre_own.real) / rx)
        delta = stop - start
        if sweep and delta < 0:
            delta += 2 * math.pi
        elif not sweep and delta > 0:
            delta -= 2 * math.pi
        if not (math.isfinite(delta) and math.isfinite(rx * ry) and cmath.isfinite(centre)):
            self.line(end)  # ends or radii beyond float range: the loader refuses the points later
            return
        self.elliptic(centre, rx, ry, turn, start, delta, end)

    def elliptic(
        self, centre: complex, rx: float, ry: float, turn: complex, start: float, delta: float, end: complex
    ) -> None:
        """Append the arc ``centre + turn * (rx cos t + i ry sin t)``, t from ``start`` by ``delta``.

        Its control points are filled in when the subpath ends; ``end`` is its exact last point.
        """
        pieces = self.arc_pieces(max(rx, ry), delta)
        self._ensure_open()
        self._arcs.append((len(self._points), pieces, centre, rx, ry, turn, start, delta))
        self.extend([0j] * (3 * pieces - 1) + [end])

    def arc_pieces(self, radius: float, delta: float) -> int:
        """Pieces an arc of ``delta`` radians on an ellipse of largest radius ``radius`` needs."""
        extent = radius * self.tol_scale
        pieces = max(1, math.ceil(abs(delta) / (math.pi / 2) - 1e-12))
        while pieces < MAX_ARC_PIECES and extent * _unit_arc_error(abs(delta) / pieces) > ARC_TOLERANCE:
            pieces *= 2
        return min(pieces, MAX_ARC_PIECES)

    def extend(self, points: list[complex]) -> None:
        """Append cubics given as their control points ``[c1, c2, end, c1, c2, end, ...]``."""
        self._ensure_open()
        self._points.extend(points)
        self.segments += len(points) // 3
        if self.segments > MAX_SEGMENTS:
            raise SketchError(f"the SVG has more than {MAX_SEGMENTS} path segments; simplify the drawing")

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
        if self._arcs:
            _fill_arcs(pts, self._arcs)
            self._arcs = []
        if pts is None or len(pts) < 4:
            return  # a lone moveto draws nothing
        if closed:
            pts = pts[:-1]  # the last point is the first one again
        self.subpaths.append(Subpath(pts, closed))


def _fill_arcs(points: list[complex], arcs: list[tuple]) -> None:
    """Write the control points of every piece of ``arcs`` into their places in ``points``."""
    at, pieces, centre, rx, ry, turn, start, delta = (np.array(c) for c in zip(*arcs))
    arc = np.repeat(np.arange(len(arcs)), pieces)
    j = np.arange(len(arc)) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    step = (delta / pieces)[arc]
    t0 = start[arc] + step * j
    t1 = t0 + step
    arm = np.sin(step) * (np.sqrt(4 + 3 * np.tan(step / 2) ** 2) - 1) / 3
    c, k, a, b = centre[arc], turn[arc], rx[arc], ry[arc]

    def on(t):  # point and tangent (d/dt) of the ellipse at t
        cos, sin = np.cos(t), np.sin(t)
        return c + k * (a * cos + 1j * b * sin), k * (-a * sin + 1j * b * cos)

    p0, d0 = on(t0)
    p1, d1 = on(t1)
    out = np.stack([p0 + arm * d0, p1 - arm * d1, p1], axis=1).reshape(-1).tolist()
    first = 0
    for where, n in zip(at.tolist(), pieces.tolist()):
        points[where : where + 3 * n - 1] = out[first : first + 3 * n - 1]
        first += 3 * n


@lru_cache(maxsize=4096)
def _grid_arc_error(steps: int) -> float:
    """Largest radial error of the cubic for a unit-circle arc of ``steps / 1024`` radians."""
    angle = steps / 1024
    arm = math.sin(angle) * (math.sqrt(4 + 3 * math.tan(angle / 2) ** 2) - 1) / 3
    t = np.linspace(0.0, 1.0, 65)[:, None]
    p0 = np.array([1.0, 0.0])
    p3 = np.array([math.cos(angle), math.sin(angle)])
    p1 = p0 + arm * np.array([0.0, 1.0])
    p2 = p3 - arm * np.array([-math.sin(angle), math.cos(angle)])
    curve = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * p3
    return float(np.max(np.abs(np.hypot(curve[:, 0], curve[:, 1]) - 1.0)))


def _unit_arc_error(angle: float) -> float:
    """A bound on the radial error of a unit-circle arc of ``angle`` <= pi / 2 radians: the error
    grows with the angle, so the error at the angle rounded up to a 1/1024 grid bounds it (and
    the few grid angles are computed once)."""
    return _grid_arc_error(math.ceil(angle * 1024))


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


@lru_cache(maxsize=64)
def _unit_circle(pieces: int) -> tuple[complex, ...]:
    """Control points of the unit circle from (1, 0), clockwise on screen, ``pieces`` per quarter;
    the quarter ends are exact, so the last point is the first."""
    points, arcs = [1 + 0j], []
    for quarter, end in enumerate((1j, -1 + 0j, -1j, 1 + 0j)):
        arcs.append((len(points), pieces, 0j, 1.0, 1.0, 1 + 0j, quarter * math.pi / 2, math.pi / 2))
        points += [0j] * (3 * pieces - 1) + [end]
    _fill_arcs(points, arcs)
    return tuple(points[1:])


def ellipse(builder: PathBuilder, cx: float, cy: float, rx: float, ry: float) -> None:
    """A closed ellipse drawn clockwise from its rightmost point, as four quarter arcs (the unit
    circle's cubics, scaled: an axis-aligned ellipse needs no centre form)."""
    unit = _unit_circle(builder.arc_pieces(max(rx, ry), math.pi / 2))
    builder.move(complex(cx + rx, cy))
    builder.extend([complex(cx + rx * u.real, cy + ry * u.imag) for u in unit])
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
