"""Lottie JSON (the lottie-spec 1.0 schema, Bodymovin 5 for players): one shape layer, one group
per stroke, each stroke's path keyframed on every frame. A grouped sketch gets one shape layer per
group (:meth:`livesketch.Sketch.groups`), named after it, the strokes in no group in the layer of
the rest group; layers are stacked by their first stroke (the last drawn on top).

Geometry. A stroke's cubic control points ``p0 c1 c2 p1 c1 c2 p2 ...`` become Lottie vertices
``v = p0, p1, ...`` with tangents *relative to their vertex*: the out tangent of ``p_k`` is
``c1 - p_k`` of the segment leaving it, the in tangent ``c2 - p_k`` of the segment arriving (zero
at an open stroke's ends). A closed stroke (``c: true``) closes with the cubic from its last vertex
back to the first, exactly as the SVG's closing ``C ... Z``. Coordinates stay in the user's
viewBox units, rounded like the SVG export (:func:`livesketch.export.svg.decimals`).

Canvas. ``w`` x ``h`` is the document size the SVG export writes (its width and height; the
viewBox's own size when the source set none), and the layer transform maps viewBox units onto it
with the document's preserveAspectRatio, so the composition shows what a browser shows.

Style, as the SVG: stroke colour, width (user units) and opacity, the stroke's caps, joins (and
miter limit) and dashes (user units); a fill with the stroke's rule for filled strokes, painted
under the stroke. Lottie draws the first item of a list on top, so groups go in reverse stroke
order and each group lists path, stroke, fill.

Time. ``fr`` is the animation's fps, ``ip = 0``, ``op = F`` (exclusive: frames ``0 .. F-1``
play, then the loop restarts). ``linear`` keyframes at ``t = 0 .. F`` ease linearly and the one
at ``t = F`` repeats frame 0, closing the loop as the SVG does; ``discrete`` keyframes hold
(``h: 1``). A stroke that never moves is written once, not keyframed.
"""

from __future__ import annotations

import gc
import json
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from livesketch.errors import AnimationError
from livesketch.export.animated import Animated, check_playback, keyframe_indices
from livesketch.export.svg import decimals, group_id, keyword
from livesketch.sketch import FILL_RULES, LINECAPS, LINEJOINS, Sketch
from livesketch.svg.viewbox import viewbox_matrix

#: the Bodymovin format version players read (``v``) and the lottie-spec version (``ver``, MMmmpp)
BODYMOVIN_VERSION = "5.12.0"
SPEC_VERSION = 10000
_LINEAR_OUT = {"x": 0, "y": 0}
_LINEAR_IN = {"x": 1, "y": 1}
#: Lottie's line cap (``lc``), line join (``lj``) and fill rule (``r``) codes
_CAP = {"butt": 1, "round": 2, "square": 3}
_JOIN = {"miter": 1, "round": 2, "bevel": 3}
_RULE = {"nonzero": 1, "evenodd": 2}


@contextmanager
def _gc_paused():
    """Pause CPython's cyclic garbage collector while building the keyframes.

    A 300-stroke, 24-frame animation allocates some 10^5 small lists and dicts, none in a cycle;
    each allocation burst would trigger a collection over the whole growing heap, which made the
    build four times slower. Reference counting still frees everything as usual.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _value(k) -> dict:
    """A property that does not move."""
    return {"a": 0, "k": k}


def _transform(position=(0.0, 0.0), scale=(100.0, 100.0)) -> dict:
    return {
        "a": _value([0, 0]),
        "p": _value(list(position)),
        "s": _value(list(scale)),
        "r": _value(0),
        "o": _value(100),
    }


def _colour(rgb: np.ndarray) -> list[float]:
    """RGBA in [0, 1], each channel on the same 8-bit steps as the SVG's ``#rrggbb``."""
    rgb = np.asarray(rgb, dtype=np.float64)
    if rgb.shape != (3,) or not np.all(np.isfinite(rgb)):
        raise AnimationError("a stroke colour is not three finite numbers; check Sketch.colors and fills")
    return [round(round(float(c) * 255) / 255, 4) for c in np.clip(rgb, 0.0, 1.0)] + [1]


def _opacity(value: float) -> float:
    return round(100.0 * min(max(float(value), 0.0), 1.0), 3)


def tangent_index(sketch: Sketch) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Indices into ``points`` of every vertex, its in-tangent and out-tangent control points, and
    the (S + 1,) vertex offsets of the strokes. A missing tangent (open ends) points at the vertex."""
    vertex, tin, tout, counts = [], [], [], []
    for s, n in enumerate(sketch.segments_per_stroke().tolist()):
        start, size = int(sketch.offsets[s]), int(sketch.offsets[s + 1] - sketch.offsets[s])
        k = np.arange(n if sketch.closed[s] else n + 1)
        v = 3 * k
        if sketch.closed[s]:
            i, o = (v - 1) % size, v + 1
        else:
            i, o = np.maximum(v - 1, 0), np.minimum(v + 1, size - 1)
        vertex.append(start + v)
        tin.append(start + i)
        tout.append(start + o)
        counts.append(len(k))
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    if not vertex:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty, offsets
    return np.concatenate(vertex), np.concatenate(tin), np.concatenate(tout), offsets


def _canvas(sketch: Sketch) -> tuple[int, int, dict]:
    """(w, h) of the composition and the layer transform from viewBox units onto it."""
    vb = sketch.viewbox
    w, h = max(1, round(vb.doc_width)), max(1, round(vb.doc_height))
    m = viewbox_matrix((vb.x, vb.y, vb.width, vb.height), vb.doc_width, vb.doc_height, vb.preserve_aspect_ratio)
    fit = np.diag([w / vb.doc_width, h / vb.doc_height, 1.0]) @ m  # the document drawn at w x h
    transform = _transform((float(fit[0, 2]), float(fit[1, 2])), (100.0 * float(fit[0, 0]), 100.0 * float(fit[1, 1])))
    return w, h, transform


def _length(value: float, scale: float) -> float:
    """A width, dash or offset in canvas pixels as a finite length in user units."""
    length = float(value * scale)
    if not np.isfinite(length):
        raise AnimationError("a stroke width or dash is not a finite number; check the sketch")
    return round(length, 4)


def _line(sketch: Sketch, s: int) -> dict:
    """Stroke ``s``'s caps, joins, miter limit (for miter joins) and dashes (``d``: dash, gap, ..., offset)."""
    join = keyword(sketch.linejoins[s], LINEJOINS)
    line: dict = {"lc": _CAP[keyword(sketch.linecaps[s], LINECAPS)], "lj": _JOIN[join]}
    if join == "miter":
        line["ml"] = _length(sketch.miter_limits[s], 1.0)
    if sketch.dashes[s]:
        scale = sketch.viewbox.scale
        line["d"] = [
            {"n": "dg"[k % 2], "nm": ("dash", "gap")[k % 2], "v": _value(_length(d, scale))}
            for k, d in enumerate(sketch.dashes[s])
        ] + [{"n": "o", "nm": "offset", "v": _value(_length(sketch.dash_offsets[s], scale))}]
    return line


def _style(sketch: Sketch, s: int) -> list[dict]:
    items = []
    if sketch.stroked[s]:
        items.append(
            {
                "ty": "st",
                "nm": "stroke",
                "c": _value(_colour(sketch.colors[s])),
                "o": _value(_opacity(sketch.opacities[s])),
                "w": _value(_length(sketch.widths[s], sketch.viewbox.scale)),
                **_line(sketch, s),
            }
        )
    if sketch.filled[s]:
        items.append(
            {
                "ty": "fl",
                "nm": "fill",
                "c": _value(_colour(sketch.fills[s])),
                "o": _value(_opacity(sketch.fill_opacities[s])),
                "r": _RULE[keyword(sketch.fill_rules[s], FILL_RULES)],
            }
        )
    return items


def lottie(animation: Animated, precision: int = 2, calc_mode: str = "linear") -> dict:
    """The Lottie animation as a JSON-ready dict (see the module docstring for the mapping)."""
    check_playback(animation, calc_mode)
    sketch = animation.sketch
    frames = np.asarray(animation.frames, dtype=np.float64)
    if frames.ndim != 3 or frames.shape[1:] != sketch.points.shape or not np.all(np.isfinite(frames)):
        raise AnimationError(f"frames must be finite with shape (F, {sketch.num_points}, 2); check the animation")
    count = len(frames)
    places = decimals(sketch, precision)
    vertex, tin, tout, offsets = tangent_index(sketch)
    vb = sketch.viewbox
    # Rounding, then adding 0.0, turns -0.0 into 0.0. Tangents are differences, so only scaled.
    v = np.round(vb.to_user(frames[:, vertex]), places) + 0.0
    i = np.round((frames[:, tin] - frames[:, vertex]) * vb.scale, places) + 0.0
    o = np.round((frames[:, tout] - frames[:, vertex]) * vb.scale, places) + 0.0
    moves = np.any(v != v[:1], axis=(0, 2)) | np.any(i != i[:1], axis=(0, 2)) | np.any(o != o[:1], axis=(0, 2))
    with _gc_paused():
        beziers = (v.tolist(), i.tolist(), o.tolist())
        groups = _groups(sketch, beziers, offsets, moves, keyframe_indices(count, calc_mode), calc_mode)
    w, h, transform = _canvas(sketch)
    parts = [(group_id(name), strokes) for name, strokes in sketch.groups()] or [("sketch", range(sketch.num_strokes))]
    layers = [
        {
            "ddd": 0,
            "ind": k + 1,
            "ty": 4,
            "nm": name,
            "sr": 1,
            "ks": transform if k == 0 else json.loads(json.dumps(transform)),  # no dict shared between layers
            "ao": 0,
            "shapes": [groups[int(s)] for s in strokes][::-1],
            "ip": 0,
            "op": count,
            "st": 0,
            "bm": 0,
        }
        for k, (name, strokes) in enumerate(parts[::-1])
    ]
    return {
        "v": BODYMOVIN_VERSION,
        "ver": SPEC_VERSION,
        "nm": "livesketch",
        "fr": float(animation.fps),
        "ip": 0,
        "op": count,
        "w": w,
        "h": h,
        "ddd": 0,
        "assets": [],
        "layers": layers,
    }


def _groups(
    sketch: Sketch,
    beziers: tuple[list, list, list],
    offsets: np.ndarray,
    moves: np.ndarray,
    shown: list[int],
    calc_mode: str,
) -> list[dict]:
    """One group per stroke, in stroke order: its path (keyframed when it moves), styles, transform.

    ``beziers`` holds the (F, V, 2) vertices, in and out tangents as nested lists; the vertices of
    stroke ``s`` are ``offsets[s]:offsets[s + 1]``; ``shown`` the frame of each keyframe.
    """
    v_list, i_list, o_list = beziers
    groups = []
    for s in range(sketch.num_strokes):
        a, b = int(offsets[s]), int(offsets[s + 1])
        closed = bool(sketch.closed[s])

        def bezier(f: int, copy: bool = False, a: int = a, b: int = b, closed: bool = closed) -> dict:
            v, i, o = v_list[f][a:b], i_list[f][a:b], o_list[f][a:b]
            if copy:  # no list is shared: players such as lottie-web rewrite the data in place
                v, i, o = ([p[:] for p in q] for q in (v, i, o))
            return {"c": closed, "v": v, "i": i, "o": o}

        if not moves[a:b].any():
            shape = _value(bezier(0))
        elif calc_mode == "linear":
            keys = [
                {"t": t, "s": [bezier(f)], "o": dict(_LINEAR_OUT), "i": dict(_LINEAR_IN)}
                for t, f in enumerate(shown[:-1])
            ]
            shape = {"a": 1, "k": keys + [{"t": len(shown) - 1, "s": [bezier(shown[-1], copy=True)]}]}
        else:
            shape = {"a": 1, "k": [{"t": t, "s": [bezier(f)], "h": 1} for t, f in enumerate(shown)]}
        items = [{"ty": "sh", "nm": "path", "ks": shape}] + _style(sketch, s) + [{"ty": "tr", **_transform()}]
        groups.append({"ty": "gr", "nm": f"stroke {s}", "it": items})
    return groups


def to_json(animation: Animated, precision: int = 2, calc_mode: str = "linear") -> str:
    """The Lottie file's text (compact JSON)."""
    return json.dumps(lottie(animation, precision, calc_mode), separators=(",", ":"), allow_nan=False)


def write(animation: Animated, path: str | Path, precision: int = 2, calc_mode: str = "linear") -> Path:
    """Write the Lottie JSON to ``path`` (``animation.json`` by convention)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(to_json(animation, precision, calc_mode), encoding="utf-8")
    return path
