"""The rasterizer against cairosvg: the example and paper sketches, straight lines, fills and colours."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import FIGURE, corpus_paths
from test_raster_cases import line, two_strokes

import livesketch
from livesketch.raster import RasterConfig, Rasterizer
from livesketch.raster.reference import cairo_render, sketch_svg
from livesketch.sketch import Sketch


def ours(sketch: Sketch, size: int, **options) -> np.ndarray:
    with torch.no_grad():
        image = livesketch.render(sketch, size=size, **options)[0]
    return image.permute(1, 2, 0).double().numpy()


def errors(out: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    """(mean abs error over pixels inked in either image, fraction of pixels off by > 0.1)."""
    err = np.abs(out - ref).max(axis=-1)
    ink = (out.min(axis=-1) < 0.999) | (ref.min(axis=-1) < 0.999)
    return float(err[ink].mean()), float((err > 0.1).mean())


@pytest.mark.parametrize("size", [256, 512])
def test_corpus_sketches_match_cairo(size):
    # the examples bring fills, colours, arcs, circles, ellipses and transforms; the paper's plain strokes
    for path in corpus_paths():
        sketch = livesketch.load_svg(path)
        mean, off = errors(ours(sketch, size), cairo_render(path.read_bytes(), size))
        assert mean <= 0.04, f"{path.name} at {size}: mean error {mean:.4f}"
        assert off < 0.005, f"{path.name} at {size}: {off:.2%} of pixels off by > 0.1"


def test_axis_aligned_lines_match_cairo_away_from_the_caps():
    worst = 0.0
    for width in (0.3, 0.7, 1.0, 1.7, 3.0, 6.25):
        for offset in (0.0, 0.25, 0.5, 0.8):
            x0, x1, y = 6.3, 40.6, 20 + offset
            sketch = Sketch.from_strokes([line((x0, y), (x1, y))], width=width, canvas=48)
            for vertical in (False, True):
                s = sketch.with_points(sketch.points[:, ::-1].copy()) if vertical else sketch
                err = np.abs(ours(s, 48) - cairo_render(sketch_svg(s), 48)).max(axis=-1)
                err = err.T if vertical else err
                # The round caps are curved; "straight" means the columns clear of them.
                worst = max(worst, float(err[:, int(x0 + width / 2 + 2) : int(x1 - width / 2 - 2)].max()))
    assert worst <= 0.07


def test_filled_coloured_transparent_strokes_match_cairo():
    sketch = two_strokes(canvas=96)
    for size in (96, 192):
        mean, off = errors(ours(sketch, size), cairo_render(sketch_svg(sketch), size))
        assert mean <= 0.04 and off < 0.005, (size, mean, off)


def test_open_filled_stroke_is_closed_for_the_fill():
    # SVG fills an open subpath as if closed by a straight edge; the fill must reach that edge.
    arc = np.array([[10.0, 40.0], [10.0, 5.0], [40.0, 5.0], [40.0, 40.0]])
    sketch = Sketch.from_strokes([arc], width=1.5, canvas=48)
    sketch.fill_opacities[0] = 1.0
    sketch.fills[0] = [0.2, 0.8, 0.3]
    mean, off = errors(ours(sketch, 48), cairo_render(sketch_svg(sketch), 48))
    assert mean <= 0.04 and off < 0.005, (mean, off)


def test_open_filled_stroke_with_a_tilted_closing_edge_matches_cairo():
    # The implicit closing edge runs diagonally through pixels, off the pixel grid: without it the
    # rows it spans have an unmatched crossing and the fill leaks to the canvas edge.
    arc = np.array([[7.3, 42.6], [4.1, 8.7], [36.2, 3.9], [41.4, 25.3]])
    sketch = Sketch.from_strokes([arc], width=1.2, canvas=48)
    sketch.fill_opacities[0] = 1.0
    sketch.fills[0] = [0.1, 0.3, 0.8]
    for size in (48, 96):
        mean, off = errors(ours(sketch, size), cairo_render(sketch_svg(sketch), size))
        assert mean <= 0.02 and off < 0.005, (size, mean, off)


def test_overlapping_self_intersecting_fill_uses_nonzero_winding():
    # A loop traced twice in the same direction has winding 2 inside: still filled under non-zero.
    r = 0.5523
    unit = np.array(
        [[1, 0], [1, r], [r, 1], [0, 1], [-r, 1], [-1, r], [-1, 0], [-1, -r], [-r, -1], [0, -1], [r, -1], [1, -r]]
    )
    ring = 24 + 14 * unit
    twice = np.concatenate([ring, ring])
    sketch = Sketch.from_strokes([twice, 24 + 6 * unit[::-1]], closed=[True, True], width=1.0, canvas=48)
    sketch.fill_opacities[:] = 1.0
    sketch.fills[:] = [[0.9, 0.8, 0.1], [0.1, 0.2, 0.9]]
    mean, off = errors(ours(sketch, 48), cairo_render(sketch_svg(sketch), 48))
    assert mean <= 0.04 and off < 0.005, (mean, off)


def test_supersampling_brings_the_image_closer_to_cairo():
    sketch = livesketch.load_svg(FIGURE)
    ref = cairo_render(FIGURE.read_bytes(), 256)
    plain, _ = errors(ours(sketch, 256), ref)
    fine, _ = errors(ours(sketch, 256, supersample=3), ref)
    assert fine < plain


def test_rasterizer_and_render_agree():
    sketch = two_strokes()
    direct = Rasterizer(sketch, 40, RasterConfig())(torch.tensor(sketch.points, dtype=torch.float32))
    assert torch.equal(direct, livesketch.render(sketch, size=40))
