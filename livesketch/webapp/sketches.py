"""Sketches in and out of the page's editor, as numbers only.

Uploads and examples are parsed on the server with the hardened loader; the editor receives a JSON
object of control points and validated style numbers, never markup. What the editor sends back is an
SVG string of its own making, parsed with the same loader before any use.
"""

from __future__ import annotations

import itertools
import json
import math
import numbers
import re
from pathlib import Path

import numpy as np

import livesketch
from livesketch.errors import SketchError
from livesketch.sketch import FILL_RULES, LINECAPS, LINEJOINS, Sketch
from livesketch.svg.style import MAX_DASHES
from livesketch.svg.viewbox import parse_preserve_aspect_ratio
from livesketch.webapp.parsing import Load
from livesketch.webapp.share import DEFAULT_STEM, STEM, STEM_CHARS, file_stem

_load_counter = itertools.count(1)
#: the editor writes its root tag as <svg xmlns="..." data-sketch="NAME" ...>
_EDITOR_NAME = re.compile(r'<svg xmlns="http://www\.w3\.org/2000/svg" data-sketch="(' + STEM.pattern + ')"')


def read_upload(path: str | Path, max_bytes: int, budget_s: float | None = None, load: Load | None = None) -> Sketch:
    """Parse an uploaded SVG file (within ``budget_s`` seconds) with ``load`` (load_svg's arguments;
    the parse gate's worker, or load_svg itself), refusing it before reading when it is larger than
    ``max_bytes``."""
    size = Path(path).stat().st_size
    if size > max_bytes:
        raise SketchError(
            f"The file is {size / 1e6:.1f} MB, over the {max_bytes / 1e6:.1f} MB limit: "
            "simplify the drawing or upload a smaller SVG."
        )
    # Bytes, not the path: the loader's messages then cannot repeat the uploaded file's name.
    return (load or livesketch.load_svg)(Path(path).read_bytes(), max_bytes=max_bytes, time_budget_s=budget_s)


def sketch_from_editor(svg: object, max_bytes: int, budget_s: float | None = None, load: Load | None = None) -> Sketch:
    """The sketch in the editor (its SVG string), parsed with the hardened loader within ``budget_s``
    seconds (by ``load``, as :func:`read_upload`)."""
    if svg is not None and not isinstance(svg, str):  # the API takes any JSON
        raise SketchError("The sketch must be the editor's SVG text: draw, upload an SVG or pick an example first.")
    if not svg or not svg.lstrip().startswith("<"):
        raise SketchError("The editor is empty: draw a sketch, upload an SVG or pick an example first.")
    return (load or livesketch.load_svg)(svg, max_bytes=max_bytes, time_budget_s=budget_s)


def _rgb255(values: np.ndarray) -> list[int]:
    return [int(round(float(v) * 255)) for v in np.clip(values, 0.0, 1.0)]


def editor_payload(sketch: Sketch, name: str = DEFAULT_STEM) -> str:
    """JSON for the editor: per stroke its control points and style, as plain numbers and keywords of
    fixed sets (:func:`_line_style`), and the document's frame (:func:`_document`) and ``name``, a
    share.file_stem the editor writes back (:func:`editor_stem`) so downloads are named after the sketch.

    A fresh ``load`` number each time makes the editor reload even the same sketch twice.
    """
    strokes = []
    for s in range(sketch.num_strokes):
        filled = bool(sketch.fill_opacities[s] > 0)
        strokes.append(
            {
                "points": np.round(sketch.stroke_points(s), 3).tolist(),
                "closed": bool(sketch.closed[s]),
                "width": round(float(sketch.widths[s]), 9),  # exact enough to write the user's width back
                "color": _rgb255(sketch.colors[s]),
                "opacity": round(float(np.clip(sketch.opacities[s], 0, 1)), 3),
                "fill": _rgb255(sketch.fills[s]) if filled else None,
                "fill_opacity": round(float(np.clip(sketch.fill_opacities[s], 0, 1)), 3),
                **_line_style(sketch, s),
            }
        )
    payload = {
        "load": next(_load_counter),
        "canvas": int(sketch.canvas),
        "document": _document(sketch),
        "name": file_stem(name),
        "strokes": strokes,
    }
    return json.dumps(payload)


def _line_style(sketch: Sketch, s: int) -> dict:
    """Stroke ``s``'s caps, joins, miter limit, dashes and fill rule where they differ from the
    editor's round, solid and non-zero defaults: keywords of the fixed sets and finite numbers only
    (anything else is left out, so the editor draws that part as its default)."""
    style: dict = {}
    for key, value, allowed, default in (
        ("linecap", sketch.linecaps[s], LINECAPS, "round"),
        ("linejoin", sketch.linejoins[s], LINEJOINS, "round"),
        ("fill_rule", sketch.fill_rules[s], FILL_RULES, "nonzero"),
    ):
        if isinstance(value, str) and value in allowed and value != default:
            style[key] = allowed[allowed.index(value)]  # the set's own string, never the sketch's
    limit = _finite(sketch.miter_limits[s])
    if limit is not None and limit >= 1 and limit != 4:
        style["miter_limit"] = limit
    dashes = _dash_pattern(sketch.dashes[s])
    if dashes:
        style["dashes"] = dashes
        offset = _finite(sketch.dash_offsets[s])
        if offset:
            style["dash_offset"] = offset
    return style


def _finite(value: object) -> float | None:
    """``value``, a number, as a finite float rounded to 9 decimals (exact enough to write it back),
    else None (text is never read as a number)."""
    if not isinstance(value, numbers.Real):
        return None
    try:
        number = float(value)
    except OverflowError:  # an integer past float's range
        return None
    return round(number, 9) if math.isfinite(number) else None


def _dash_pattern(dashes: object) -> list[float]:
    """A stroke's dash lengths as at most :data:`MAX_DASHES` finite numbers >= 0, as the loader
    reads them back; ``[]`` (solid) for anything else. An odd list the loader doubled is sent once."""
    if not isinstance(dashes, (tuple, list, np.ndarray)) or len(dashes) > 2 * MAX_DASHES:
        return []
    values = [_finite(d) for d in dashes]
    if not values or any(v is None or v < 0 for v in values) or not any(values):
        return []
    half = len(values) // 2
    if len(values) > MAX_DASHES and half % 2 and values[:half] == values[half:]:
        values = values[:half]
    return values if len(values) <= MAX_DASHES else []


def editor_stem(svg: object) -> str:
    """The sketch's name from the editor's SVG: its root's ``data-sketch`` (see editor.js), when it
    is a valid file-name stem, else share.DEFAULT_STEM. Any other text there is ignored."""
    match = _EDITOR_NAME.match(svg) if isinstance(svg, str) else None
    return match.group(1) if match and len(match.group(1)) <= STEM_CHARS else DEFAULT_STEM


def _document(sketch: Sketch) -> dict:
    """The source document's frame, so the editor writes the sketch back in the user's own size,
    viewBox and units: ``map`` is (scale, offset x, offset y) from canvas pixels to user units."""
    vb = sketch.viewbox
    return {
        "size": [float(vb.doc_width), float(vb.doc_height)],
        "viewBox": [float(vb.x), float(vb.y), float(vb.width), float(vb.height)],
        "align": parse_preserve_aspect_ratio(vb.preserve_aspect_ratio),  # one of a fixed set of keywords
        "map": [float(vb.scale), float(vb.offset_x), float(vb.offset_y)],
    }


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def describe(sketch: Sketch) -> str:
    """One line about the sketch Python received: counts and the extent of its control points."""
    lo = sketch.points.min(axis=0)
    hi = sketch.points.max(axis=0)
    segments = int(sketch.segments_per_stroke().sum())
    widths = f"width {sketch.widths.min():.1f}" + (
        f" to {sketch.widths.max():.1f}" if np.ptp(sketch.widths) > 0.05 else ""
    )
    return (
        f"{_plural(sketch.num_strokes, 'stroke')}, {_plural(segments, 'cubic segment')}, "
        f"{_plural(sketch.num_points, 'control point')}; "
        f"x {lo[0]:.1f} to {hi[0]:.1f}, y {lo[1]:.1f} to {hi[1]:.1f}, {widths} (canvas {sketch.canvas} px)"
    )


def warnings_line(sketch: Sketch) -> str:
    """What the loader skipped or changed, in its fixed sentences (svg_import, svg_css: they count
    and name kinds of content, never repeat the file's)."""
    return (" What changed: " + "; ".join(sketch.warnings) + ".") if sketch.warnings else ""
