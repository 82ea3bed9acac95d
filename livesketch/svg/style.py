"""SVG styling the loader keeps: paint, opacity, stroke width and line style, fill rule, display, visibility.

Presentation attributes, ``<style>`` sheet rules (matched in svg_css) and the ``style`` attribute
are read for a fixed set of properties and cascaded from groups to their children the way SVG does
(``opacity`` multiplies down instead of inheriting). Everything is reduced to numbers here, so no input string
ever reaches an output.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from dataclasses import dataclass, replace
from functools import lru_cache

from PIL import ImageColor

from livesketch.errors import SketchError
from livesketch.sketch import FILL_RULES, LINECAPS, LINEJOINS

RGB = tuple[float, float, float]

PROPERTIES = frozenset(
    (
        "stroke",
        "stroke-width",
        "stroke-opacity",
        "stroke-linecap",
        "stroke-linejoin",
        "stroke-miterlimit",
        "stroke-dasharray",
        "stroke-dashoffset",
        "fill",
        "fill-opacity",
        "fill-rule",
        "opacity",
        "display",
        "visibility",
        "color",
    )
)
#: values of one stroke-dasharray kept; a longer one is ignored with a warning (every stroke
#: under it would carry and write the whole list)
MAX_DASHES = 64
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_LENGTH = re.compile(r"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(px|pt|pc|mm|cm|in|em|ex|%)?\s*", re.I)
# CSS absolute units in px (96 dpi); em/ex assume the browser's default 16 px font.
_UNIT_PX = {
    "": 1.0,
    "px": 1.0,
    "pt": 4 / 3,
    "pc": 16.0,
    "mm": 96 / 25.4,
    "cm": 96 / 2.54,
    "in": 96.0,
    "em": 16.0,
    "ex": 8.0,
}
_HEX = re.compile(r"#([0-9a-f]{3,8})")
_FUNC = re.compile(r"(rgba?)\(\s*([^)]*)\)")
# One or more url(...) references and the fallback after them (a hostile chain is one match).
_URL = re.compile(r"(?:url\([^)]*\)\s*)+(.*)", re.S)
# Gradients and patterns are not drawn; shapes that use them get this plain grey instead.
UNSUPPORTED_PAINT: RGB = (0.5, 0.5, 0.5)


def parse_number(text: str | None) -> float | None:
    """A finite SVG number, or None when ``text`` is absent or not a number."""
    if text is None:
        return None
    text = text.strip()
    if not _NUMBER.fullmatch(text):
        return None
    value = float(text)
    if not math.isfinite(value):
        raise SketchError("the SVG has a number too large to use; fix the file's coordinates")
    return value


def parse_numbers(text: str | None) -> list[float] | None:
    """A comma/space separated list of finite numbers, or None when any item is not a number."""
    if text is None:
        return None
    items = [t for t in re.split(r"[\s,]+", text.strip()) if t]
    values = [parse_number(t) for t in items]
    return None if any(v is None for v in values) else values  # type: ignore[return-value]


def parse_length(text: str | None, percent_base: float | None = None) -> float | None:
    """A length in CSS px (absolute units converted; % of ``percent_base``); None if invalid."""
    if text is None:
        return None
    match = _LENGTH.fullmatch(text)
    if not match:
        return None
    value = parse_number(match.group(1))
    unit = (match.group(2) or "").lower()
    if unit == "%":
        return None if percent_base is None else value * percent_base / 100.0
    return value * _UNIT_PX[unit]


@dataclass(frozen=True)
class Paint:
    """A resolved paint: ``rgb`` None means none; ``alpha`` comes from rgba()/#rrggbbaa."""

    rgb: RGB | None
    alpha: float = 1.0


NONE = Paint(None, 0.0)
BLACK = Paint((0.0, 0.0, 0.0))


@lru_cache(maxsize=1024)
def parse_color(text: str) -> Paint | None:
    """A CSS colour (hex, rgb()/rgba(), named) as a Paint, or None when it is not one."""
    text = text.strip().lower()
    if text == "transparent":
        return NONE
    match = _HEX.fullmatch(text)
    if match:
        digits = match.group(1)
        if len(digits) in (3, 4):
            digits = "".join(c * 2 for c in digits)
        if len(digits) not in (6, 8):
            return None
        values = [int(digits[i : i + 2], 16) / 255.0 for i in range(0, len(digits), 2)]
        return Paint((values[0], values[1], values[2]), values[3] if len(values) == 4 else 1.0)
    match = _FUNC.fullmatch(text)
    if match:
        parts = [p for p in re.split(r"[\s,/]+", match.group(2).strip()) if p]
        if len(parts) not in (3, 4):
            return None
        channels = []
        for i, part in enumerate(parts):
            percent = part.endswith("%")
            value = parse_number(part[:-1] if percent else part)
            if value is None:
                return None
            scale = 100.0 if percent else (1.0 if i == 3 else 255.0)
            channels.append(min(max(value / scale, 0.0), 1.0))
        return Paint((channels[0], channels[1], channels[2]), channels[3] if len(channels) == 4 else 1.0)
    named = ImageColor.colormap.get(text)
    if isinstance(named, tuple):  # Pillow replaces a name's "#rrggbb" by (r, g, b) once it used it
        return Paint((named[0] / 255.0, named[1] / 255.0, named[2] / 255.0))
    if isinstance(named, str) and named.startswith("#"):
        return parse_color(named)
    return None


@dataclass(frozen=True)
class Style:
    """The computed style of one element, as numbers."""

    stroke: Paint = NONE
    stroke_width: float = 1.0
    stroke_opacity: float = 1.0
    fill: Paint = BLACK
    fill_opacity: float = 1.0
    opacity: float = 1.0  # product of this element's and its ancestors' opacity
    color: Paint = BLACK
    visible: bool = True
    linecap: str = "butt"
    linejoin: str = "miter"
    miter_limit: float = 4.0
    dashes: tuple[float, ...] = ()  # user units, an even count; () draws solid
    dash_offset: float = 0.0
    fill_rule: str = "nonzero"


@dataclass(frozen=True)
class Declared:
    """What the document's ``<style>`` rules declare for one element (svg_css matches them):
    normal and ``!important`` values by property, each already the winner of its specificity."""

    normal: dict[str, str]
    important: dict[str, str]


def _inline(style: str) -> tuple[dict[str, str], dict[str, str]]:
    """The ``style`` attribute's declarations of :data:`PROPERTIES`: (normal, ``!important``)."""
    normal: dict[str, str] = {}
    important: dict[str, str] = {}
    for item in style.split(";"):
        name, sep, value = item.partition(":")
        name = name.strip().lower()
        if sep and name in PROPERTIES:
            value, bang, flag = value.partition("!")
            is_important = bool(bang) and flag.strip().lower() == "important"
            (important if is_important else normal)[name] = value.strip()
    return normal, important


def declarations(attrib: dict[str, str], sheet: Declared | None = None) -> dict[str, str]:
    """The element's declarations of :data:`PROPERTIES`, in CSS cascade order (see svg_css):
    presentation attributes, the ``<style>`` sheet's rules, the ``style`` attribute, then the
    sheet's and the attribute's ``!important`` ones."""
    decl = {name: attrib[name] for name in PROPERTIES if name in attrib}
    normal, important = _inline(attrib["style"]) if attrib.get("style") else ({}, {})
    if sheet is not None:
        decl.update(sheet.normal)
    decl.update(normal)
    if sheet is not None:
        decl.update(sheet.important)
    decl.update(important)
    return decl


def _opacity(text: str) -> float | None:
    text = text.strip()
    percent = text.endswith("%")
    value = parse_number(text[:-1] if percent else text)
    if value is None:
        return None
    return min(max(value / 100.0 if percent else value, 0.0), 1.0)


def _paint(text: str, color: Paint, warnings: Counter) -> Paint | None:
    text = text.strip()
    match = _URL.fullmatch(text)
    if match:  # "url(#id) fallback": only the fallback can be drawn
        text = match.group(1).strip()
        if not text:
            warnings["gradient or pattern paint is not supported; those shapes are drawn in grey"] += 1
            return Paint(UNSUPPORTED_PAINT)
    low = text.lower()
    if low == "none":
        return NONE
    if low == "currentcolor":
        return color
    return parse_color(text)


def _keyword(text: str, allowed: tuple[str, ...]) -> str | None:
    """``text`` as one of the ``allowed`` keywords, or None (invalid: the inherited value stays)."""
    low = text.strip().lower()
    return low if low in allowed else None


@lru_cache(maxsize=1024)
def _dasharray(text: str, percent_base: float) -> tuple[tuple[float, ...] | None, bool]:
    """A stroke-dasharray as lengths (SVG 2 section 13.5.7), or None when invalid, and whether it
    was ignored for having more than :data:`MAX_DASHES` values.

    ``none`` and an all-zero list draw solid (``()``); an odd count repeats to an even one; a
    negative or unreadable value makes the whole list invalid, as in browsers. Cached and split
    at most :data:`MAX_DASHES` times: a sheet's one long list is read once for all its elements.
    """
    text = text.strip()
    if text.lower() == "none":
        return (), False
    items = [t for t in re.split(r"[\s,]+", text, maxsplit=MAX_DASHES) if t]
    if len(items) > MAX_DASHES:
        return None, True
    values = [parse_length(t, percent_base) for t in items]
    if not values or any(v is None or v < 0 for v in values):
        return None, False
    if not any(values):
        return (), False
    return tuple(values * 2 if len(values) % 2 else values), False


def _line_style(decl: dict[str, str], percent_base: float, warnings: Counter) -> dict[str, object]:
    """The changes the declarations make to the caps, joins, miter limit, dashes and fill rule."""
    changes: dict[str, object] = {}
    for name, attr, allowed in (
        ("stroke-linecap", "linecap", LINECAPS),
        ("stroke-linejoin", "linejoin", LINEJOINS),
        ("fill-rule", "fill_rule", FILL_RULES),
    ):
        if name in decl and (keyword := _keyword(decl[name], allowed)) is not None:
            changes[attr] = keyword
    if "stroke-miterlimit" in decl and (limit := parse_number(decl["stroke-miterlimit"])) is not None and limit >= 1:
        changes["miter_limit"] = limit
    if "stroke-dasharray" in decl:
        dashes, too_many = _dasharray(decl["stroke-dasharray"], percent_base)
        if too_many:
            warnings[f"ignored {{n}} stroke-dasharray list(s) of more than {MAX_DASHES} values"] += 1
        if dashes is not None:
            changes["dashes"] = dashes
    if "stroke-dashoffset" in decl and (offset := parse_length(decl["stroke-dashoffset"], percent_base)) is not None:
        changes["dash_offset"] = offset
    return changes


def cascade(
    parent: Style, attrib: dict[str, str], percent_base: float, warnings: Counter, sheet: Declared | None = None
) -> Style | None:
    """The computed style of an element under ``parent``; None when it has ``display: none``.

    ``sheet`` is what the document's ``<style>`` rules declare for the element (svg_css).
    Invalid values are ignored (the inherited value stays), as browsers do.
    """
    decl = declarations(attrib, sheet) if len(attrib) or sheet is not None else {}
    if not decl:
        return parent  # nothing declared: everything inherits (opacity included, as a product)
    if decl.get("display", "").strip().lower() == "none":
        return None
    changes: dict[str, object] = {}
    value = decl.get("opacity")
    if value is not None and (op := _opacity(value)) is not None:
        changes["opacity"] = parent.opacity * op
    color = parent.color
    if "color" in decl and decl["color"].strip().lower() != "inherit":
        color = parse_color(decl["color"]) or parent.color
        changes["color"] = color
    for name in ("stroke", "fill"):
        text = decl.get(name)
        if text is not None and text.strip().lower() != "inherit":
            paint = _paint(text, color, warnings)
            if paint is not None:
                changes[name] = paint
    for name, attr in (("stroke-opacity", "stroke_opacity"), ("fill-opacity", "fill_opacity")):
        text = decl.get(name)
        if text is not None and (op := _opacity(text)) is not None:
            changes[attr] = op
    text = decl.get("stroke-width")
    if text is not None:
        width = parse_length(text, percent_base)
        if width is not None and width >= 0:
            changes["stroke_width"] = width
    text = decl.get("visibility")
    if text is not None and text.strip().lower() in ("visible", "hidden", "collapse"):
        changes["visible"] = text.strip().lower() == "visible"
    changes.update(_line_style(decl, percent_base, warnings))
    return replace(parent, **changes)
