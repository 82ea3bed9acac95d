"""The rasterizer's memory: fills counted per tile within a byte budget, frames chunked to fit the
budget, and a heavy fill sketch rendered with gradients under a hard address-space cap."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import torch

import livesketch
from livesketch.errors import SketchError
from livesketch.raster import RasterConfig, Rasterizer, winding
from livesketch.raster.budget import chunks
from livesketch.raster.winding import BYTES_PER_BOX_PIXEL, inside_tiles

ROOT = Path(__file__).resolve().parents[1]


def _dense_winding(poly: np.ndarray, size: int) -> np.ndarray:
    """(size, size) winding numbers at pixel centres by brute-force ray crossing (the reference)."""
    yc, xc = np.mgrid[0:size, 0:size] + 0.5
    wind = np.zeros((size, size), dtype=int)
    for (x0, y0), (x1, y1) in zip(poly, np.roll(poly, -1, axis=0)):
        if y0 == y1:
            continue
        lo, hi = min(y0, y1), max(y0, y1)
        crosses = (yc >= lo) & (yc < hi)
        x = x0 + (yc - y0) * (x1 - x0) / (y1 - y0)
        wind += np.where(crosses & (x < xc), 1 if y1 > y0 else -1, 0)
    return wind


def _polygons(rng: np.random.Generator, count: int, size: int) -> list[np.ndarray]:
    # Star-ish, self-intersecting, partly off the canvas, some wholly off.
    out = []
    for _ in range(count):
        n = int(rng.integers(3, 9))
        centre = rng.uniform(-0.3 * size, 1.3 * size, size=2)
        out.append(centre + rng.normal(0, size / 4, size=(n, 2)))
    return out


@pytest.mark.parametrize("budget", [1, 1 << 30])
def test_inside_tiles_match_a_dense_winding_count(budget):
    size, tile = 24, 4
    grid = size // tile
    polys = _polygons(np.random.default_rng(3), 12, size)
    a = torch.tensor(np.concatenate(polys), dtype=torch.float64)
    b = torch.tensor(np.concatenate([np.roll(p, -1, axis=0) for p in polys]), dtype=torch.float64)
    polygon = torch.tensor(np.repeat(np.arange(len(polys)), [len(p) for p in polys]))
    got = inside_tiles(a, b, polygon, len(polys), grid, tile, budget)
    assert torch.all(got.key[1:] > got.key[:-1])
    for k, poly in enumerate(polys):
        want = np.clip(_dense_winding(poly, size), -2, 2)  # what the fill's boundary test tells apart
        assert bool(got.deep[k]) == bool((np.abs(want) == 2).any())  # whose edges the kernel tests
        tiles = want.reshape(grid, tile, grid, tile).transpose(0, 2, 1, 3).reshape(grid * grid, tile * tile)
        keys = torch.arange(grid * grid) + k * grid * grid
        assert np.array_equal(got.lookup(keys).numpy(), tiles)
        kept = set((got.key[(got.key // (grid * grid)) == k] % (grid * grid)).tolist())
        assert kept == set(np.nonzero(tiles.any(1))[0].tolist())
    assert got.winding.abs().max() == 2 and not got.deep.all()  # some wind twice, some do not


def test_fill_working_memory_is_batched_within_the_budget(monkeypatch):
    size, tile, budget = 64, 4, 200_000
    grid = size // tile
    rng = np.random.default_rng(0)
    # 300 squares of 10-30 px: all at once the boxes would take several MB.
    corner = rng.uniform(0, size - 30, size=(300, 2))
    side = rng.uniform(10, 30, size=(300, 1))
    unit = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    polys = [c + s * unit for c, s in zip(corner, side)]
    a = torch.tensor(np.concatenate(polys))
    b = torch.tensor(np.concatenate([np.roll(p, -1, axis=0) for p in polys]))
    polygon = torch.arange(300).repeat_interleave(4)
    batches = []
    real = winding._batch

    def spy(a, b, polygon, edges, first, last, tlo, span, area, tile, grid):
        batches.append(int(area[first:last].sum()) * BYTES_PER_BOX_PIXEL)
        return real(a, b, polygon, edges, first, last, tlo, span, area, tile, grid)

    monkeypatch.setattr(winding, "_batch", spy)
    got = inside_tiles(a, b, polygon, 300, grid, tile, budget)
    assert len(batches) > 10 and max(batches) <= budget
    assert sum(batches) > 5 * budget
    # Every square's inside tiles are kept: a 10 px square holds at least one whole tile.
    assert len(torch.unique(got.key // (grid * grid))) == 300


def test_chunks_fit_the_budget_or_refuse_in_one_line():
    assert chunks([3.0, 3.0, 3.0, 3.0], budget=7, most=24, grad=False) == [(0, 2), (2, 4)]
    assert chunks([3.0] * 5, budget=100, most=2, grad=False) == [(0, 2), (2, 4), (4, 5)]
    assert chunks([3.0, 3.0], budget=7, most=24, grad=True) == [(0, 2)]
    with pytest.raises(SketchError, match="memory budget"):
        chunks([3.0, 3.0, 3.0], budget=7, most=24, grad=True)
    with pytest.raises(SketchError, match="memory budget"):
        chunks([8.0], budget=7, most=24, grad=False)


def _squares(n: int, seed: int = 0) -> str:
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 240, size=(n, 2))
    side = rng.uniform(4, 16, size=n)
    body = "".join(
        f'<rect x="{x:.1f}" y="{y:.1f}" width="{s:.1f}" height="{s:.1f}" fill="#{i % 255:02x}4080"/>'
        for i, ((x, y), s) in enumerate(zip(xy, side))
    )
    return f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 256 256">{body}</svg>'


def test_a_small_budget_chunks_frames_and_gives_the_same_image():
    sketch = livesketch.load_svg(_squares(40))
    points = torch.tensor(sketch.points, dtype=torch.float32)[None].repeat(6, 1, 1)
    points = points + torch.linspace(0, 5, 6)[:, None, None]
    raster = Rasterizer(sketch, 64)
    whole = raster(points)
    tight = Rasterizer(sketch, 64, RasterConfig(memory=1 << 20))  # below the coarse bound: the fine estimate
    layout = tight._layout_on(points.device, torch.float32)
    per = tight._frame_bytes(tight._pieces(points, layout), layout.widths.expand(6, -1), layout, 3)
    small = RasterConfig(memory=max(1 << 20, int(per.max() * 2.5)))
    assert len(chunks(per.tolist(), small.memory, small.chunk, grad=False)) >= 2
    torch.testing.assert_close(Rasterizer(sketch, 64, small)(points), whole)
    with pytest.raises(SketchError, match="memory budget"):
        Rasterizer(sketch, 64, small)(points.requires_grad_(True))


def test_1200_filled_squares_render_24_frames_with_gradients_under_a_1_5_gb_cap():
    # The address space is capped at what the process holds after a warm-up plus 1.5 GB: the
    # render, its backward pass and the budget's bookkeeping must all fit, or allocation fails.
    script = textwrap.dedent(
        f"""
        import resource, sys
        import torch, livesketch
        from livesketch.raster import RasterConfig, Rasterizer
        sys.path.insert(0, {str(ROOT / "tests")!r})
        from test_raster_memory import _squares
        sketch = livesketch.load_svg(_squares(1200))
        raster = Rasterizer(sketch, 256, RasterConfig(memory=1_500_000_000))
        base = torch.tensor(sketch.points, dtype=torch.float32)
        raster(base[None]).sum()  # warm-up: lazy initialisation happens outside the cap
        vm = int(open("/proc/self/statm").read().split()[0]) * resource.getpagesize()
        resource.setrlimit(resource.RLIMIT_AS, (vm + 1_500_000_000, resource.RLIM_INFINITY))
        points = (base[None] + torch.randn(24, *base.shape, generator=torch.Generator().manual_seed(0)) \
* 0.5).requires_grad_(True)
        image = raster(points)
        image.mean().backward()
        assert image.shape == (24, 3, 256, 256) and points.grad.abs().sum() > 0
        print("ok", sketch.num_strokes)
        """
    )
    run = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.split() == ["ok", "1200"]
