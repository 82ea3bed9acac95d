"""Which pixel centres lie inside a filled path, by the non-zero winding rule.

Every edge adds its direction (+1 down, -1 up) to the pixels of each row it crosses that lie to
the right of the crossing; a running sum along the row is then each pixel's winding number. This
is a scanline count, O(edges x rows crossed + pixels), not edges x pixels. Inside-ness is a step,
so it carries no gradient; the differentiable part of a fill is its anti-aliased boundary.
"""

from __future__ import annotations

import torch


def inside_mask(a: torch.Tensor, b: torch.Tensor, layer: torch.Tensor, layers: int, size: int) -> torch.Tensor:
    """(layers, size, size) bool, pixel centres with a non-zero winding number.

    ``a -> b`` (E, 2) are the directed edges of closed polygons, ``layer`` (E,) which of the
    ``layers`` polygons each edge belongs to.
    """
    with torch.no_grad():
        y0, y1 = a[:, 1], b[:, 1]
        lo, hi = torch.minimum(y0, y1), torch.maximum(y0, y1)
        # Rows whose centre y (row + 0.5) lies in [lo, hi): half-open so a vertex counts once.
        r0 = torch.ceil(lo - 0.5).clamp(min=0, max=size).long()
        r1 = torch.ceil(hi - 0.5).clamp(min=0, max=size).long()
        count = (r1 - r0).clamp(min=0)
        edge = torch.repeat_interleave(torch.arange(len(a), device=a.device), count)
        start = torch.cumsum(count, 0) - count
        row = r0[edge] + torch.arange(len(edge), device=a.device) - start[edge]
        ea, eb = a[edge], b[edge]
        yc = row.to(a.dtype) + 0.5
        x = ea[:, 0] + (yc - ea[:, 1]) * (eb[:, 0] - ea[:, 0]) / (eb[:, 1] - ea[:, 1])
        col = (torch.floor(x - 0.5) + 1).clamp(min=0, max=size).long()
        direction = torch.where(eb[:, 1] > ea[:, 1], 1, -1).to(torch.int32)
        delta = torch.zeros(layers * size * (size + 1), dtype=torch.int32, device=a.device)
        flat = (layer[edge] * size + row) * (size + 1) + col
        delta.index_add_(0, flat, direction)
        winding = torch.cumsum(delta.view(layers, size, size + 1)[:, :, :size], dim=-1)
        return winding != 0
