"""CPU and CUDA agree (runs only where a GPU is present)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_raster_cases import curvy, two_strokes

from livesketch.raster import Rasterizer

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")


@pytest.mark.parametrize("make", [two_strokes, lambda: curvy(256, 16, seed=4)], ids=["filled", "curvy"])
def test_cpu_and_cuda_agree_on_images_and_gradients(make):
    sketch = make()
    size = 64 if sketch.canvas < 100 else 256
    raster = Rasterizer(sketch, size)
    frames = sketch.points[None] + np.random.default_rng(0).normal(0, 1.0, (4,) + sketch.points.shape)
    weight = torch.rand((4, 3, size, size), generator=torch.Generator().manual_seed(0))
    results = []
    for device in ("cpu", "cuda"):
        p = torch.tensor(frames, dtype=torch.float32, device=device, requires_grad=True)
        w = torch.tensor(sketch.widths, dtype=torch.float32, device=device, requires_grad=True)
        out = raster(p, w)
        (out * weight.to(device)).sum().backward()
        results.append((out.detach().cpu(), p.grad.cpu(), w.grad.cpu()))
    (a, ga, wa), (b, gb, wb) = results
    assert torch.allclose(a, b, atol=1e-5)
    assert torch.allclose(ga, gb, atol=1e-4, rtol=1e-4)
    assert torch.allclose(wa, wb, atol=1e-4, rtol=1e-4)
