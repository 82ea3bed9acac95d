"""load_svg: path commands and shapes against svgpathtools, transforms, viewBox, style, round trip."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from lxml import etree
from svgpathtools import parse_path
from svgpathtools.svg_to_paths import ellipse2pathd, line2pathd, polygon2pathd, polyline2pathd, rect2pathd

from livesketch import Animation, SketchError, load_animation, load_svg, static_animation

TOL = 0.05  # px, the accuracy for every command and shape


def doc(body: str, attrs: str = 'width="256" height="256" viewBox="0 0 256 256"') -> str:
    return f'<svg xmlns="http://www.w3.org/2000/svg" {attrs}>{body}</svg>'


def bezier(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of cubic segments ctrl (M, 4, 2) at parameters t (T,) -> (M, T, 2)."""
    t = t[None, :, None]
    p0, p1, p2, p3 = (ctrl[:, i : i + 1] for i in range(4))
    return (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * p3


def sketch_polyline(sketch, samples: int = 64) -> list[np.ndarray]:
    """Each segment of the sketch as a dense polyline (user = canvas here)."""
    ctrl = sketch.points[sketch.segment_index()]
    return list(bezier(ctrl, np.linspace(0, 1, samples)))


def reference_polyline(d: str, samples: int = 64) -> list[np.ndarray]:
    """svgpathtools' own sampling of every segment of ``d`` (arcs exactly, as ellipses)."""
    out = []
    for seg in parse_path(d):
        if seg.length() == 0:
            continue
        z = np.array([seg.point(t) for t in np.linspace(0, 1, samples)])
        out.append(np.stack([z.real, z.imag], axis=1))
    return out


def point_to_polylines(points: np.ndarray, lines: list[np.ndarray]) -> np.ndarray:
    """Distance of every point (K, 2) to the nearest of the polylines."""
    a = np.concatenate([p[:-1] for p in lines])
    b = np.concatenate([p[1:] for p in lines])
    ab = b - a
    ap = points[:, None, :] - a[None]
    denom = np.maximum((ab**2).sum(-1), 1e-300)
    t = np.clip((ap * ab[None]).sum(-1) / denom, 0, 1)
    nearest = a[None] + t[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - nearest) ** 2).sum(-1)).min(axis=1)


def hausdorff(mine: list[np.ndarray], ref: list[np.ndarray]) -> float:
    there = point_to_polylines(np.concatenate(mine), ref).max()
    back = point_to_polylines(np.concatenate(ref), mine).max()
    return float(max(there, back))


PATHS = {
    "L abs": "M 10 10 L 100 20 L 50 80",
    "l rel": "m 10 10 l 90 10 l -50 60",
    "H V abs+rel": "M 10 10 H 100 V 100 h -50 v -30",
    "C S abs": "M 10 10 C 20 80 80 80 100 10 S 180 -50 200 50",
    "c s rel": "m 10 10 c 10 70 70 70 90 0 s 80 -60 100 40",
    "S without C": "M 10 10 S 80 80 100 10",
    "Q T abs": "M 10 100 Q 50 10 100 100 T 200 100",
    "q t rel": "m 10 100 q 40 -90 90 0 t 100 0 t 40 0",
    "T without Q": "M 10 100 T 60 60",
    "A abs": "M 50 50 A 40 20 30 1 0 150 80",
    "a rel": "m 50 50 a 40 20 30 0 1 100 30",
    "a compact flags": "M 60 60 a20 20 0 1110 0",
    "A radii too small": "M 20 128 A 5 5 0 0 1 236 128",
    "A big circle": "M 8 128 A 120 120 0 1 1 248 128 A 120 120 0 1 1 8 128",
    "A rotated ellipse": "M 40 128 A 110 40 -35 0 0 220 100",
    "A zero radius": "M 10 10 A 0 20 0 0 1 90 90",
    "implicit lineto": "M 10 10 20 20 30 10 m 5 5 10 0 0 10",
    "compact numbers": "M10,10c5-5,10 5,15 0l.5.5-1e1 2E1",
    "multiple subpaths": "M 10 10 L 50 10 L 50 50 Z M 100 100 l 20 0 l 0 20 z L 200 200",
    "z then relative": "M 10 10 l 30 0 l 0 30 z l 40 40",
}


@pytest.mark.filterwarnings("ignore:Replacing degenerate")
@pytest.mark.parametrize("d", list(PATHS.values()), ids=list(PATHS))
def test_path_commands_match_svgpathtools(d: str) -> None:
    sketch = load_svg(doc(f'<path d="{d}" stroke="black" fill="none"/>'), clip_edge=False)
    assert hausdorff(sketch_polyline(sketch), reference_polyline(d)) <= TOL


def test_subpaths_become_strokes_with_closed_flags() -> None:
    sketch = load_svg(doc(f'<path d="{PATHS["multiple subpaths"]}" stroke="black" fill="none"/>'))
    # Subpaths: closed triangle, closed relative triangle, and the L after z starting a new one.
    assert sketch.num_strokes == 3
    assert sketch.closed.tolist() == [True, True, False]
    assert sketch.segments_per_stroke().tolist() == [3, 3, 1]
    # The stroke after "z" starts at the closed subpath's first point.
    assert np.allclose(sketch.stroke_points(2)[0], [100, 100])


def test_zero_length_closing_segment_is_dropped() -> None:
    explicit = load_svg(doc('<path d="M 0 0 L 10 0 L 10 10 L 0 0 Z" stroke="black"/>'))
    implied = load_svg(doc('<path d="M 0 0 L 10 0 L 10 10 Z" stroke="black"/>'))
    assert explicit.segments_per_stroke().tolist() == [3]
    assert implied.segments_per_stroke().tolist() == [3]
    assert explicit.num_points == implied.num_points == 9  # closed: 3n points, endpoints shared
    np.testing.assert_allclose(explicit.points, implied.points)


def test_lines_and_quadratics_are_exact_cubics() -> None:
    sketch = load_svg(doc('<path d="M 0 0 L 30 60 Q 90 0 120 60" stroke="black"/>'))
    p = sketch.points
    np.testing.assert_allclose(p[:4], [[0, 0], [10, 20], [20, 40], [30, 60]], atol=1e-12)
    np.testing.assert_allclose(
        p[4:7], [[30 + 2 / 3 * 60, 60 - 2 / 3 * 60], [120 - 2 / 3 * 30, 60 - 2 / 3 * 60], [120, 60]], atol=1e-12
    )


def test_path_data_error_keeps_the_part_before_it() -> None:
    sketch = load_svg(doc('<path d="M 10 10 L 50 50 L 60 # 70 80" stroke="black"/>'))
    assert sketch.segments_per_stroke().tolist() == [1]
    assert any("path's data has an error" in w for w in sketch.warnings)


SHAPES = {
    "line": ("line", {"x1": "10", "y1": "20", "x2": "200", "y2": "120"}, line2pathd),
    "polyline": ("polyline", {"points": "10,10 60,80 120,30 200,200"}, polyline2pathd),
    "polygon": ("polygon", {"points": "10,10 60,80 120,30"}, polygon2pathd),
    "rect": ("rect", {"x": "20", "y": "30", "width": "150", "height": "90"}, rect2pathd),
    "rounded rect": (
        "rect",
        {"x": "20", "y": "30", "width": "150", "height": "90", "rx": "30", "ry": "20"},
        rect2pathd,
    ),
    "circle": ("circle", {"cx": "128", "cy": "128", "r": "110"}, ellipse2pathd),
    "ellipse": ("ellipse", {"cx": "128", "cy": "100", "rx": "120", "ry": "50"}, ellipse2pathd),
}


@pytest.mark.parametrize("name", list(SHAPES))
def test_shapes_match_svgpathtools(name: str) -> None:
    tag, attrs, to_d = SHAPES[name]
    attr_text = " ".join(f'{k}="{v}"' for k, v in attrs.items())
    sketch = load_svg(doc(f'<{tag} {attr_text} stroke="black" fill="none"/>'))
    assert hausdorff(sketch_polyline(sketch), reference_polyline(to_d(etree.Element(tag, attrs)))) <= TOL
    assert sketch.num_strokes == 1
    assert bool(sketch.closed[0]) == (tag in ("polygon", "rect", "circle", "ellipse"))


def test_rect_rx_only_rounds_both_axes() -> None:
    one = load_svg(doc('<rect x="10" y="10" width="100" height="60" rx="15" stroke="black"/>'))
    both = load_svg(doc('<rect x="10" y="10" width="100" height="60" rx="15" ry="15" stroke="black"/>'))
    np.testing.assert_allclose(one.points, both.points)


def affine(a, b, c, d, e, f) -> np.ndarray:
    return np.array([[a, c, e], [b, d, f], [0, 0, 1.0]])


def rot(deg: float, cx: float = 0.0, cy: float = 0.0) -> np.ndarray:
    r = math.radians(deg)
    return (
        affine(1, 0, 0, 1, cx, cy)
        @ affine(math.cos(r), math.sin(r), -math.sin(r), math.cos(r), 0, 0)
        @ affine(1, 0, 0, 1, -cx, -cy)
    )


TRANSFORMS = {
    "matrix(0.8 0.3 -0.2 1.1 10 -5)": affine(0.8, 0.3, -0.2, 1.1, 10, -5),
    "translate(12 -7)": affine(1, 0, 0, 1, 12, -7),
    "translate(9)": affine(1, 0, 0, 1, 9, 0),
    "scale(1.5 0.5)": affine(1.5, 0, 0, 0.5, 0, 0),
    "scale(0.7)": affine(0.7, 0, 0, 0.7, 0, 0),
    "rotate(30)": rot(30),
    "rotate(-45 100 80)": rot(-45, 100, 80),
    "skewX(20)": affine(1, 0, math.tan(math.radians(20)), 1, 0, 0),
    "skewY(-15)": affine(1, math.tan(math.radians(-15)), 0, 1, 0, 0),
    "translate(20,10) rotate(15) scale(0.8, 1.2)": affine(1, 0, 0, 1, 20, 10) @ rot(15) @ affine(0.8, 0, 0, 1.2, 0, 0),
}
SHAPE_BODY = '<path d="M 30 40 C 60 10 120 90 150 50 L 170 120"/><circle cx="90" cy="150" r="30"/>'


@pytest.mark.parametrize("transform", list(TRANSFORMS))
def test_transforms(transform: str) -> None:
    plain = load_svg(doc(f'<g stroke="black" fill="none">{SHAPE_BODY}</g>'))
    moved = load_svg(doc(f'<g stroke="black" fill="none" transform="{transform}">{SHAPE_BODY}</g>'), clip_edge=False)
    m = TRANSFORMS[transform]
    expected = plain.points @ m[:2, :2].T + m[:2, 2]
    assert moved.num_points == plain.num_points  # a circle's pieces do not depend on a mild transform here
    np.testing.assert_allclose(moved.points, expected, atol=1e-9)


def test_nested_transforms_compose_and_element_transform_applies_last() -> None:
    body = (
        '<g transform="translate(50 0)"><g transform="scale(2)">'
        '<path d="M 10 10 L 20 10" transform="rotate(90)" stroke="black"/></g></g>'
    )
    sketch = load_svg(doc(body))
    m = affine(1, 0, 0, 1, 50, 0) @ affine(2, 0, 0, 2, 0, 0) @ rot(90)
    expected = np.array([[10, 10], [20, 10]]) @ m[:2, :2].T + m[:2, 2]
    np.testing.assert_allclose(sketch.points[[0, 3]], expected, atol=1e-9)
    # Stroke width scales with the transform (default width 1, uniform scale 2).
    assert sketch.widths[0] == pytest.approx(2.0)


def test_invalid_transform_is_a_sketch_error() -> None:
    with pytest.raises(SketchError, match="transform"):
        load_svg(doc('<path d="M 0 0 L 1 1" stroke="black" transform="rotate(oops)"/>'))


def test_viewbox_maps_into_the_canvas_centred() -> None:
    sketch = load_svg(
        doc(
            '<path d="M -50 -50 L 50 50 M 0 0 L 50 -50" stroke="black"/>',
            'viewBox="-50 -50 100 100" width="10cm" height="10cm"',
        )
    )
    np.testing.assert_allclose(sketch.points[[0, 3, 4]], [[0, 0], [256, 256], [128, 128]], atol=1e-9)
    assert sketch.viewbox.doc_width == pytest.approx(96 / 2.54 * 10)
    assert sketch.widths[0] == pytest.approx(2.56)  # 1 user unit = 2.56 canvas px


def test_wide_viewbox_keeps_aspect_and_centres_vertically() -> None:
    sketch = load_svg(doc('<path d="M 0 0 L 200 100" stroke="black"/>', 'viewBox="0 0 200 100"'))
    np.testing.assert_allclose(sketch.points[[0, 3]], [[0, 64], [256, 192]], atol=1e-9)
    # width/height absent: the viewBox size is the document size
    assert (sketch.viewbox.doc_width, sketch.viewbox.doc_height) == (200, 100)


@pytest.mark.parametrize(
    "attrs, size",
    [
        ('width="2in" height="1in"', (192, 96)),
        ('width="72pt" height="6pc"', (96, 96)),
        ('width="300"', (300, 300)),  # no viewBox: the missing side copies the other
        ('width="50mm" viewBox="0 0 10 20"', (96 / 25.4 * 50, 96 / 25.4 * 100)),
    ],
)
def test_document_units(attrs: str, size: tuple[float, float]) -> None:
    sketch = load_svg(doc('<path d="M 1 1 L 5 5" stroke="black"/>', attrs))
    assert (sketch.viewbox.doc_width, sketch.viewbox.doc_height) == pytest.approx(size)


def test_export_returns_to_user_coordinates_and_viewbox() -> None:
    attrs = 'viewBox="-20 10 400 300" width="800" height="600" preserveAspectRatio="xMinYMax slice"'
    source = doc('<path d="M -10 20.5 C 100 300 200 -40 379.25 305" stroke="#123456" stroke-width="4"/>', attrs)
    sketch = load_svg(source)
    out = static_animation(sketch, 2).frame_svg(0)
    assert 'viewBox="-20 10 400 300"' in out and 'width="800" height="600"' in out
    assert 'preserveAspectRatio="xMinYMax slice"' in out
    assert 'stroke-width="4"' in out and 'stroke="#123456"' in out
    d = re.search(r' d="([^"]+)"', out).group(1)
    numbers = [float(v) for v in re.findall(r"-?\d+\.?\d*", d)]
    np.testing.assert_allclose(numbers, [-10, 20.5, 100, 300, 200, -40, 379.25, 305], atol=0.005)


def test_invalid_preserve_aspect_ratio_falls_back_to_default() -> None:
    sketch = load_svg(doc('<path d="M 1 1 L 5 5" stroke="black"/>', 'viewBox="0 0 10 10" preserveAspectRatio="evil()"'))
    assert sketch.viewbox.preserve_aspect_ratio == "xMidYMid meet"


def test_style_cascade() -> None:
    body = """
    <g stroke="red" stroke-width="4" opacity="0.5" style="stroke-opacity:0.8">
      <path d="M 0 0 L 10 0"/>
      <path d="M 0 5 L 10 5" stroke="#00ff00" style="stroke:rgb(0, 0, 255); stroke-width:2px"/>
      <g fill="rgba(255, 0, 0, 0.5)" opacity="0.5"><path d="M 0 9 L 9 9 L 5 15 Z" stroke="none"/></g>
      <path d="M 0 20 L 10 20" stroke="currentColor" color="#abc"/>
      <path d="M 0 30 L 10 30" stroke="lightblue" stroke-opacity="50%"/>
    </g>"""
    sketch = load_svg(doc(body))
    assert sketch.num_strokes == 5
    np.testing.assert_allclose(sketch.colors[0], [1, 0, 0])
    assert sketch.widths[0] == pytest.approx(4) and sketch.opacities[0] == pytest.approx(0.5 * 0.8)
    # style beats the presentation attribute; widths and opacities inherit
    np.testing.assert_allclose(sketch.colors[1], [0, 0, 1])
    assert sketch.widths[1] == pytest.approx(2) and sketch.opacities[1] == pytest.approx(0.4)
    # group opacities multiply; rgba alpha folds into the fill opacity; stroke none -> 0
    assert sketch.fill_opacities[2] == pytest.approx(0.5 * 0.5 * 0.5) and sketch.opacities[2] == 0
    np.testing.assert_allclose(sketch.fills[2], [1, 0, 0])
    np.testing.assert_allclose(sketch.colors[3], [0xAA / 255, 0xBB / 255, 0xCC / 255])
    np.testing.assert_allclose(sketch.colors[4], [0xAD / 255, 0xD8 / 255, 0xE6 / 255])
    assert sketch.opacities[4] == pytest.approx(0.25)
    # default fill is black: the closed triangle above is the only filled stroke besides defaults
    assert sketch.filled.tolist() == [True, True, True, True, True]


def test_default_fill_is_black_and_fill_none_is_not_filled() -> None:
    sketch = load_svg(doc('<path d="M 0 0 L 9 0 L 9 9 Z"/><path d="M 0 0 L 5 5" stroke="black" fill="none"/>'))
    assert sketch.filled.tolist() == [True, False]
    assert sketch.opacities.tolist() == [0.0, 1.0]  # SVG's default stroke is none


def test_display_and_visibility() -> None:
    body = """
    <g display="none"><path d="M 0 0 L 9 9" stroke="black"/></g>
    <path d="M 0 0 L 8 8" stroke="black" style="display:none"/>
    <g visibility="hidden">
      <path d="M 0 0 L 7 7" stroke="black"/>
      <path d="M 1 2 L 3 4" stroke="black" visibility="visible"/>
    </g>
    <path d="M 5 6 L 7 8" stroke="black"/>"""
    sketch = load_svg(doc(body))
    assert sketch.num_strokes == 2
    np.testing.assert_allclose(sketch.points[[0, 4]], [[1, 2], [5, 6]])


def test_ignored_elements_warn_and_never_fail() -> None:
    body = """
    <title>t</title><desc>d</desc><defs><linearGradient id="g"/></defs>
    <text x="1" y="1">hello</text><image href="a.png" width="5" height="5"/><use href="#g"/>
    <path d="M 0 0 L 9 9" stroke="black"/>"""
    sketch = load_svg(doc(body))
    assert sketch.num_strokes == 1
    text = " ".join(sketch.warnings)
    for word in ("text", "image", "<use>", "definition", "title"):
        assert word in text
    # warnings are fixed sentences: nothing of the file's text is echoed
    assert "hello" not in text and "a.png" not in text


def test_gradient_paint_falls_back_to_grey_with_a_warning() -> None:
    sketch = load_svg(doc('<path d="M 0 0 L 9 9" stroke="url(#g)"/><path d="M 0 0 L 5 5" stroke="url(#g) #ff0000"/>'))
    np.testing.assert_allclose(sketch.colors, [[0.5, 0.5, 0.5], [1, 0, 0]])
    assert any("gradient" in w for w in sketch.warnings)


def test_source_kinds_are_equivalent(tmp_path) -> None:
    text = doc('<path d="M 10 10 C 20 20 30 20 40 10" stroke="black"/>')
    path = tmp_path / "s.svg"
    path.write_text(text)
    a, b, c = load_svg(text), load_svg(path), load_svg(text.encode())
    d = load_svg(str(path))
    for other in (b, c, d):
        np.testing.assert_array_equal(a.points, other.points)


def test_round_trip_keeps_every_control_point() -> None:
    body = """
    <g transform="rotate(10 128 128)" stroke="#336699" stroke-width="2.5">
      <path d="M 20 30 C 40 0 90 60 120 30 S 200 90 230 40" fill="none"/>
      <path d="M 60 160 q 30 -40 60 0 t 60 0 z" fill="#ffcc00" fill-opacity="0.5"/>
      <circle cx="128" cy="200" r="30" fill="none"/>
      <path d="M 10 240 A 30 20 0 0 1 80 230" fill="none"/>
    </g>"""
    sketch = load_svg(doc(body, 'viewBox="0 0 512 512" width="512" height="512"'), clip_edge=False)
    rng = np.random.default_rng(3)
    frames = sketch.points[None] + rng.normal(0, 3, (5, *sketch.points.shape))
    animation = Animation(sketch, frames, fps=10)
    again = load_svg(animation.frame_svg(0), clip_edge=False)
    assert np.abs(again.points - frames[0]).max() <= 1e-2
    np.testing.assert_array_equal(again.offsets, sketch.offsets)
    np.testing.assert_array_equal(again.closed, sketch.closed)
    np.testing.assert_allclose(again.widths, sketch.widths, atol=1e-4)
    np.testing.assert_allclose(again.fill_opacities, sketch.fill_opacities, atol=1e-4)
    np.testing.assert_allclose(again.colors, sketch.colors, atol=1 / 255)
    back = load_animation(animation.to_svg())
    assert back.num_frames == 5 and back.fps == pytest.approx(10)
    assert np.abs(back.frames - frames).max() <= 1e-2


def test_round_trip_in_small_user_units_stays_within_tolerance() -> None:
    # 1 user unit = 25.6 canvas px: the writer adds decimals so canvas accuracy holds.
    sketch = load_svg(
        doc(
            '<path d="M 1.23456 2.34567 C 3.1 4.2 5.3 6.4 7.5 8.6" stroke="black" stroke-width="0.1"/>',
            'viewBox="0 0 10 10"',
        )
    )
    again = load_svg(static_animation(sketch, 1).frame_svg(0))
    assert np.abs(again.points - sketch.points).max() <= 1e-2


def test_canvas_size_option() -> None:
    sketch = load_svg(doc('<path d="M 0 0 L 256 256" stroke="black"/>'), canvas=512)
    assert sketch.canvas == 512
    np.testing.assert_allclose(sketch.points[[0, 3]], [[0, 0], [512, 512]])


def test_nested_svg_viewport_maps_its_viewbox() -> None:
    body = (
        '<svg x="100" y="50" width="100" height="50" viewBox="0 0 10 10"><path d="M 0 0 L 10 10" stroke="black"/></svg>'
    )
    sketch = load_svg(doc(body))
    # 10x10 viewBox meets a 100x50 viewport: scale 5, centred horizontally (x offset 25).
    np.testing.assert_allclose(sketch.points[[0, 3]], [[125, 50], [175, 100]], atol=1e-9)


def test_groups_links_and_foreign_elements() -> None:
    body = (
        '<a href="#x"><path d="M 1 1 L 2 2" stroke="black"/></a>'
        '<sodipodi:namedview xmlns:sodipodi="http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd"/>'
    )
    sketch = load_svg(doc(body))
    assert sketch.num_strokes == 1
    assert any("other XML namespaces" in w for w in sketch.warnings)


def test_arcs_under_transform_and_viewbox_stay_within_tolerance() -> None:
    # Exact ellipse samples (svgpathtools), pushed through the same affine maps, are the reference.
    d = "M 10 30 A 25 12 20 1 1 60 35 a 30 30 0 0 0 -40 10"
    transform = affine(3.0, 0.4, 1.2, 0.5, 5, 8)  # strong anisotropic scale plus skew
    body = f'<g transform="matrix(3 0.4 1.2 0.5 5 8)"><path d="{d}" stroke="black" fill="none"/></g>'
    sketch = load_svg(doc(body, 'viewBox="0 0 128 64" width="256" height="128"'), clip_edge=False)
    to_canvas = affine(2, 0, 0, 2, 0, 64) @ transform  # 128 user units across 256 canvas px, centred
    ref = [p @ to_canvas[:2, :2].T + to_canvas[:2, 2] for p in reference_polyline(d, samples=256)]
    assert hausdorff(sketch_polyline(sketch, samples=256), ref) <= TOL
