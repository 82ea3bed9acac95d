"""Degenerate input: off-canvas, zero-length, collapsed and empty sketches never give NaN."""

from __future__ import annotations

import math

import numpy as np
import torch

from livesketch.raster import Rasterizer
from livesketch.sketch import Sketch


def render_with_grad(sketch: Sketch, size: int = 32, points=None):
    p = torch.tensor(sketch.points if points is None else points, dtype=torch.float32, requires_grad=True)
    w = torch.tensor(sketch.widths, dtype=torch.float32, requires_grad=True)
    out = Rasterizer(sketch, size)(p, w)
    (out * torch.linspace(0, 1, size)).sum().backward()
    return out.detach(), p.grad, w.grad


def assert_finite(*tensors):
    for t in tensors:
        assert torch.isfinite(t).all()


def test_off_canvas_stroke_is_white_with_zero_gradient():
    pts = np.array([[-50.0, -40.0], [-30.0, -80.0], [-10.0, -60.0], [-20.0, -30.0]])
    for shift in ([0, 0], [200, 200], [100, -90], [1e6, 1e6]):
        sketch = Sketch.from_strokes([pts + shift], width=3.0, canvas=32)
        out, g, gw = render_with_grad(sketch)
        assert torch.equal(out, torch.ones_like(out))
        assert_finite(g, gw)
        assert torch.equal(g, torch.zeros_like(g))


def test_zero_length_stroke_is_a_round_dot_of_the_stroke_width():
    sketch = Sketch.from_strokes([np.full((4, 2), 16.0)], width=8.0, canvas=32)
    out, g, gw = render_with_grad(sketch)
    assert_finite(out, g, gw)
    ink = 1 - out[0, 0]
    assert math.isclose(float(ink.sum()), math.pi * 16, rel_tol=0.03)
    assert ink[16, 16] == 1 and ink[16, 10] == 0 and ink[10, 16] == 0
    # A symmetric dot about (16, 16): mirroring the rows changes nothing.
    assert torch.allclose(ink, ink.flip(0), atol=1e-6) and torch.allclose(ink, ink.T, atol=1e-6)


def test_collapsed_control_points_give_a_line_not_nan():
    # Control points folded onto the chord and onto the ends: a straight line, finite gradients.
    for pts in (
        np.array([[4.0, 10.0], [4.0, 10.0], [28.0, 10.0], [28.0, 10.0]]),
        np.array([[4.0, 10.0], [28.0, 10.0], [4.0, 10.0], [28.0, 10.0]]),
        np.array([[4.5, 10.5], [4.5, 10.5], [4.5, 10.5], [28.5, 10.5]]),
    ):
        sketch = Sketch.from_strokes([pts], width=2.0, canvas=32)
        out, g, gw = render_with_grad(sketch)
        assert_finite(out, g, gw)
        dark = (out[0, 0] < 0.5).nonzero()
        assert dark[:, 0].min() >= 8 and dark[:, 0].max() <= 11
        assert dark[:, 1].min() <= 4 and dark[:, 1].max() >= 27


def test_points_on_pixel_centres_and_a_closed_degenerate_fill():
    ring = np.full((6, 2), 16.5)
    sketch = Sketch.from_strokes([ring], closed=[True], width=1.0, canvas=32)
    sketch.fill_opacities[0] = 1.0
    out, g, gw = render_with_grad(sketch)
    assert_finite(out, g, gw)
    assert out.min() < 1


def test_zero_width_and_empty_sketch_are_white():
    sketch = Sketch.from_strokes([np.array([[2.0, 2.0], [20.0, 5.0], [5.0, 20.0], [30.0, 30.0]])], width=0.0, canvas=32)
    out, g, gw = render_with_grad(sketch)
    assert torch.equal(out, torch.ones_like(out))
    assert_finite(g, gw)
    empty = Sketch.from_strokes([], canvas=32)
    image = Rasterizer(empty, 16)(torch.zeros((3, 0, 2)))
    assert image.shape == (3, 3, 16, 16) and torch.equal(image, torch.ones_like(image))
