"""Strokes past the drawing's edge are cut on import, exactly where a browser (here cairosvg) clips them.

Each case is drawn by cairosvg twice in a window four times the document's area: the source, clipped
to its own viewport by a clipPath, and the loaded sketch with no clip at all. Inside the viewport they
must agree (the cut changes nothing visible) and outside it the sketch must have nothing left
beyond the outline's half width.
"""

from __future__ import annotations

import io

import cairosvg
import numpy as np
import pytest
from PIL import Image

from livesketch import load_svg
from livesketch.export.svg import FOOTER, header, path_data, style
from livesketch.sketch import ViewBox

SIZE = 100  # the document, in user units and pixels
PAD = 50  # the window reaches this far beyond it on every side
CASES = {
    "open stroke through two edges": (
        '<path d="M -30 40 C 20 -10 70 110 140 50" stroke="#223" stroke-width="4" fill="none"/>'
    ),
    "filled and stroked circle on a corner": (
        '<circle cx="5" cy="5" r="30" fill="#e52" stroke="#15a" stroke-width="3"/>'
    ),
    "filled shape through the edge": '<path d="M 60 20 C 140 0 150 90 70 80 Z" fill="#3a3"/>',
    "closed outline across the edge": (
        '<rect x="-20" y="40" width="60" height="30" fill="none" stroke="#000" stroke-width="2"/>'
    ),
    "filled star crossing itself": (
        '<path d="M 50 -20 L 80 110 L -10 30 L 115 30 L 20 110 Z" fill="#909" fill-rule="nonzero"/>'
    ),
}
STYLE = 'stroke-linecap="round" stroke-linejoin="round"'  # the export's caps, so only the cut is compared


def png(svg: str) -> np.ndarray:
    size = SIZE + 2 * PAD
    data = cairosvg.svg2png(bytestring=svg.encode(), output_width=size, output_height=size, background_color="white")
    return np.asarray(Image.open(io.BytesIO(data)).convert("L"), dtype=np.float64)


def window(body: str, clipped: bool) -> str:
    clip = '<clipPath id="c"><rect width="100" height="100"/></clipPath>' if clipped else ""
    group = ' clip-path="url(#c)"' if clipped else ""
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{SIZE + 2 * PAD}" height="{SIZE + 2 * PAD}" '
        f'viewBox="{-PAD} {-PAD} {SIZE + 2 * PAD} {SIZE + 2 * PAD}">{clip}<g{group} {STYLE}>{body}</g></svg>'
    )


def sketch_in_window(sketch) -> str:
    vb = sketch.viewbox
    wide = ViewBox(
        -PAD, -PAD, SIZE + 2 * PAD, SIZE + 2 * PAD, SIZE + 2 * PAD, SIZE + 2 * PAD, vb.scale, vb.offset_x, vb.offset_y
    )
    wide_sketch = type(sketch)(**{**sketch.__dict__, "viewbox": wide})
    paths = path_data(wide_sketch, sketch.points, 3)[0]
    return (
        header(wide_sketch) + "".join(f'<path d="{d}" {style(wide_sketch, s)}/>' for s, d in enumerate(paths)) + FOOTER
    )


@pytest.mark.parametrize("body", list(CASES.values()), ids=list(CASES))
def test_cut_matches_cairosvg_clip(body: str) -> None:
    source = f'<svg xmlns="http://www.w3.org/2000/svg" width="{SIZE}" height="{SIZE}"><g {STYLE}>{body}</g></svg>'
    sketch = load_svg(source)
    assert any("cut" in w for w in sketch.warnings)
    mine = png(sketch_in_window(sketch))
    reference = png(window(body, clipped=True))
    unclipped = png(window(body, clipped=False))
    inside = np.s_[PAD : PAD + SIZE, PAD : PAD + SIZE]
    assert np.abs(mine[inside] - reference[inside]).mean() < 0.5
    assert np.abs(mine[inside] - reference[inside]).max() < 80  # antialiasing at the cut, not a missing piece
    margin = 5  # ink may reach a width (4) plus the cut's pixel (0.4 units) beyond the edge
    outside = np.ones_like(mine, dtype=bool)
    outside[PAD - margin : PAD + SIZE + margin, PAD - margin : PAD + SIZE + margin] = False
    assert (unclipped[outside] < 250).sum() > 100  # the source does draw out there
    assert (mine[outside] < 250).sum() == 0


def test_strokes_wholly_outside_are_dropped_and_inside_ones_untouched() -> None:
    body = '<path d="M 10 10 L 90 90" stroke="black"/><path d="M 150 10 L 190 90" stroke="black"/>'
    sketch = load_svg(f'<svg xmlns="http://www.w3.org/2000/svg" width="{SIZE}" height="{SIZE}">{body}</svg>')
    assert sketch.num_strokes == 1 and any("wholly outside" in w for w in sketch.warnings)
    np.testing.assert_allclose(sketch.points[[0, -1]], [[25.6, 25.6], [230.4, 230.4]])


def test_wide_document_cuts_at_its_viewport_not_the_square_canvas() -> None:
    # 200 x 100: the square canvas reaches 50 units above and below the viewport, which shows none of it.
    svg = (
        '<svg xmlns="http://www.w3.org/2000/svg" width="200" height="100">'
        '<path d="M 100 -40 L 100 140" stroke="black" stroke-width="2"/></svg>'
    )
    sketch = load_svg(svg)
    user = sketch.viewbox.to_user(sketch.points)
    margin = 1 + 1 / 1.28  # half the width plus one canvas pixel, in user units (1.28 canvas px each)
    assert user[:, 1].min() == pytest.approx(-margin) and user[:, 1].max() == pytest.approx(100 + margin)
