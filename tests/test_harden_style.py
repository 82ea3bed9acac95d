"""Stroke styles are kept (or warned about), and huge numbers in style sheets fail in one line.

* stroke-linecap, stroke-linejoin, stroke-miterlimit, stroke-dasharray and stroke-dashoffset were
  dropped by the loader (every export wrote round caps and joins, solid): now they survive import,
  the SVG exports and Lottie; the rasterizer draws caps and joins round and dashes solid, and the
  loader says so once per kind.
* fill-rule evenodd was drawn and written as nonzero: the rasterizer now fills by it and the
  exports write it.
* a 4,301-digit number in a ``<style>`` sheet raised Python's int-conversion ValueError (a
  traceback in the CLI, a bare error on the page): now a SketchError, one line.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from lxml import etree

from livesketch import load_animation, load_svg, static_animation
from livesketch.cli import main
from livesketch.errors import SketchError
from livesketch.raster.rasterizer import render
from livesketch.raster.reference import cairo_render, sketch_svg
from livesketch.raster.winding import inside_tiles
from livesketch.svg.load import CAPS_DRAWN_ROUND, DASHES_DRAWN_SOLID, JOINS_DRAWN_ROUND

SVG = "{http://www.w3.org/2000/svg}"
HEAD = '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256" viewBox="0 0 512 512">'
#: five strokes, styled by presentation attributes, the style attribute, a sheet and inheritance
STYLED = (
    HEAD + "<style>.sheet{stroke-linecap:square;stroke-dasharray:10,4,2;stroke-dashoffset:3}</style>"
    '<g stroke="black" stroke-width="4" fill="none" stroke-linejoin="bevel">'
    '<path d="M 20 20 L 200 40 L 100 200" stroke-linecap="butt"/>'
    '<path class="sheet" d="M 20 300 L 200 300 L 250 400"/>'
    '<path d="M 300 20 L 480 60 L 300 200" style="stroke-linejoin:miter;stroke-miterlimit:10"/>'
    '<path d="M 300 300 L 480 300 L 400 480 Z" stroke-linecap="round" stroke-linejoin="round" '
    'fill="red" fill-rule="evenodd"/>'
    '<path d="M 20 480 C 100 400 200 400 280 480" stroke-linecap="round" stroke-linejoin="round"/>'
    "</g></svg>"
)
#: user units (the viewBox is 512 on a 256 px canvas): what the exports must write back
CAPS = ["butt", "square", "butt", "round", "round"]
JOINS = ["bevel", "bevel", "miter", "round", "round"]
DASHES = [(), (10.0, 4.0, 2.0, 10.0, 4.0, 2.0), (), (), ()]


def _exported_paths(text: str) -> list[etree._Element]:
    return etree.fromstring(text.encode()).findall(f".//{SVG}path")


def test_the_loader_keeps_caps_joins_miter_limits_dashes_and_fill_rules() -> None:
    sketch = load_svg(STYLED)
    assert sketch.linecaps.tolist() == CAPS and sketch.linejoins.tolist() == JOINS
    assert sketch.miter_limits.tolist() == [4.0, 4.0, 10.0, 4.0, 4.0]
    assert [tuple(np.multiply(d, 2.0)) for d in sketch.dashes] == DASHES  # canvas px, as the widths
    assert sketch.dash_offsets.tolist() == [0.0, 1.5, 0.0, 0.0, 0.0]
    assert sketch.fill_rules.tolist() == ["nonzero"] * 3 + ["evenodd", "nonzero"]


@pytest.mark.parametrize("writer", ["to_svg", "to_css_svg"])
def test_svg_exports_write_the_styles_back_and_read_back_the_same(writer: str) -> None:
    sketch = load_svg(STYLED)
    text = getattr(static_animation(sketch, 3), writer)()
    paths = _exported_paths(text)
    group = paths[0].getparent()
    assert group.get("stroke-linecap") == "round" and group.get("stroke-linejoin") == "round"
    assert [p.get("stroke-linecap", "round") for p in paths] == CAPS
    assert [p.get("stroke-linejoin", "round") for p in paths] == JOINS
    assert [p.get("stroke-miterlimit") for p in paths] == [None, None, "10", None, None]
    assert paths[1].get("stroke-dasharray") == "10 4 2 10 4 2" and paths[1].get("stroke-dashoffset") == "3"
    assert [p.get("stroke-dasharray") is None for p in paths] == [True, False, True, True, True]
    assert [p.get("fill-rule") for p in paths] == [None, None, None, "evenodd", None]
    back = load_animation(text).sketch
    for name in ("linecaps", "linejoins", "miter_limits", "dash_offsets", "fill_rules"):
        assert np.array_equal(getattr(back, name), getattr(sketch, name)), name
    assert back.dashes == sketch.dashes


def test_lottie_writes_caps_joins_miter_limit_dashes_and_fill_rule() -> None:
    data = static_animation(load_svg(STYLED), 3).to_lottie()
    groups = data["layers"][0]["shapes"][::-1]  # the file lists the top stroke first
    strokes = [next(i for i in g["it"] if i["ty"] == "st") for g in groups]
    assert [s["lc"] for s in strokes] == [1, 3, 1, 2, 2]  # butt, square, butt, round, round
    assert [s["lj"] for s in strokes] == [3, 3, 1, 2, 2]  # bevel, bevel, miter, round, round
    assert strokes[2]["ml"] == 10.0 and all("ml" not in s for i, s in enumerate(strokes) if i != 2)
    dash = strokes[1]["d"]
    assert [d["n"] for d in dash] == ["d", "g", "d", "g", "d", "g", "o"]
    assert [d["v"]["k"] for d in dash] == [10.0, 4.0, 2.0, 10.0, 4.0, 2.0, 3.0]  # user units
    assert all("d" not in s for i, s in enumerate(strokes) if i != 1)
    fills = [i for g in groups for i in g["it"] if i["ty"] == "fl"]
    assert [f["r"] for f in fills] == [2]  # even-odd
    json.dumps(data, allow_nan=False)


def test_what_the_rasterizer_cannot_draw_is_warned_once_per_kind() -> None:
    paths = STYLED.split('stroke-linejoin="bevel">', 1)[1].removesuffix("</g></svg>")
    sketch = load_svg(STYLED.replace(paths, paths * 3))  # 15 strokes, 9 of them with what is not drawn
    assert sketch.num_strokes == 15
    for sentence in (CAPS_DRAWN_ROUND, JOINS_DRAWN_ROUND, DASHES_DRAWN_SOLID):
        assert sketch.warnings.count(sentence) == 1
    assert len(sketch.warnings) == 3
    round_solid = load_svg(
        HEAD + '<path d="M 20 20 L 200 40 L 100 200" stroke="black" fill="none" '
        'stroke-linecap="round" stroke-linejoin="round" stroke-dasharray="none"/>'
        # a closed outline has no caps, a single segment no joins: neither is warned about
        '<path d="M 20 300 L 200 300 L 250 400 Z" stroke="black" stroke-linejoin="round"/>'
        '<path d="M 300 20 C 480 60 400 100 300 200" stroke="black" stroke-linecap="round" fill="none"/>'
        '<path d="M 300 300 L 400 400" stroke="none" fill="red" stroke-dasharray="5"/></svg>'
    )
    assert round_solid.warnings == []


@pytest.mark.parametrize(
    ("value", "want"),
    [
        ("4 2", (4.0, 2.0)),
        ("4,2,1", (4.0, 2.0, 1.0, 4.0, 2.0, 1.0)),  # an odd count repeats
        ("1mm 2px", (96 / 25.4, 2.0)),
        ("none", ()),
        ("0 0", ()),  # all zero draws solid
        ("4 -2", (9.0, 9.0)),  # a negative value: invalid, the inherited dashes stay
        ("4 x", (9.0, 9.0)),
        ("inherit", (9.0, 9.0)),
    ],
)
def test_dasharray_values_follow_svg(value: str, want: tuple[float, ...]) -> None:
    sketch = load_svg(
        '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256"><g stroke-dasharray="9">'
        f'<path d="M 10 10 L 200 200" stroke="black" stroke-dasharray="{value}"/></g></svg>'
    )
    np.testing.assert_allclose(sketch.dashes[0], want)


def test_an_overlong_dasharray_is_ignored_with_one_warning() -> None:
    values = " ".join(["3"] * 65)
    sketch = load_svg(
        '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256">'
        f"<style>path{{stroke-dasharray:{values}}}</style>"
        + '<path d="M 10 10 L 200 200" stroke="black"/>' * 20
        + "</svg>"
    )
    assert sketch.dashes == ((),) * 20
    assert "ignored 20 stroke-dasharray list(s) of more than 64 values" in sketch.warnings


def test_a_dashed_outline_across_the_edge_is_kept_whole() -> None:
    # Cut into runs, each run would restart the dash pattern; solid outlines are still cut.
    text = (
        '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256">'
        '<path d="M 100 100 L 400 100 L 100 200" stroke="black" stroke-width="4" fill="none" {}/></svg>'
    )
    dashed = load_svg(text.format('stroke-dasharray="8 4"'))
    whole = load_svg(text.format('stroke-dasharray="8 4"'), clip_edge=False)
    assert dashed.num_strokes == 1 and np.array_equal(dashed.points, whole.points)
    assert load_svg(text.format("")).num_strokes == 2


STAR = "M 128 20 L 190 230 L 20 95 L 236 95 L 66 230 Z"


def _star(rule: str) -> str:
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256"><path d="{STAR}" fill-rule="{rule}"/></svg>'
    )


@pytest.mark.parametrize("rule", ["nonzero", "evenodd"])
def test_the_rasterizer_fills_by_the_strokes_rule_as_cairo(rule: str) -> None:
    sketch = load_svg(_star(rule))
    image = render(sketch, size=128)[0].permute(1, 2, 0).double().numpy()
    assert image[70, 64].max() == pytest.approx(1.0 if rule == "evenodd" else 0.0, abs=1e-6)  # the star's centre
    assert np.abs(image - cairo_render(sketch_svg(sketch), 128)).mean() < 0.01


def test_even_odd_and_non_zero_fills_in_one_scene_and_every_frame() -> None:
    stars = [
        f'<path d="{STAR}" fill-rule="evenodd" transform="scale(0.5)"/>',
        f'<path d="{STAR}" fill-rule="nonzero" transform="translate(128 128) scale(0.5)"/>',
    ]
    doc = '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256">{}</svg>'
    both = load_svg(doc.format("".join(stars)))
    even, nonzero = (load_svg(doc.format(star)) for star in stars)
    n = even.num_points
    points = torch.tensor(np.stack([both.points, both.points + [3.0, 0.0]]), dtype=torch.float64)
    got = render(both, points, size=64, alpha=True)
    for f in range(2):
        under = render(even, points[f, :n], size=64, alpha=True)[0]
        over = render(nonzero, points[f, n:], size=64, alpha=True)[0]
        assert torch.allclose(got[f], over + (1 - over[3:]) * under, atol=1e-9)
    assert got[0, 3, 17, 16] == 0 and got[0, 3, 49, 48] == 1  # the centres: a hole, and filled


def _dense_parity(poly: np.ndarray, size: int) -> np.ndarray:
    """Winding number of every pixel centre by brute force, reduced to its lowest bit."""
    ys, xs = np.mgrid[0:size, 0:size] + 0.5
    wind = np.zeros((size, size), dtype=int)
    for (ax, ay), (bx, by) in zip(poly, np.roll(poly, -1, axis=0)):
        if ay == by:
            continue
        lo, hi = min(ay, by), max(ay, by)
        x = ax + (ys - ay) * (bx - ax) / (by - ay)
        crosses = (ys >= lo) & (ys < hi) & (x < xs)
        wind += np.where(crosses, 1 if by > ay else -1, 0)
    return wind % 2 == 1


@pytest.mark.parametrize("budget", [1, 1 << 30])
def test_inside_tiles_by_the_even_odd_rule_match_a_dense_count(budget: int) -> None:
    size, tile = 24, 4
    grid = size // tile
    rng = np.random.default_rng(5)
    polys = [rng.uniform(-4, size + 4, size=(int(rng.integers(5, 9)), 2)) for _ in range(10)]
    a = torch.tensor(np.concatenate(polys))
    b = torch.tensor(np.concatenate([np.roll(p, -1, axis=0) for p in polys]))
    polygon = torch.tensor(np.repeat(np.arange(len(polys)), [len(p) for p in polys]))
    evenodd = torch.arange(len(polys)) % 2 == 0
    got = inside_tiles(a, b, polygon, len(polys), grid, tile, budget, evenodd)
    nonzero = inside_tiles(a, b, polygon, len(polys), grid, tile, budget)
    for k, poly in enumerate(polys):
        keys = torch.arange(grid * grid) + k * grid * grid
        if evenodd[k]:
            want = _dense_parity(poly, size)
            tiles = want.reshape(grid, tile, grid, tile).transpose(0, 2, 1, 3).reshape(grid * grid, tile * tile)
            assert np.array_equal(got.lookup(keys).numpy(), tiles)
        else:
            assert torch.equal(got.lookup(keys), nonzero.lookup(keys))


BIG = "9" * 4301
#: where a style sheet can hold a number tinycss2 turns into an int
SHEETS = {
    "number": f"path{{stroke-width:{BIG}}}",
    "dimension": f"path{{stroke-width:{BIG}px}}",
    "percentage": f"path{{opacity:{BIG}%}}",
    "leading zeros": f"path{{stroke-width:{'0' * 4400}1}}",
    "function": f"path{{stroke:rgb({BIG},0,0)}}",
    "selector": f"path:nth-child({BIG}){{stroke:red}}",
    "at-rule": f"@media (min-width:{BIG}px){{path{{stroke:red}}}}",
    "dasharray": f"path{{stroke-dasharray:{BIG} 1}}",
}
PATH = '<path d="M 10 10 L 50 50" stroke="black"/>'


def _doc(inner: str, root: str = "") -> str:
    return f'<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100"{root}>{inner}</svg>'


@pytest.mark.parametrize("sheet", list(SHEETS.values()), ids=list(SHEETS))
def test_a_huge_number_in_a_style_sheet_is_one_line(sheet: str) -> None:
    for read in (load_svg, load_animation):
        with pytest.raises(SketchError, match="number with too many digits") as info:
            read(_doc(f"<style>{sheet}</style>{PATH}"))
        assert "\n" not in str(info.value) and "9999" not in str(info.value)


@pytest.mark.parametrize(
    "text",
    [
        _doc(f'<path d="M 10 10 L 50 50" stroke="black" stroke-width="{BIG}"/>'),
        _doc(f'<path d="M 10 10 L 50 50" style="stroke:black;stroke-width:{BIG}"/>'),
        _doc(f'<path d="M 10 10 L 50 50" stroke="black" stroke-dasharray="{BIG}"/>'),
        _doc(f'<path d="M 10 10 L 50 50" stroke="black" stroke-miterlimit="{BIG}"/>'),
        _doc(f'<path d="M 10 10 L 50 50" stroke="black" style="stroke-dashoffset:{BIG}"/>'),
        _doc(f'<path d="M 10 {BIG} L 50 50" stroke="black"/>'),
        _doc(PATH, f' viewBox="0 0 {BIG} 100"'),
        _doc(f'<g transform="translate({BIG} 0)">{PATH}</g>'),
        _doc(f'<polyline points="0 0 {BIG} 5" stroke="black"/>'),
        _doc(f'<path d="M 10 10 L 50 50" stroke="rgb({BIG},0,0)"/>'),
        # finite numbers whose product overflows: a width or dash scaled by the transform
        _doc('<g transform="scale(10)"><path d="M 1 1 L 5 5" stroke="black" stroke-width="1e308"/></g>'),
        _doc('<g transform="scale(10)"><path d="M 1 1 L 5 5" stroke="black" stroke-dasharray="1e308"/></g>'),
    ],
)
def test_huge_numbers_elsewhere_are_one_line_too(text: str) -> None:
    with pytest.raises(SketchError) as info:
        load_svg(text)
    assert "\n" not in str(info.value) and "9999" not in str(info.value)


def test_the_cli_and_the_page_refuse_a_huge_sheet_number_in_one_line(tmp_path, capsys) -> None:
    path = tmp_path / "big.svg"
    path.write_text(_doc(f"<style>{SHEETS['number']}</style>{PATH}"), encoding="utf-8")
    assert main(["inspect", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("livesketch: error: ") and err.count("\n") == 1 and "Traceback" not in err

    # The page parses uploads and the editor's SVG with these; its handlers show a SketchError's line.
    from livesketch.webapp.sketches import read_upload, sketch_from_editor

    for parse in (read_upload, lambda p, limit: sketch_from_editor(p.read_text(encoding="utf-8"), limit)):
        with pytest.raises(SketchError, match="too many digits") as info:
            parse(path, 5_000_000)
        assert "\n" not in str(info.value) and "9999" not in str(info.value)
