"""Gradients of the rasterizer: float64 gradcheck on tiny cases, float32 finite differences."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_raster_cases import corner, curvy, two_strokes

from livesketch.raster import RasterConfig, Rasterizer


def check(sketch, config=RasterConfig(), size=24, alpha=False, widths=True, seed=0):
    raster = Rasterizer(sketch, size, config)
    points = torch.tensor(sketch.points, dtype=torch.float64, requires_grad=True)
    w = torch.tensor(sketch.widths, dtype=torch.float64, requires_grad=widths)
    weight = torch.rand(
        (1, 4 if alpha else 3, size, size), dtype=torch.float64, generator=torch.Generator().manual_seed(seed)
    )
    return torch.autograd.gradcheck(
        lambda p, w: (raster(p, w, alpha=alpha) * weight).sum(), (points, w), eps=1e-6, atol=1e-5
    )


@pytest.mark.parametrize(
    "config",
    [RasterConfig(), RasterConfig(softness=0.8), RasterConfig(supersample=2, tile=4), RasterConfig(tile=5, chunk=1)],
    ids=["box", "soft", "supersample", "odd-tile"],
)
def test_gradcheck_points_and_widths(config):
    assert check(two_strokes(), config)


def test_gradcheck_premultiplied_alpha_output():
    assert check(two_strokes(), alpha=True)


def test_gradcheck_sub_pixel_width():
    sketch = two_strokes()
    sketch.widths[:] = [0.6, 0.35]
    assert check(sketch)


@pytest.mark.parametrize("width", [2.2, 1.4])
def test_gradcheck_at_a_shared_vertex(width):
    # Pixel centres at the vertex and just outside the corner, where both segments' nearest
    # point is the shared vertex: a double-counted gradient would be twice the finite difference.
    sketch = corner(width)
    assert check(sketch)
    raster = Rasterizer(sketch, 24)
    points = torch.tensor(sketch.points, dtype=torch.float64, requires_grad=True)
    image = raster(points)
    y, x = 5, 12  # the pixel centre (12.5, 5.5), 1 px above the vertex (12.5, 6.5)
    image[0, 0, y, x].backward()
    analytic = points.grad[3, 1].item()
    eps = 1e-5
    moved = []
    for sign in (1, -1):
        p = points.detach().clone()
        p[3, 1] += sign * eps
        moved.append(raster(p)[0, 0, y, x].item())
    numeric = (moved[0] - moved[1]) / (2 * eps)
    assert abs(numeric) > 0.1
    assert analytic == pytest.approx(numeric, rel=1e-4, abs=1e-7)


def test_float32_directional_derivatives_full_size():
    sketch = curvy(256, 16, seed=3)
    raster = Rasterizer(sketch, 256)
    base = torch.tensor(sketch.points, dtype=torch.float32)
    frames = torch.stack([base, base + 1.3])
    gen = torch.Generator().manual_seed(1)
    # A smooth weighting so the loss is not dominated by a few edge pixels; summed in float64
    # because a float32 sum of 400k pixels would round the differences away.
    weight = torch.nn.functional.avg_pool2d(torch.rand((2, 3, 256, 256), generator=gen), 9, 1, 4).double()
    weight = weight + torch.linspace(0, 2, 256, dtype=torch.float64)[:, None] * torch.linspace(
        -1, 1, 256, dtype=torch.float64
    )

    def loss(p):
        return (raster(p).double() * weight).sum()

    p = frames.clone().requires_grad_(True)
    loss(p).backward()
    total = 0.0
    for _ in range(4):
        v = torch.randn(frames.shape, generator=gen)
        v /= v.norm()
        # Small steps: the box profile's kinks make the loss curve sharply at larger ones.
        eps = 0.01
        with torch.no_grad():
            numeric = ((loss(frames + eps * v) - loss(frames - eps * v)) / (2 * eps)).item()
        analytic = (p.grad.double() * v.double()).sum().item()
        assert analytic == pytest.approx(numeric, rel=0.03, abs=0.05)
        total += abs(numeric)
    assert total > 4.0


def test_width_gradient_per_frame_widths():
    sketch = two_strokes()
    raster = Rasterizer(sketch, 24)
    points = torch.tensor(sketch.points, dtype=torch.float32).expand(3, -1, -1)
    widths = torch.tensor(np.array([[1.0, 2.0], [2.0, 3.0], [3.0, 0.5]]), dtype=torch.float32, requires_grad=True)
    # Darker everywhere costs less: every stroke should want to be wider.
    raster(points, widths).mean().backward()
    assert widths.grad.shape == (3, 2)
    assert torch.all(widths.grad < 0)


def test_negative_width_draws_nothing_and_has_no_gradient():
    sketch = two_strokes()
    sketch.fill_opacities[:] = 0
    raster = Rasterizer(sketch, 24)
    widths = torch.tensor([-1.0, -2.0], requires_grad=True)
    image = raster(torch.tensor(sketch.points, dtype=torch.float32), widths)
    assert torch.equal(image, torch.ones_like(image))
    image.sum().backward()
    assert torch.equal(widths.grad, torch.zeros(2))
