"""Fills drawn as cairo draws them: self-overlapping non-zero fills have no seam, even-odd fills
have their holes, and a fill's anti-aliasing ramp follows only the edges that bound it.

A non-zero fill used to ramp on the distance to every edge of its path, so the inner edges of a
five-pointed star (winding 1 on one side, 2 on the other) showed up to 0.49 grey along lines
cairo paints solid. The references are cairosvg's renders of the same SVG documents.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from livesketch import load_animation, load_svg, static_animation
from livesketch.raster import Rasterizer
from livesketch.raster.reference import cairo_render

#: a five-pointed star as one closed path: its points wind once, its inner pentagon twice
STAR = "M 128 20 L 190 230 L 20 95 L 236 95 L 66 230 Z"
#: two overlapping squares as one closed path, both loops turning the same way (the overlap
#: winds twice); edges a quarter pixel off the pixel grid, so an inner edge's ramp would show
SQUARES = (
    "M 160.25 100.25 L 220.25 100.25 L 220.25 220.25 L 100.25 220.25 L 100.25 100.25 L 160.25 100.25 "
    "L 160.25 160.25 L 40.25 160.25 L 40.25 40.25 L 160.25 40.25 Z"
)
#: a convex curved shape: one region, every edge bounds it
BLOB = "M 128 30 C 200 30 230 90 226 140 C 222 200 170 228 120 226 C 60 224 30 180 34 130 C 38 70 70 30 128 30 Z"
SIZE = 256


def _doc(d: str, rule: str) -> str:
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{SIZE}" height="{SIZE}">'
        f'<path d="{d}" fill="black" stroke="none" fill-rule="{rule}"/></svg>'
    )


def _coverages(d: str, rule: str, size: int = SIZE) -> tuple[np.ndarray, np.ndarray]:
    """(ours, cairo's) coverage of a black fill on white, (size, size) in [0, 1]."""
    svg = _doc(d, rule)
    sketch = load_svg(svg)
    with torch.no_grad():
        image = Rasterizer(sketch, size)(torch.tensor(sketch.points, dtype=torch.float32))
    ours = 1 - image[0].mean(0).double().numpy()
    return ours, 1 - cairo_render(svg, size).mean(2)


@pytest.mark.parametrize("size", [SIZE, SIZE // 2])  # at half size a pixel centre lies on an inner edge
def test_a_self_overlapping_non_zero_star_has_no_seam(size: int) -> None:
    ours, cairo = _coverages(STAR, "nonzero", size)
    solid = cairo >= 0.98
    assert solid[size // 2, size // 2] and solid.sum() > size * size // 7  # the centre, which winds twice
    assert ours[solid].min() >= 0.98  # before: 0.51 on the inner pentagon's edges
    diff = np.abs(ours - cairo)
    # Edge pixels are a 1 / size share of the image. Before, at 256 px: 0.49 and 1.0e-3.
    assert diff.max() < 0.2 and diff.mean() < 0.13 / size


def test_an_even_odd_star_is_hollow_like_cairos() -> None:
    ours, cairo = _coverages(STAR, "evenodd")
    assert cairo[128, 128] == 0 and ours[128, 128] == 0
    solid = cairo >= 0.98
    assert ours[solid].min() >= 0.98
    diff = np.abs(ours - cairo)
    assert diff.max() < 0.2 and diff.mean() < 5e-4


@pytest.mark.parametrize("rule", ["nonzero", "evenodd"])
def test_two_overlapping_squares_in_one_path(rule: str) -> None:
    ours, cairo = _coverages(SQUARES, rule)
    overlap = ours[110:150, 110:150]  # well inside both squares
    assert overlap.min() == overlap.max() == (1.0 if rule == "nonzero" else 0.0)
    assert cairo[110:150, 110:150].mean() == (1.0 if rule == "nonzero" else 0.0)
    solid = cairo >= 0.98
    assert ours[solid].min() >= 0.98  # before, non-zero: 0.75 along the overlap's edges
    diff = np.abs(ours - cairo)
    assert diff.max() < 0.2 and diff.mean() < 1e-4  # the most at a corner, where a distance ramp rounds


def test_a_simple_fill_ramps_on_every_edge_as_before() -> None:
    # In a simple shape every edge bounds the fill, so both rules draw it as the ramp on every
    # edge did (what even-odd draws), to the last bit; and as cairo does.
    nonzero, cairo = _coverages(BLOB, "nonzero")
    evenodd, _ = _coverages(BLOB, "evenodd")
    assert np.array_equal(nonzero, evenodd)
    edge = (cairo > 0.02) & (cairo < 0.98)
    assert edge.sum() > 500 and 0.3 < nonzero[edge].mean() < 0.7  # the boundary is anti-aliased
    diff = np.abs(nonzero - cairo)
    assert diff.max() < 0.1 and diff.mean() < 5e-4


@pytest.mark.parametrize("rule", ["nonzero", "evenodd"])
def test_gradients_of_a_self_overlapping_fill(rule: str) -> None:
    sketch = load_svg(_doc(STAR, rule))
    raster = Rasterizer(sketch, 32)
    points = torch.tensor(sketch.points, dtype=torch.float64, requires_grad=True)
    weight = torch.rand((1, 3, 32, 32), dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    assert torch.autograd.gradcheck(lambda p: (raster(p) * weight).sum(), (points,), eps=1e-6, atol=1e-5)
    raster(points).sum().backward()
    grad = points.grad
    assert torch.isfinite(grad).all()
    tips = torch.arange(0, len(grad) - 1, 3)  # the on-curve points: the star's tips
    assert (grad[tips].norm(dim=1) > 0).all()


def test_the_even_odd_rule_survives_load_export_and_reload() -> None:
    sketch = load_svg(_doc(STAR, "evenodd"))
    assert sketch.fill_rules.tolist() == ["evenodd"]
    text = static_animation(sketch, 2).to_svg()
    assert 'fill-rule="evenodd"' in text
    back = load_animation(text).sketch
    assert back.fill_rules.tolist() == ["evenodd"]
    with torch.no_grad():
        image = Rasterizer(back, 64)(torch.tensor(back.points, dtype=torch.float32))
    assert image[0, :, 32, 32].min() == 1.0  # the centre stays a hole
