"""``<style>`` sheets of uploads: simple selectors apply in CSS cascade order; the rest is named, not echoed."""

from __future__ import annotations

import io

import cairosvg
import numpy as np
import pytest
from PIL import Image

from livesketch import load_svg, static_animation
from livesketch.svg.css import MAX_SELECTORS

# The shape of an Illustrator "Presentation attributes: internal CSS" export.
ILLUSTRATOR = """<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" id="Layer_1" data-name="Layer 1" viewBox="0 0 120 120">
  <defs><style>.cls-1{fill:#e85d2a;}.cls-2{fill:none;stroke:#1d4f91;stroke-linecap:round;stroke-linejoin:round;stroke-width:4px;}
  .cls-3{fill:#f7c948;stroke:#2b2b2b;stroke-miterlimit:10;stroke-width:2px;}</style></defs>
  <path class="cls-1" d="M20,60 C20,30 50,20 70,35 C90,50 90,80 60,90 C40,97 20,85 20,60 Z"/>
  <path class="cls-2" d="M15,105 C40,95 80,110 105,95"/>
  <circle class="cls-3" cx="85" cy="30" r="14"/>
</svg>"""


def png(svg: str, size: int = 240) -> np.ndarray:
    data = cairosvg.svg2png(bytestring=svg.encode(), output_width=size, output_height=size, background_color="white")
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=np.float64)


def rendered(sketch) -> np.ndarray:
    return png(static_animation(sketch, 1).frame_svg(0))


def test_illustrator_export_keeps_its_colours_as_cairosvg_draws_them() -> None:
    sketch = load_svg(ILLUSTRATOR)
    mine, reference = rendered(sketch), png(ILLUSTRATOR)
    unstyled = rendered(load_svg(ILLUSTRATOR.replace("<style>", "<desc>").replace("</style>", "</desc>")))
    assert np.abs(mine - reference).mean() < 1.0  # antialiasing only
    assert np.abs(unstyled - reference).mean() > 10 * np.abs(mine - reference).mean()  # the sheet is what made it right
    np.testing.assert_allclose(sketch.fills[0], [0xE8 / 255, 0x5D / 255, 0x2A / 255])
    assert sketch.fill_opacities[1] == 0 and sketch.widths[1] == pytest.approx(4 * 256 / 120)
    assert not any("definition" in w for w in sketch.warnings)  # a <defs> holding only the sheet ignores nothing


def doc(sheet: str, body: str) -> str:
    return f'<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100"><style>{sheet}</style>{body}</svg>'


RED, GREEN, BLUE, YELLOW = (1.0, 0.0, 0.0), (0.0, 128 / 255, 0.0), (0.0, 0.0, 1.0), (1.0, 1.0, 0.0)
LINE = 'd="M 10 10 L 90 90"'


@pytest.mark.parametrize(
    "sheet, attrs, colour",
    [
        ("path{stroke:red}", 'stroke="blue"', RED),  # the sheet beats a presentation attribute
        ("path{stroke:red}", 'style="stroke:blue"', BLUE),  # the style attribute beats the sheet
        (".a{stroke:green} path{stroke:red}", 'class="a"', GREEN),  # class is more specific than type
        ("#p{stroke:blue} .a{stroke:green}", 'id="p" class="a"', BLUE),  # id beats class
        (".a{stroke:red} .b{stroke:green}", 'class="a b"', GREEN),  # equal specificity: the later rule
        ("path.a{stroke:blue} .a{stroke:red}", 'class="a"', BLUE),  # compound: type + class
        ("rect, .a{stroke:yellow}", 'class="a"', YELLOW),  # a selector list
        ("*{stroke:green}", "", GREEN),  # universal
        ("path{stroke:red !important}", 'style="stroke:blue"', RED),  # !important beats inline
        ("path{stroke:red !important}", 'style="stroke:blue !important"', BLUE),  # inline !important wins
        ("g path{stroke:red}", 'stroke="blue"', BLUE),  # combinators are not applied
        ("path:hover{stroke:red}", 'stroke="blue"', BLUE),  # nor pseudo-classes
    ],
)
def test_cascade_order(sheet: str, attrs: str, colour: tuple) -> None:
    sketch = load_svg(doc(sheet, f'<path {LINE} {attrs} fill="none" stroke-width="2"/>'))
    np.testing.assert_allclose(sketch.colors[0], colour, atol=1e-9)


def test_sheet_properties_inherit_through_groups() -> None:
    sketch = load_svg(doc(".g{stroke:blue;stroke-width:5;opacity:0.5}", f'<g class="g"><path {LINE} fill="none"/></g>'))
    np.testing.assert_allclose(sketch.colors[0], BLUE)
    assert sketch.widths[0] == pytest.approx(5 * 2.56) and sketch.opacities[0] == pytest.approx(0.5)


def test_display_none_from_a_sheet_hides() -> None:
    sketch = load_svg(doc(".off{display:none}", f'<path {LINE} stroke="red"/><path class="off" {LINE} stroke="blue"/>'))
    assert sketch.num_strokes == 1


SECRET = "zq_secret_name"


@pytest.mark.parametrize(
    "sheet, said",
    [
        (f"@font-face{{font-family:{SECRET};src:url(x.woff)}}", "the <style> sheet's @font-face rule was ignored"),
        (f"@media print{{.{SECRET}{{stroke:red}}}}", "the <style> sheet's @media rule was ignored"),
        (f"@{SECRET} x;", "the <style> sheet's other @-rules were ignored"),
        (f"@import url({SECRET}.css);", "the <style> sheet's import of another file was ignored"),
        (f"g > .{SECRET}{{stroke:red}}", "selectors other than type, class and id"),
        (f"#{SECRET}..a{{stroke:red}}", "a selector that is not valid CSS"),
    ],
)
def test_what_was_ignored_is_named_without_echoing_the_file(sheet: str, said: str) -> None:
    sketch = load_svg(doc(sheet, f'<path {LINE} stroke="black"/>'))
    text = " ".join(sketch.warnings)
    assert said in text
    assert SECRET not in text and "max_" not in text


def test_selector_cap_bounds_the_work() -> None:
    sheet = "".join("path{stroke:red}" for _ in range(MAX_SELECTORS + 7))
    sketch = load_svg(doc(sheet, f'<path {LINE} stroke="black"/>'))
    assert any(f"more than {MAX_SELECTORS} selectors; ignored 7" in w for w in sketch.warnings)
    np.testing.assert_allclose(sketch.colors[0], RED)


def test_non_css_sheet_is_ignored() -> None:
    svg = doc("", "").replace("<style></style>", '<style type="text/x-other">path{stroke:red}</style>')
    sketch = load_svg(svg.replace("</svg>", f'<path {LINE} stroke="blue"/></svg>'))
    np.testing.assert_allclose(sketch.colors[0], BLUE)
    assert any("not CSS" in w for w in sketch.warnings)
