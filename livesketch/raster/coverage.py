"""Pixel coverage of strokes and fills from the distance to a polyline, with derivatives.

The profile is a box filter: a pixel is a 1 px wide box, a stroke of radius ``r`` a strip, so the
coverage of a pixel whose centre is ``d`` from the centre line is ``ramp(r - d) - ramp(-r - d)``
with ``ramp(x) = clamp((x + h) / 2h, 0, 1)`` and ``h = 0.5`` (wider with softness). This is exact
for straight strokes of any width, under 1 px too, and is what cairo's coverage approximates.
"""

from __future__ import annotations

import torch


def tile_offsets(tile: int, dtype: torch.dtype, device: torch.device) -> tuple[torch.Tensor, torch.Tensor]:
    """(tile * tile,) x and y of the pixel centres within a tile, row-major."""
    off = torch.arange(tile, dtype=dtype, device=device) + 0.5
    return off.repeat(tile), off.repeat_interleave(tile)


def piece_columns(a: torch.Tensor, b: torch.Tensor, index: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """``(ax, ay, ex, ey, inv)`` (Q, 1) of pieces ``a -> b`` picked by ``index``.

    ``e = b - a`` and ``inv = 1 / |e|^2`` (0 for a zero-length piece). Each is a contiguous
    column gathered by a 1-D ``index_select``, the fast path for per-pair broadcasting.
    """
    e = b - a
    len2 = (e * e).sum(1)
    inv = torch.where(len2 > 0, 1 / torch.where(len2 > 0, len2, torch.ones_like(len2)), torch.zeros_like(len2))
    return tuple(c.contiguous().index_select(0, index)[:, None] for c in (a[:, 0], a[:, 1], e[:, 0], e[:, 1], inv))


def nearest_on_piece(
    columns: tuple[torch.Tensor, ...], ox: torch.Tensor, oy: torch.Tensor, cx: torch.Tensor, cy: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Squared distance from pixels to pieces and what its derivative needs.

    ``columns`` come from :func:`piece_columns`; the pixel centres are ``(cx + ox, cy + oy)``,
    broadcast from a per-row origin ``cx``, ``cy`` (Q, 1) and offsets ``ox``, ``oy`` ((T,) or
    (Q, 1)). Returns ``(d2, dx, dy, t)``: squared distance, the offset pixel - nearest point, and
    the clamped projection parameter. A zero-length piece is a point (t = 0), which is what makes
    a collapsed stroke a round dot.
    """
    ax, ay, ex, ey, inv = columns
    # Subtract the piece start from the row origin first: one broadcast op per coordinate.
    wx = (cx - ax) + ox
    wy = (cy - ay) + oy
    t = torch.addcmul(wx * (ex * inv), wy, ey * inv).clamp_(0, 1)
    dx = torch.addcmul(wx, t, ex, value=-1)
    dy = torch.addcmul(wy, t, ey, value=-1)
    return torch.addcmul(dx * dx, dy, dy), dx, dy, t


def ramp(x: torch.Tensor, h: float) -> torch.Tensor:
    """Box-filtered step: the covered fraction of a pixel whose centre is ``x`` inside an edge."""
    return ((x + h) / (2 * h)).clamp(0, 1)


def ramp_slope(x: torch.Tensor, h: float) -> torch.Tensor:
    """Derivative of :func:`ramp` (zero on the flat parts)."""
    return (x.abs() < h).to(x.dtype) / (2 * h)


def stroke_coverage(d: torch.Tensor, r: torch.Tensor, h: float) -> torch.Tensor:
    """Coverage of a pixel ``d`` from the centre line of a stroke of half width ``r``."""
    return ramp(r - d, h) - ramp(-r - d, h)


def stroke_coverage_grads(d: torch.Tensor, r: torch.Tensor, h: float) -> tuple[torch.Tensor, torch.Tensor]:
    """(d coverage / d d, d coverage / d r) of :func:`stroke_coverage`."""
    outer = ramp_slope(r - d, h)
    inner = ramp_slope(-r - d, h)
    return inner - outer, outer + inner
