"""SVG text shared by the SVG writers: path data, the document header, stroke styles, one frame.

The animated writers (:mod:`~livesketch.export.smil`, :mod:`~livesketch.export.css`) and the
per-frame writers build on these. Everything is written from this module's own template: the only
inputs are numbers (validated finite) and colours rebuilt as ``#rrggbb``, so nothing from a user's
file can reach the output.
A grouped sketch's paths are written group by group, each group's inside ``<g id="NAME">`` (names
re-checked against :mod:`livesketch.groups`' safe charset here, so no other text is written);
strokes in no group stay outside any named ``<g>``, as in the source.
Coordinates go back to the user's viewBox units. Every stroke is the same absolute
``M x y C ...`` sequence in every frame (closed strokes write their closing cubic, then ``Z``), so
browsers interpolate between keyframes instead of jumping.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from livesketch import groups
from livesketch.errors import AnimationError
from livesketch.sketch import FILL_RULES, LINECAPS, LINEJOINS, Sketch
from livesketch.svg.viewbox import parse_preserve_aspect_ratio

FOOTER = "</g>\n</svg>\n"
_SEP = "\x00"  # splits one formatted frame into its strokes; never appears in numbers


def num(value: float) -> str:
    """A validated number as short SVG text."""
    value = float(value)
    if not math.isfinite(value):
        raise AnimationError("a size, width or timing is not a finite number; check the sketch and fps")
    text = f"{value:.6g}"
    return "0" if text == "-0" else text


def hex_colour(rgb: np.ndarray) -> str:
    """A colour in [0, 1] as ``#rrggbb`` (the only colour form written)."""
    rgb = np.asarray(rgb, dtype=np.float64)
    if rgb.shape != (3,) or not np.all(np.isfinite(rgb)):
        raise AnimationError("a stroke colour is not three finite numbers; check Sketch.colors and fills")
    r, g, b = (int(round(c * 255)) for c in np.clip(rgb, 0.0, 1.0))
    return f"#{r:02x}{g:02x}{b:02x}"


def keyword(value: object, allowed: tuple[str, ...]) -> str:
    """A stroke's line cap, join or fill rule, checked against SVG's keywords (the only text written)."""
    text = str(value)
    if text not in allowed:
        raise AnimationError("a stroke's line cap, line join or fill rule is not an SVG keyword; check the sketch")
    return text


def decimals(sketch: Sketch, precision: int) -> int:
    """Decimals written in user units so ``precision`` decimals hold in canvas pixels."""
    if not isinstance(precision, (int, np.integer)) or not 0 <= precision <= 8:
        raise AnimationError("precision must be a whole number of decimals from 0 to 8")
    extra = math.ceil(-math.log10(sketch.viewbox.scale) - 1e-9) if sketch.viewbox.scale < 1 else 0
    return int(precision) + max(0, extra)


def _stroke_order(sketch: Sketch) -> tuple[np.ndarray, str]:
    """Point indices in writing order (closed strokes repeat their first point) and the format."""
    order: list[np.ndarray] = []
    formats: list[str] = []
    for s, segments in enumerate(sketch.segments_per_stroke().tolist()):
        start, stop = int(sketch.offsets[s]), int(sketch.offsets[s + 1])
        idx = np.arange(start, stop)
        if sketch.closed[s]:
            idx = np.append(idx, start)
        order.append(idx)
        formats.append("M {p} {p}" + " C {p} {p} {p} {p} {p} {p}" * segments + (" Z" if sketch.closed[s] else ""))
    return np.concatenate(order), _SEP.join(formats)


def path_data(sketch: Sketch, frames: np.ndarray, precision: int = 2) -> list[list[str]]:
    """``d`` strings, ``[frame][stroke]``, of (F, N, 2) canvas-pixel frames in user units."""
    frames = np.asarray(frames, dtype=np.float64)
    if frames.ndim == 2:
        frames = frames[None]
    if frames.shape[1:] != sketch.points.shape or not np.all(np.isfinite(frames)):
        raise AnimationError(f"frames must be finite with shape (F, {sketch.num_points}, 2); check the animation")
    places = decimals(sketch, precision)
    order, template = _stroke_order(sketch)
    fmt = template.replace("{p}", f"%.{places}f")
    user = sketch.viewbox.to_user(frames[:, order])
    # Rounding first and adding 0.0 turns -0.0 into 0.0, so no "-0.00" is written.
    user = np.round(user, places) + 0.0
    return [(fmt % tuple(frame.ravel().tolist())).split(_SEP) for frame in user]


def header(sketch: Sketch, head: str = "") -> str:
    """The ``<svg>`` start tag in the user's own size and viewBox, ``head`` (a ``<style>``), and the
    group of shared styles that :data:`FOOTER` closes."""
    vb = sketch.viewbox
    return (
        '<svg xmlns="http://www.w3.org/2000/svg" version="1.1" '
        f'width="{num(vb.doc_width)}" height="{num(vb.doc_height)}" '
        f'viewBox="{num(vb.x)} {num(vb.y)} {num(vb.width)} {num(vb.height)}" '
        # Re-validated here too: only the fixed keyword set ever reaches the output.
        f'preserveAspectRatio="{parse_preserve_aspect_ratio(vb.preserve_aspect_ratio)}">\n'
        + head
        + '<g fill="none" stroke-linecap="round" stroke-linejoin="round">\n'
    )


def line_style(sketch: Sketch, s: int) -> list[str]:
    """Stroke ``s``'s caps, joins, miter limit and dashes where they differ from the group's round
    caps and joins (:func:`header`), dashes in user units as the width."""
    parts = []
    cap, join = keyword(sketch.linecaps[s], LINECAPS), keyword(sketch.linejoins[s], LINEJOINS)
    if cap != "round":
        parts.append(f'stroke-linecap="{cap}"')
    if join != "round":
        parts.append(f'stroke-linejoin="{join}"')
    if join == "miter" and sketch.miter_limits[s] != 4:
        parts.append(f'stroke-miterlimit="{num(sketch.miter_limits[s])}"')
    if sketch.dashes[s]:
        parts.append(f'stroke-dasharray="{" ".join(num(d * sketch.viewbox.scale) for d in sketch.dashes[s])}"')
        if sketch.dash_offsets[s]:
            parts.append(f'stroke-dashoffset="{num(sketch.dash_offsets[s] * sketch.viewbox.scale)}"')
    return parts


def style(sketch: Sketch, s: int) -> str:
    """The attributes of stroke ``s``: stroke paint, width, opacity and line style; fill and its rule."""
    parts = []
    if sketch.stroked[s]:
        parts.append(
            f'stroke="{hex_colour(sketch.colors[s])}" stroke-width="{num(sketch.widths[s] * sketch.viewbox.scale)}"'
        )
        if sketch.opacities[s] < 1:
            parts.append(f'stroke-opacity="{num(min(max(sketch.opacities[s], 0.0), 1.0))}"')
        parts += line_style(sketch, s)
    if sketch.filled[s]:
        parts.append(f'fill="{hex_colour(sketch.fills[s])}"')
        if sketch.fill_opacities[s] < 1:
            parts.append(f'fill-opacity="{num(min(sketch.fill_opacities[s], 1.0))}"')
        if keyword(sketch.fill_rules[s], FILL_RULES) != "nonzero":
            parts.append('fill-rule="evenodd"')
    return " ".join(parts)


def group_runs(sketch: Sketch) -> list[tuple[str | None, range]]:
    """The strokes in drawing order as runs: (group name, its strokes) for a group, (None, strokes)
    for consecutive strokes in no group; one run of all strokes for an ungrouped sketch."""
    if not sketch.grouped:
        return [(None, range(sketch.num_strokes))]
    runs: list[tuple[str | None, range]] = []
    owner = np.asarray(sketch.stroke_groups).tolist()
    start = 0
    for s in range(1, sketch.num_strokes + 1):
        if s == sketch.num_strokes or owner[s] != owner[start]:
            g = owner[start]
            runs.append((None if g < 0 else group_id(sketch.group_names[g]), range(start, s)))
            start = s
    return runs


def group_id(name: str) -> str:
    """A group's name as it is written (an SVG id, a Lottie layer name), checked safe once more."""
    if not groups.is_safe(name):
        raise AnimationError("a group name is not a safe id (letters, digits, _ and -); check Sketch.group_names")
    return name


def grouped_body(sketch: Sketch, path: Callable[[int], str]) -> str:
    """Every stroke's element (``path(s)``) in drawing order, each group's inside its ``<g id>``."""
    out = []
    for name, strokes in group_runs(sketch):
        body = "".join(path(s) for s in strokes)
        out.append(body if name is None else f'<g id="{name}">\n{body}</g>\n')
    return "".join(out)


def frame_svg(sketch: Sketch, points: np.ndarray, precision: int = 2) -> str:
    """A static, self-contained SVG of one frame (N, 2) of canvas-pixel points."""
    paths = path_data(sketch, points, precision)[0]
    return header(sketch) + grouped_body(sketch, lambda s: f'<path d="{paths[s]}" {style(sketch, s)}/>\n') + FOOTER
