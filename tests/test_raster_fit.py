"""Fitting control points to a cairo-rendered target drives the loss down."""

from __future__ import annotations

import numpy as np
import torch

from livesketch.raster import RasterConfig, Rasterizer
from livesketch.raster.reference import cairo_render, sketch_svg
from livesketch.sketch import Sketch


def test_fit_control_points_to_a_cairo_target():
    torch.manual_seed(0)
    target_pts = np.array(
        [[10.0, 50.0], [20.0, 10.0], [44.0, 10.0], [54.0, 50.0], [8.0, 30.0], [24.0, 36.0], [40.0, 24.0], [56.0, 30.0]]
    )
    sketch = Sketch.from_strokes([target_pts[:4], target_pts[4:]], width=3.0, canvas=64)
    target = torch.tensor(cairo_render(sketch_svg(sketch), 64), dtype=torch.float32).permute(2, 0, 1)[None]
    start = target_pts + np.random.default_rng(0).normal(0, 2.5, target_pts.shape)
    raster = Rasterizer(sketch, 64, RasterConfig(softness=1.0))
    points = torch.tensor(start, dtype=torch.float32, requires_grad=True)
    opt = torch.optim.Adam([points], lr=0.3)

    def loss_of(p):
        # A blurred comparison gives gradients reach beyond the stroke edges.
        diff = raster(p) - target
        return (diff**2).mean() + (torch.nn.functional.avg_pool2d(diff, 5, 1, 2) ** 2).mean() * 4

    first = loss_of(points).item()
    for _ in range(60):
        opt.zero_grad()
        loss = loss_of(points)
        loss.backward()
        opt.step()
    last = loss_of(points).item()
    assert last < 0.3 * first, (first, last)
    assert np.abs(points.detach().numpy() - target_pts).mean() < np.abs(start - target_pts).mean()
