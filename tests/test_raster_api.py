"""The rasterizer's public API: shapes, dtypes, alpha output, options and their validation."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_raster_cases import line, two_strokes

import livesketch
from livesketch.raster import RasterConfig, Rasterizer
from livesketch.raster.config import BUCKETS
from livesketch.raster.flatten import flatten, segment_counts


def test_render_shapes_and_default_points():
    sketch = two_strokes()
    still = livesketch.render(sketch, size=20)
    assert still.shape == (1, 3, 20, 20) and still.dtype == torch.float32
    assert 0 <= still.min() and still.max() <= 1 and still.min() < 0.5
    frames = torch.tensor(np.stack([sketch.points, sketch.points + 1]), dtype=torch.float32)
    assert livesketch.render(sketch, frames, size=20).shape == (2, 3, 20, 20)
    assert torch.equal(livesketch.render(sketch, sketch.points, size=20), livesketch.render(sketch, size=20))


def test_float64_points_render_in_float64():
    sketch = two_strokes()
    out = livesketch.render(sketch, torch.tensor(sketch.points), size=20)
    assert out.dtype == torch.float64


def test_alpha_output_is_premultiplied_and_matches_rgb_on_white():
    sketch = two_strokes()
    rgba = livesketch.render(sketch, size=24, alpha=True)
    rgb = livesketch.render(sketch, size=24)
    assert rgba.shape == (1, 4, 24, 24)
    a = rgba[:, 3:]
    assert torch.all(rgba[:, :3] <= a + 1e-6)
    assert torch.allclose(rgba[:, :3] + (1 - a), rgb, atol=1e-6)
    assert a.max() == 1 and a.min() == 0


def test_opacity_and_colour_are_applied():
    sketch = livesketch.Sketch.from_strokes([line((2, 12), (22, 12))], width=6.0, canvas=24)
    sketch.colors[0] = [1.0, 0.0, 0.0]
    sketch.opacities[0] = 0.5
    centre = livesketch.render(sketch, size=24)[0, :, 12, 12]
    assert torch.allclose(centre, torch.tensor([1.0, 0.5, 0.5]), atol=1e-6)


def test_bad_input_is_refused_with_one_line():
    sketch = two_strokes()
    with pytest.raises(ValueError, match="points must be"):
        Rasterizer(sketch, 24)(torch.zeros(3, 5, 2))
    with pytest.raises(ValueError, match="widths must be"):
        Rasterizer(sketch, 24)(torch.tensor(sketch.points), torch.ones(3))
    with pytest.raises(TypeError, match="unknown render option"):
        livesketch.render(sketch, size=24, supersampling=2)
    with pytest.raises(ValueError):
        Rasterizer(sketch, 0)
    for bad in (
        dict(supersample=0),
        dict(supersample=1.5),
        dict(softness=-1),
        dict(chunk=0),
        dict(tile=0),
        dict(tile=100),
        dict(tolerance=0),
    ):
        with pytest.raises(ValueError):
            RasterConfig(**bad)


def test_piece_counts_follow_curvature_in_buckets():
    straight = torch.tensor(line((0, 0), (100, 30)), dtype=torch.float32)
    gentle = torch.tensor([[0, 0], [30, 20], [60, 20], [90, 0]], dtype=torch.float32)
    wild = torch.tensor([[0, 0], [200, 150], [-150, 200], [90, 0]], dtype=torch.float32)
    ctrl = torch.stack([straight, gentle, wild])[None]
    counts = segment_counts(ctrl, 0.1)
    assert counts.tolist() == [[8, 16, 64]]
    assert set(counts.flatten().tolist()) <= set(BUCKETS)
    # Bucketed: a small move of the control points keeps the same polyline shape.
    assert torch.equal(
        segment_counts(ctrl + 0.3 * torch.randn(ctrl.shape, generator=torch.Generator().manual_seed(0)), 0.1), counts
    )
    # A finer tolerance asks for more pieces.
    assert segment_counts(ctrl, 0.01)[0, 1] > counts[0, 1]
    a, b, frame, segment = flatten(ctrl, counts)
    assert len(a) == 8 + 16 + 64
    # Consecutive pieces of a cubic join exactly, and the ends are the curve's end points.
    first = segment == 1
    assert torch.equal(a[first][1:], b[first][:-1])
    assert torch.equal(a[first][0], gentle[0]) and torch.equal(b[first][-1], gentle[3])


def test_tolerance_option_trades_pieces_for_accuracy():
    sketch = livesketch.Sketch.from_strokes(
        [np.array([[4.0, 40.0], [10.0, -20.0], [40.0, 60.0], [44.0, 4.0]])], width=1.0, canvas=48
    )
    fine = livesketch.render(sketch, size=48, tolerance=0.02)
    coarse = livesketch.render(sketch, size=48, tolerance=5.0)
    default = livesketch.render(sketch, size=48)
    assert (coarse - fine).abs().max() > (default - fine).abs().max()


def test_softness_reaches_further():
    sketch = livesketch.Sketch.from_strokes([line((12, 2), (12, 22))], width=2.0, canvas=24)
    points = torch.tensor(sketch.points, dtype=torch.float32, requires_grad=True)
    # The pixel centre (14.5, 12.5) is 2.5 px from the centre line: beyond r + 0.5 = 1.5 px.
    for softness, expect_gradient in ((0.0, False), (2.0, True)):
        points.grad = None
        livesketch.render(sketch, points, size=24, softness=softness)[0, 0, 12, 14].backward()
        assert bool(points.grad.abs().sum() > 0) == expect_gradient
