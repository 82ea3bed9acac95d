"""Read a user's SVG into a :class:`~livesketch.sketch.Sketch`, safely.

Parsing is hardened (no DTD, no entities, no network, DOCTYPE rejected, byte and element caps).
The tree is then walked with the SVG cascade; every drawable element becomes cubic strokes in the
root user space, which is mapped onto the square working canvas: the user's viewBox is scaled
uniformly to fit the canvas and centred. The mapping (and the document's size and
preserveAspectRatio) is kept in ``Sketch.viewbox`` so exports return to the user's coordinates
and the browser lays them out exactly as the source. Only numbers leave this module.
"""

from __future__ import annotations

import io
import math
import os
import re
from collections import Counter
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from lxml import etree
from svgpathtools.parser import parse_transform

from livesketch import checks, groups
from livesketch.errors import SketchError
from livesketch.limits import LIMITS
from livesketch.sketch import DEFAULT_CANVAS, Sketch, ViewBox
from livesketch.svg import clip
from livesketch.svg.budget import Deadline
from livesketch.svg.css import StyleSheet
from livesketch.svg.path import PathBuilder, Subpath, ellipse, parse_path_data, polyline, rect
from livesketch.svg.style import Style, cascade, parse_length, parse_numbers
from livesketch.svg.viewbox import parse_preserve_aspect_ratio, viewbox_matrix

SVG_NS = "http://www.w3.org/2000/svg"
MAX_COORDINATE = 1e6  # user units after transforms; beyond this a file is broken or hostile
MIN_EXTENT = 1e-6  # the smallest width, height or viewBox size in user units
_DOCTYPE = re.compile(rb"<!\s*(DOCTYPE|ENTITY)", re.I)
_SHAPES = frozenset(("path", "line", "polyline", "polygon", "rect", "circle", "ellipse"))
_GROUPS = frozenset(("g", "a", "switch"))
INKSCAPE_LABEL = "{http://www.inkscape.org/namespaces/inkscape}label"
#: the warning when a file has more top-level groups than a sketch keeps
TOO_MANY_GROUPS = (
    f"the SVG has more than {LIMITS.groups} named top-level groups; "
    "it was loaded ungrouped (merge groups to animate them separately)"
)
RENAMED_GROUPS = "renamed {n} group(s) whose name was not a plain distinct name (letters, digits, _ and -)"
# Elements that are skipped, and the (fixed) warning each kind earns; nothing from the file is echoed.
_IGNORED = {
    "text": "ignored {n} text element(s); convert text to paths to animate it",
    "image": "ignored {n} image(s); only vector shapes are animated",
    "script": "removed {n} script(s)",
    "foreignObject": "removed {n} embedded HTML block(s) (foreign objects)",
    "use": "ignored {n} <use> reference(s); expand them into paths to animate them",
    "defs": "ignored {n} definition block(s) (<defs>, <symbol>, gradients, markers, ...)",
    "title": "ignored {n} title, description or metadata element(s)",
    "animate": "ignored {n} animation element(s) of the input",
    "other": "ignored {n} unsupported SVG element(s)",
    "foreign": "ignored {n} element(s) from other XML namespaces (editor data)",
}
# Line styles the exports keep but the rasterizer (previews, scoring, GIF, MP4) cannot draw: one fixed warning each.
CAPS_DRAWN_ROUND = (
    "butt and square line caps are drawn round in previews, scoring, GIF and MP4; the SVG and Lottie exports keep them"
)
JOINS_DRAWN_ROUND = (
    "miter and bevel line joins are drawn round in previews, scoring, GIF and MP4; the SVG and Lottie exports keep them"
)
DASHES_DRAWN_SOLID = (
    "dashed strokes are drawn solid in previews, scoring, GIF and MP4; the SVG and Lottie exports keep the dashes"
)
_IGNORED_KIND = {
    "text": "text",
    "tspan": "text",
    "textPath": "text",
    "image": "image",
    "script": "script",
    "foreignObject": "foreignObject",
    "use": "use",
    "defs": "defs",
    "symbol": "defs",
    "clipPath": "defs",
    "mask": "defs",
    "marker": "defs",
    "pattern": "defs",
    "linearGradient": "defs",
    "radialGradient": "defs",
    "filter": "defs",
    "title": "title",
    "desc": "title",
    "metadata": "title",
    "animate": "animate",
    "animateTransform": "animate",
    "animateMotion": "animate",
    "set": "animate",
}


def read_source(source: str | Path | bytes, max_bytes: int) -> bytes:
    """The raw bytes of ``source`` (SVG text when a str starts with ``<``, else a file path)."""
    too_big = (
        f"the SVG is larger than {max_bytes / 1e6:.1f} MB; simplify the drawing (fewer points or shapes) or split it"
    )
    if isinstance(source, (bytes, bytearray)):
        data = bytes(source)
    elif isinstance(source, str) and source.removeprefix("\ufeff").lstrip().startswith("<"):
        data = source.encode("utf-8")  # a byte-order mark stays in front, which lxml accepts
    else:
        path = Path(source)
        try:
            is_file = path.is_file()
        except (OSError, ValueError):  # a name too long for the OS or with a NUL: SVG text, not a path
            raise SketchError(
                "the source is neither SVG text starting with '<' nor an existing file; give SVG text or a path"
            ) from None
        if not is_file:
            raise SketchError(f"cannot read {str(path)!r}: no such file; give the path of an SVG file")
        try:
            if path.stat().st_size > max_bytes:
                raise SketchError(too_big)
            data = path.read_bytes()
        except OSError:
            raise SketchError(f"cannot read {str(path)!r}: the file is not readable; check its permissions") from None
    if len(data) > max_bytes:
        raise SketchError(too_big)
    return data


def parse_document(
    source: str | Path | bytes, *, max_bytes: int = 5_000_000, max_elements: int = 20_000
) -> etree._Element:
    """Parse ``source`` with the hardened parser and return its ``<svg>`` root element."""
    data = read_source(source, max_bytes)
    if not data.strip():
        raise SketchError("the SVG is empty; give a file with at least one path or shape")
    if _DOCTYPE.search(data):
        raise SketchError("the SVG has a DOCTYPE or ENTITY declaration, refused for safety; remove it and retry")
    events = etree.iterparse(
        io.BytesIO(data),
        events=("start",),
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        huge_tree=False,
        remove_comments=True,
        remove_pis=True,
    )
    count = 0
    root = None
    try:
        for _, element in events:
            count += 1
            if count > max_elements:
                raise SketchError(
                    f"the SVG has more than {max_elements} elements; "
                    "simplify the drawing (merge shapes, drop empty groups)"
                )
            if root is None:
                root = element
    except etree.XMLSyntaxError as exc:
        if any(e.type == etree.ErrorTypes.ERR_NO_MEMORY for e in exc.error_log):
            raise MemoryError("libxml2 ran out of memory") from None  # not the file's fault
        line = getattr(exc, "lineno", None)
        where = f" (line {int(line)})" if isinstance(line, int) else ""
        raise SketchError(f"the file is not well-formed XML{where}; export it again as plain SVG") from None
    if root is None:
        raise SketchError("the SVG is empty; give a file with at least one path or shape")
    if root.getroottree().docinfo.doctype:
        raise SketchError("the SVG has a DOCTYPE declaration, refused for safety; remove it and retry")
    if _name(root) != "svg":
        raise SketchError("the file is not an SVG (its root element is not <svg>); give an SVG file")
    return root


def _name(element: etree._Element) -> str | None:
    """The SVG local name of an element, or None for other namespaces and non-elements."""
    if not isinstance(element.tag, str):
        return None
    qname = etree.QName(element)
    if qname.namespace not in (None, SVG_NS):
        return None
    return qname.localname


def _linear_scales(matrix: np.ndarray) -> tuple[float, float]:
    """The largest singular value and sqrt(|det|) of a transform's linear part (2x2, closed form)."""
    a, b, c, d = float(matrix[0, 0]), float(matrix[0, 1]), float(matrix[1, 0]), float(matrix[1, 1])
    frob = a * a + b * b + c * c + d * d
    det = a * d - b * c
    sigma = math.sqrt(max(0.0, frob / 2 + math.sqrt(max(0.0, (frob / 2) ** 2 - det * det))))
    return sigma, math.sqrt(abs(det))


def _check_size(*values: float) -> None:
    if any(not math.isfinite(v) or abs(v) > MAX_COORDINATE for v in values):
        raise SketchError(f"the SVG's size or viewBox is beyond {MAX_COORDINATE:g} units; fix the <svg> attributes")


def _check_extent(*sizes: float) -> None:
    # Below this a drawing has no scale the canvas can represent (5e-324 / 256 is 0).
    if any(not size >= MIN_EXTENT for size in sizes):
        raise SketchError(
            f"the SVG's width, height or viewBox size is below {MIN_EXTENT:g} units; fix the <svg> attributes"
        )


def root_viewbox(root: etree._Element, canvas: int, warnings: Counter) -> ViewBox:
    """How the document's user space maps onto the canvas (see the module docstring)."""
    width = parse_length(root.get("width"))
    height = parse_length(root.get("height"))
    width = width if width is not None and width > 0 else None
    height = height if height is not None and height > 0 else None
    vb = parse_numbers(root.get("viewBox"))
    if vb is not None and len(vb) != 4:
        vb = None
    if vb is not None and (vb[2] <= 0 or vb[3] <= 0):
        raise SketchError("the SVG's viewBox has zero or negative size, so nothing is drawn; fix the viewBox")
    if vb is None:
        if width is None and height is None:
            warnings[f"the SVG sets no width, height or viewBox; assumed a {canvas} x {canvas} drawing"] += 1
        w = width or height or float(canvas)
        h = height or width or float(canvas)
        vb = [0.0, 0.0, w, h]
    if width is None and height is None:
        width, height = vb[2], vb[3]
    elif width is None:
        width = height * vb[2] / vb[3]
    elif height is None:
        height = width * vb[3] / vb[2]
    _check_size(*vb, width, height)
    _check_extent(vb[2], vb[3], width, height)
    scale = max(vb[2], vb[3]) / canvas  # user units per canvas pixel
    return ViewBox(
        x=vb[0],
        y=vb[1],
        width=vb[2],
        height=vb[3],
        doc_width=width,
        doc_height=height,
        scale=scale,
        offset_x=vb[0] + vb[2] / 2 - canvas / 2 * scale,
        offset_y=vb[1] + vb[3] / 2 - canvas / 2 * scale,
        preserve_aspect_ratio=parse_preserve_aspect_ratio(root.get("preserveAspectRatio")),
    )


@dataclass
class Stroke:
    """One stroke in canvas pixels with its style, plus its keyframes when animated."""

    points: np.ndarray
    closed: bool
    width: float
    color: tuple[float, float, float]
    opacity: float
    fill: tuple[float, float, float]
    fill_opacity: float
    keyframes: list[np.ndarray] | None = None
    linecap: str = "round"
    linejoin: str = "round"
    miter_limit: float = 4.0
    dashes: tuple[float, ...] = ()  # canvas pixels
    dash_offset: float = 0.0
    fill_rule: str = "nonzero"
    group: int = -1  # index into the reader's group names; -1: in no group


@dataclass
class Keyframes:
    """The timing of one path's SMIL ``<animate attributeName="d">`` (``dur`` is parsed later)."""

    dur: str | None
    calc_mode: str


class _Reader:
    """Walks the tree, cascading style and transforms, collecting strokes."""

    deadline = Deadline()  # read_strokes sets the document's

    def __init__(self, root: etree._Element, canvas: int, animated: bool) -> None:
        self.warnings: Counter = Counter()
        self.viewbox = root_viewbox(root, canvas, self.warnings)
        self.sheet = StyleSheet(root, self.warnings).by_element
        self.percent_base = math.hypot(self.viewbox.width, self.viewbox.height) / math.sqrt(2)
        self.animated = animated
        self.strokes: list[Stroke] = []
        self.timings: list[Keyframes] = []
        self.ignored: Counter = Counter()
        self.pending: list[tuple[Stroke, list[complex], np.ndarray]] = []
        self.group = -1  # the outermost named <g> being walked
        self.group_labels: list[str] = []

    def walk(self, element: etree._Element, matrix: np.ndarray, parent: Style) -> None:
        """Visit ``element`` and its children under the parent's transform and style."""
        self.deadline.check()
        name = _name(element)
        if name is None:
            if isinstance(element.tag, str):
                self.ignored["foreign"] += 1
            return
        if name == "style":
            return  # read up front by StyleSheet
        if name in _IGNORED_KIND:
            if not (name == "defs" and all(_name(child) == "style" for child in element)):  # <defs/> or sheets only
                self.ignored[_IGNORED_KIND[name]] += 1
            return
        if name not in _SHAPES and name not in _GROUPS and name != "svg":
            self.ignored["other"] += 1
            return
        style = cascade(parent, element.attrib, self.percent_base, self.warnings, self.sheet.get(element))
        if style is None:
            return  # display: none hides the element and everything in it
        if element.getparent() is not None:
            # Elements without a transform share their parent's matrix object, so their points
            # are transformed together in one batch (see resolve).
            if element.get("transform"):
                matrix = matrix @ self._transform(element)
            if name == "svg":
                matrix = matrix @ self._nested_viewport(element)
        if name in _SHAPES:
            self._shape(name, element, matrix, style)
            return
        label = element.get(INKSCAPE_LABEL) or element.get("id") if name == "g" and self.group < 0 else None
        if label is not None and label.strip() and element.getparent() is not None:
            # The outermost named <g> is a group (an object of a scene); everything in it belongs to it.
            self.group = len(self.group_labels)
            self.group_labels.append(label)
            try:
                for child in element:
                    self.walk(child, matrix, style)
            finally:
                self.group = -1
            return
        for child in element:
            self.walk(child, matrix, style)

    def group_names(self) -> tuple[list[str], np.ndarray]:
        """The groups that kept strokes (names sanitised and made distinct) and each stroke's
        index into them; none at all past ``LIMITS.groups`` (with a warning)."""
        used = sorted({s.group for s in self.strokes if s.group >= 0})
        if not used:
            return [], np.full(len(self.strokes), -1, dtype=np.int64)
        if len(used) > LIMITS.groups:
            self.warnings[TOO_MANY_GROUPS] += 1
            return [], np.full(len(self.strokes), -1, dtype=np.int64)
        raw = [self.group_labels[g] for g in used]
        names = groups.unique([groups.sanitise(label) for label in raw])
        renamed = sum(a != b for a, b in zip(raw, names))
        if renamed:
            self.warnings[RENAMED_GROUPS.format(n=renamed)] += 1
        rank = {g: k for k, g in enumerate(used)}
        return names, np.array([rank.get(s.group, -1) for s in self.strokes], dtype=np.int64)

    def _transform(self, element: etree._Element) -> np.ndarray:
        try:
            return parse_transform(element.get("transform"), strict=True)
        except (ValueError, TypeError):
            raise SketchError("an element has an invalid transform attribute; fix or remove it") from None

    def _nested_viewport(self, element: etree._Element) -> np.ndarray:
        x = parse_length(element.get("x")) or 0.0
        y = parse_length(element.get("y")) or 0.0
        move = np.array([[1.0, 0.0, x], [0.0, 1.0, y], [0.0, 0.0, 1.0]])
        vb = parse_numbers(element.get("viewBox"))
        if vb is None or len(vb) != 4 or vb[2] <= 0 or vb[3] <= 0:
            return move
        width = parse_length(element.get("width"), self.viewbox.width) or self.viewbox.width
        height = parse_length(element.get("height"), self.viewbox.height) or self.viewbox.height
        par = parse_preserve_aspect_ratio(element.get("preserveAspectRatio"))
        return move @ viewbox_matrix(tuple(vb), width, height, par)

    def _geometry(self, name: str, element: etree._Element, builder: PathBuilder) -> list[Subpath]:
        get = element.get

        def num(key: str) -> float:
            value = parse_length(get(key))
            return 0.0 if value is None else value

        if name == "path":
            if not parse_path_data(get("d") or "", builder):
                self.warnings["a path's data has an error; kept the part before it"] += 1
            return builder.finish()
        if name == "line":
            polyline(builder, [complex(num("x1"), num("y1")), complex(num("x2"), num("y2"))], closed=False)
        elif name in ("polyline", "polygon"):
            values = parse_numbers(get("points") or "") or []
            if len(values) % 2:
                values = values[:-1]  # an odd coordinate count drops the last, as browsers do
            pts = [complex(values[i], values[i + 1]) for i in range(0, len(values), 2)]
            polyline(builder, pts, closed=name == "polygon")
        elif name == "rect":
            w, h = num("width"), num("height")
            rx, ry = parse_length(get("rx")), parse_length(get("ry"))
            rx = ry if rx is None or rx < 0 else rx
            ry = rx if ry is None or ry < 0 else ry
            rx, ry = min(max(rx or 0.0, 0.0), w / 2), min(max(ry or 0.0, 0.0), h / 2)
            if w > 0 and h > 0:
                rect(builder, num("x"), num("y"), w, h, rx, ry)
        elif name == "circle":
            r = num("r")
            if r > 0:
                ellipse(builder, num("cx"), num("cy"), r, r)
        elif name == "ellipse":
            rx, ry = parse_length(get("rx")), parse_length(get("ry"))
            rx = ry if rx is None else rx
            ry = rx if ry is None else ry
            if rx and ry and rx > 0 and ry > 0:
                ellipse(builder, num("cx"), num("cy"), rx, ry)
        return builder.subpaths

    def _to_canvas(self, points: list[complex], matrix: np.ndarray) -> np.ndarray:
        pts = np.array(points, dtype=np.complex128)
        user = np.empty((len(pts), 2))
        user[:, 0] = matrix[0, 0] * pts.real + matrix[0, 1] * pts.imag + matrix[0, 2]
        user[:, 1] = matrix[1, 0] * pts.real + matrix[1, 1] * pts.imag + matrix[1, 2]
        if not np.all(np.isfinite(user)) or np.any(np.abs(user) > MAX_COORDINATE):
            raise SketchError(f"the SVG has coordinates beyond {MAX_COORDINATE:g} units; fix the drawing's numbers")
        vb = self.viewbox
        return (user - np.array([vb.offset_x, vb.offset_y])) / vb.scale

    def _shape(self, name: str, element: etree._Element, matrix: np.ndarray, style: Style) -> None:
        sigma, area = _linear_scales(matrix)
        tol_scale = sigma / self.viewbox.scale
        subpaths = self._geometry(name, element, PathBuilder(tol_scale=tol_scale))
        keyframes = self._keyframes(element, matrix, subpaths, tol_scale) if self.animated and name == "path" else None
        if not style.visible or not subpaths:
            return
        width = style.stroke_width * area / self.viewbox.scale
        opacity = style.stroke.alpha * style.stroke_opacity * style.opacity if style.stroke.rgb else 0.0
        opacity = opacity if width > 0 else 0.0
        fill_opacity = style.fill.alpha * style.fill_opacity * style.opacity if style.fill.rgb else 0.0
        if opacity <= 0 and fill_opacity <= 0:
            self.warnings["skipped {n} shape(s) that draw nothing (no stroke and no fill)"] += 1
            return
        if fill_opacity > 0 and len(subpaths) > 1:
            self.warnings["a filled path with several subpaths became separate filled strokes; holes are not kept"] += 1
        dashes, dash_offset = self._dashes(style, area, width) if opacity > 0 else ((), 0.0)
        if opacity > 0:
            self._warn_line_style(style, subpaths, dashes)
        for i, subpath in enumerate(subpaths):
            self.strokes.append(
                Stroke(
                    points=np.empty((0, 2)),  # filled in by _resolve, in batches
                    closed=subpath.closed,
                    width=width,
                    color=style.stroke.rgb or (0.0, 0.0, 0.0),
                    opacity=opacity,
                    fill=style.fill.rgb or (0.0, 0.0, 0.0),
                    fill_opacity=fill_opacity,
                    keyframes=None if keyframes is None else [frame[i] for frame in keyframes[0]],
                    linecap=style.linecap,
                    linejoin=style.linejoin,
                    miter_limit=style.miter_limit,
                    dashes=dashes,
                    dash_offset=dash_offset,
                    fill_rule=style.fill_rule,
                    group=self.group,
                )
            )
            self.pending.append((self.strokes[-1], subpath.points, matrix))
            if keyframes is not None:
                self.timings.append(keyframes[1])

    def _dashes(self, style: Style, area: float, width: float) -> tuple[tuple[float, ...], float]:
        """The dash pattern and offset of a drawn outline in canvas pixels, scaled as its ``width``
        (checked here too: a finite width times a transform's scale can overflow)."""
        dashes = tuple(d * area / self.viewbox.scale for d in style.dashes)
        offset = style.dash_offset * area / self.viewbox.scale
        if not all(math.isfinite(v) for v in (width, offset, *dashes)):
            raise SketchError("the SVG has a stroke width or dash too large to use; fix the file's stroke styles")
        return (dashes if any(dashes) else ()), offset

    def _warn_line_style(self, style: Style, subpaths: list[Subpath], dashes: tuple[float, ...]) -> None:
        """Say once per kind where the rasterizer draws a stroke otherwise than the exports write it."""
        if style.linecap != "round" and any(not subpath.closed for subpath in subpaths):
            self.warnings[CAPS_DRAWN_ROUND] += 1
        if style.linejoin != "round" and any(subpath.closed or len(subpath.points) > 4 for subpath in subpaths):
            self.warnings[JOINS_DRAWN_ROUND] += 1
        if dashes:
            self.warnings[DASHES_DRAWN_SOLID] += 1

    def resolve(self) -> None:
        """Map every collected stroke to canvas pixels, one batch per distinct transform."""
        groups: dict[int, list] = {}
        for item in self.pending:
            groups.setdefault(id(item[2]), []).append(item)
        for items in groups.values():
            flat = [p for _, points, _ in items for p in points]
            canvas = self._to_canvas(flat, items[0][2])
            start = 0
            for stroke, points, _ in items:
                stroke.points = canvas[start : start + len(points)]
                start += len(points)
        self.pending = []

    def _keyframes(
        self, element: etree._Element, matrix: np.ndarray, subpaths: list[Subpath], tol_scale: float
    ) -> tuple[list[list[np.ndarray]], Keyframes] | None:
        """The path's ``<animate attributeName="d">`` keyframes, each split like its ``d``."""
        for child in element:
            if _name(child) == "animate" and child.get("attributeName") == "d" and child.get("values"):
                values = [v for v in child.get("values").split(";") if v.strip()]
                frames = []
                for k, value in enumerate(values):
                    frame = PathBuilder(tol_scale=tol_scale)
                    parse_path_data(value, frame)
                    frame_subpaths = frame.finish()
                    if [(len(s.points), s.closed) for s in frame_subpaths] != [
                        (len(s.points), s.closed) for s in subpaths
                    ]:
                        raise SketchError(
                            f"keyframe {k} of an animated path has a different structure from its d; export it again"
                        )
                    frames.append([self._to_canvas(s.points, matrix) for s in frame_subpaths])
                calc = (child.get("calcMode") or "linear").strip().lower()
                return frames, Keyframes(child.get("dur"), "discrete" if calc == "discrete" else "linear")
        return None

    def warning_list(self) -> list[str]:
        """The collected warnings as fixed sentences with counts."""
        out = [_IGNORED[kind].format(n=n) for kind, n in sorted(self.ignored.items())]
        out += [text.format(n=n) if "{n}" in text else text for text, n in self.warnings.items()]
        return out


def visible_box(viewbox: ViewBox, canvas: int) -> clip.Box:
    """The canvas pixels the document's viewport shows: its viewBox under preserveAspectRatio."""
    vb = viewbox
    m = viewbox_matrix((vb.x, vb.y, vb.width, vb.height), vb.doc_width, vb.doc_height, vb.preserve_aspect_ratio)
    corners = np.array([[0.0, 0.0, 1.0], [vb.doc_width, vb.doc_height, 1.0]]) @ np.linalg.inv(m).T
    lo, hi = vb.to_canvas(corners[:, :2])
    return max(lo[0], 0.0), max(lo[1], 0.0), min(hi[0], float(canvas)), min(hi[1], float(canvas))


def clip_strokes(
    strokes: list[Stroke], box: clip.Box, warnings: Counter, deadline: Deadline | None = None
) -> list[Stroke]:
    """The strokes cut to what ``box`` shows (livesketch.svg.clip); warnings count what changed.

    A filled and stroked shape across the edge becomes its clipped fill and its outline's runs.
    ``deadline`` is checked before each stroke (a cut costs up to milliseconds per stroke).
    """
    out: list[Stroke] = []
    for stroke in strokes:
        if deadline is not None:
            deadline.check()
        margin = stroke.width / 2 + 1.0 if stroke.opacity > 0 else 0.0
        filled = stroke.fill_opacity > 0 and stroke.closed
        if not clip.crosses(stroke.points, box, margin if not filled else 0.0):
            out.append(stroke)
            continue
        fill = clip.clip_fill(stroke.points, box) if filled else None
        grown = (box[0] - margin, box[1] - margin, box[2] + margin, box[3] + margin)
        runs = clip.outline_runs(stroke.points, stroke.closed, grown) if stroke.opacity > 0 else []
        if runs and stroke.dashes:
            runs = None  # a cut would restart the dash pattern at every run: the dashed outline stays whole
        if runs is None and (not filled or fill is not None and np.array_equal(fill, stroke.points)):
            out.append(stroke)  # nothing drawn crosses the edge
            continue
        parts = [] if fill is None else [replace(stroke, points=fill, opacity=0.0)]
        if runs is None:  # the outline stays whole, only the fill was cut
            parts.append(replace(stroke, fill_opacity=0.0))
        else:
            parts += [replace(stroke, points=r, closed=False, fill_opacity=0.0) for r in runs]
        warnings[
            "cut {n} stroke(s) at the edge of the drawing"
            if parts
            else "dropped {n} stroke(s) lying wholly outside the drawing"
        ] += 1
        out += parts
    return out


def read_strokes(
    root: etree._Element,
    canvas: int,
    animated: bool = False,
    clip_edge: bool = True,
    time_budget_s: float | None = None,
) -> tuple[list[Stroke], ViewBox, list[str], list[Keyframes], list[str]]:
    """Walk a parsed document: its strokes (``Stroke.group`` indexing the group names), viewBox
    mapping, warnings, (optionally) keyframes and the group names (see :class:`Sketch`).

    Still sketches are clipped to what the document shows (``clip_edge``; see livesketch.svg.clip);
    an animation's keyframes move its strokes in and out of view, so they never are. Past
    ``time_budget_s`` seconds the walk and the cut stop with SketchError (livesketch.svg.budget).
    """
    reader = _Reader(root, canvas, animated)
    reader.deadline = deadline = Deadline(time_budget_s)
    # Hostile numbers overflow to inf or NaN on the way (huge radii, skewX(1e308)); every result
    # is checked for finiteness and range afterwards, so numpy's warnings would only be noise.
    with np.errstate(all="ignore"):
        reader.walk(root, np.identity(3), Style())
        reader.resolve()
        if clip_edge and not animated:
            box = visible_box(reader.viewbox, canvas)
            reader.strokes = clip_strokes(reader.strokes, box, reader.warnings, deadline)
    if not reader.strokes:
        raise SketchError("the SVG has no visible paths or shapes to animate; draw at least one stroke")
    names, assignment = reader.group_names()
    for stroke, g in zip(reader.strokes, assignment.tolist()):
        stroke.group = g
    return reader.strokes, reader.viewbox, reader.warning_list(), reader.timings, names


def sketch_from_strokes(
    strokes: list[Stroke], viewbox: ViewBox, warnings: list[str], canvas: int, group_names: list[str] = ()
) -> Sketch:
    """Assemble collected strokes (grouped by ``Stroke.group`` into ``group_names``) into a :class:`Sketch`."""
    sizes = [len(s.points) for s in strokes]
    sketch = Sketch(
        points=np.concatenate([s.points for s in strokes]).astype(np.float64),
        offsets=np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
        closed=np.array([s.closed for s in strokes], dtype=bool),
        widths=np.array([s.width for s in strokes], dtype=np.float64),
        colors=np.array([s.color for s in strokes], dtype=np.float64),
        opacities=np.array([s.opacity for s in strokes], dtype=np.float64),
        fills=np.array([s.fill for s in strokes], dtype=np.float64),
        fill_opacities=np.array([s.fill_opacity for s in strokes], dtype=np.float64),
        canvas=canvas,
        viewbox=viewbox,
        warnings=list(warnings),
        linecaps=np.array([s.linecap for s in strokes]),
        linejoins=np.array([s.linejoin for s in strokes]),
        miter_limits=np.array([s.miter_limit for s in strokes], dtype=np.float64),
        dashes=tuple(s.dashes for s in strokes),
        dash_offsets=np.array([s.dash_offset for s in strokes], dtype=np.float64),
        fill_rules=np.array([s.fill_rule for s in strokes]),
        group_names=tuple(group_names),
        stroke_groups=np.array([s.group for s in strokes], dtype=np.int64),
    )
    sketch.validate()
    return sketch


def check_load_arguments(source: object, canvas: object, max_bytes: object, max_elements: object) -> None:
    """Refuse what load_svg and load_animation cannot take, in one line before the file is read:
    a source that is no SVG text, bytes or path, a canvas of 0 (a division by zero later) or past
    :data:`livesketch.limits.LIMITS`, caps that are not whole numbers of at least 1."""
    if not isinstance(source, (str, bytes, bytearray, os.PathLike)):
        raise SketchError(f"the source must be SVG text, bytes or a file path, not {checks.shown(source)}")
    checks.whole(canvas, "canvas", 1, LIMITS.canvas, error=SketchError)
    checks.whole(max_bytes, "max_bytes", 1, error=SketchError)
    checks.whole(max_elements, "max_elements", 1, error=SketchError)


def load_svg(
    source: str | Path | bytes,
    *,
    canvas: int = DEFAULT_CANVAS,
    max_bytes: int = 5_000_000,
    max_elements: int = 20_000,
    clip_edge: bool = True,
    time_budget_s: float | None = None,
) -> Sketch:
    """Load an SVG (path, SVG text starting with ``<``, or bytes) as a :class:`Sketch`.

    Every subpath of every visible path or shape becomes one stroke of cubic segments in canvas
    pixels (a ``canvas`` x ``canvas`` square showing the viewBox). Raises :class:`SketchError`
    with a one-line reason for unreadable, hostile, oversized or empty input; skipped content is
    listed in ``Sketch.warnings``. Strokes are cut where they leave the area the document shows
    (as a browser clips them); ``clip_edge=False`` keeps the geometry beyond it. With
    ``time_budget_s``, a file whose walk and cut take longer is refused (a server's per-file budget).
    """
    check_load_arguments(source, canvas, max_bytes, max_elements)
    checks.flag(clip_edge, "clip_edge", error=SketchError)
    if time_budget_s is not None:
        checks.positive(time_budget_s, "time_budget_s", error=SketchError)
    root = parse_document(source, max_bytes=max_bytes, max_elements=max_elements)
    strokes, viewbox, warnings, _, names = read_strokes(root, canvas, clip_edge=clip_edge, time_budget_s=time_budget_s)
    return sketch_from_strokes(strokes, viewbox, warnings, canvas, names)
