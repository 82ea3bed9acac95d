"""What must not change the image: translation, transposition, order, batching, tiling, chunking."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_raster_cases import curvy, line, two_strokes

from livesketch.raster import RasterConfig, Rasterizer
from livesketch.sketch import Sketch


def image(sketch: Sketch, size: int = 64, config: RasterConfig = RasterConfig(), points=None) -> torch.Tensor:
    pts = torch.tensor(sketch.points if points is None else points, dtype=torch.float32)
    with torch.no_grad():
        return Rasterizer(sketch, size, config)(pts)


def filled_scene() -> Sketch:
    """A black curve over a coloured, transparent, filled ring on a 64 px canvas."""
    return two_strokes(canvas=64)


def test_integer_translation_shifts_the_image():
    sketch = filled_scene()
    before = image(sketch)
    dx, dy = 5, 3
    after = image(sketch, points=sketch.points + [dx, dy])
    assert torch.allclose(after[:, :, dy:, dx:], before[:, :, :-dy, :-dx], atol=1e-5)


def test_swapping_x_and_y_transposes_the_image():
    sketch = filled_scene()
    swapped = image(sketch, points=sketch.points[:, ::-1].copy())
    assert torch.allclose(swapped, image(sketch).transpose(2, 3), atol=1e-6)


def reverse_stroke(points: np.ndarray, closed: bool) -> np.ndarray:
    """The same curve traversed the other way (a closed one still starts at its first point)."""
    if closed:
        return np.concatenate([points[:1], points[1:][::-1]])
    return points[::-1].copy()


def test_reversing_strokes_changes_nothing():
    sketch = filled_scene()
    parts = [reverse_stroke(sketch.stroke_points(s), bool(sketch.closed[s])) for s in range(sketch.num_strokes)]
    reversed_image = image(sketch, points=np.concatenate(parts))
    # Equal up to float32 rounding of distances measured from the other end (~1 ulp of 64 px).
    assert torch.allclose(reversed_image, image(sketch), atol=1e-5)


def test_permuting_same_colour_strokes_changes_nothing():
    sketch = curvy(64, 8, seed=2)
    order = np.random.default_rng(0).permutation(sketch.num_strokes)
    permuted = Sketch.from_strokes([sketch.stroke_points(s) for s in order], width=float(sketch.widths[0]), canvas=64)
    assert torch.allclose(image(permuted), image(sketch), atol=1e-6)


def test_colour_order_matters_as_in_painters_order():
    # The control for the test above: with different colours, the later stroke is on top.
    strokes = [line((8, 8), (56, 56)), line((8, 56), (56, 8))]
    sketch = Sketch.from_strokes(strokes, canvas=64, width=4.0)
    sketch.colors[1] = [1.0, 0.0, 0.0]
    swapped = Sketch.from_strokes(strokes[::-1], canvas=64, width=4.0)
    swapped.colors[0] = [1.0, 0.0, 0.0]
    assert (image(swapped) - image(sketch)).abs().max() > 0.5


def test_batch_equals_frames_one_by_one():
    sketch = filled_scene()
    frames = sketch.points[None] + np.random.default_rng(1).normal(0, 1.5, (5,) + sketch.points.shape)
    batch = image(sketch, points=frames)
    for i, f in enumerate(frames):
        assert torch.allclose(batch[i : i + 1], image(sketch, points=f), atol=1e-6)


@pytest.mark.parametrize(
    "config",
    [
        RasterConfig(tile=4),
        RasterConfig(tile=16),
        RasterConfig(tile=7),
        RasterConfig(chunk=1),
        RasterConfig(chunk=2, tile=3),
    ],
)
def test_tile_and_chunk_size_change_nothing(config):
    sketch = filled_scene()
    frames = torch.tensor(
        sketch.points[None] + np.random.default_rng(2).normal(0, 1.5, (3,) + sketch.points.shape), dtype=torch.float32
    )
    weight = torch.rand((3, 3, 64, 64), generator=torch.Generator().manual_seed(0))
    results = []
    for cfg in (RasterConfig(), config):
        p = frames.clone().requires_grad_(True)
        w = torch.tensor(sketch.widths, dtype=torch.float32, requires_grad=True)
        out = Rasterizer(sketch, 64, cfg)(p, w)
        (out * weight).sum().backward()
        results.append((out.detach(), p.grad, w.grad))
    (a, ga, wa), (b, gb, wb) = results
    assert torch.allclose(a, b, atol=1e-6)
    assert torch.allclose(ga, gb, atol=1e-4, rtol=1e-5)
    assert torch.allclose(wa, wb, atol=1e-4, rtol=1e-5)


def test_size_scales_the_canvas():
    # A stroke at canvas x = 32 of a 64 canvas is at pixel column 64 of a 128 image.
    sketch = Sketch.from_strokes(
        [np.array([[32.0, 10.0], [32.0, 20.0], [32.0, 40.0], [32.0, 50.0]])], width=2.0, canvas=64
    )
    big = image(sketch, size=128)[0, 0]
    columns = (big < 0.5).any(dim=0).nonzero()[:, 0]
    assert columns.min() >= 62 and columns.max() <= 65
    assert big.shape == (128, 128)
