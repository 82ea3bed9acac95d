"""Which pixel centres lie inside a filled path, by the non-zero or even-odd rule, tile by tile.

Every edge adds its direction (+1 down, -1 up) to the pixels of each row it crosses that lie to
the right of the crossing; a running sum along the row is then each pixel's winding number. This
is a scanline count, O(edges x rows crossed + pixels), not edges x pixels. Inside-ness is a step,
so it carries no gradient; the differentiable part of a fill is its anti-aliased boundary. The
winding numbers are kept clamped to -2 .. 2, which is all the boundary test needs: an edge bounds
a non-zero fill at a pixel of winding ``w`` only when one side of it has winding 0, so only
``w = 0`` and ``w = +-1`` are told apart from "deep inside". A polygon none of whose pixel centres
winds twice (every simple one) has no edge between two inside regions that a pixel centre could
see, so the polygons that do are marked: only their edges need that test.

Memory follows the fills' area, never their number times the canvas: each polygon is counted
only over the tiles of its bounding box (left of the box its winding number is 0), the boxes of
one batch are laid end to end in one flat buffer, and polygons are taken in batches whose buffers
fit a byte budget. Along any scanline the crossings of a closed polygon sum to zero, so one flat
running sum over the whole buffer gives every row's prefix sums without resetting at row starts.
Only the tiles holding an inside pixel are kept, with one byte per pixel. A polygon filled by the
even-odd rule is inside where its winding number is odd (the same count, its lowest bit, kept as
0 or 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

#: bytes of working memory per pixel of a bounding box: int32 deltas, int32 running sum, int8
#: clamped winding, the int64 gather index and the gathered int8.
BYTES_PER_BOX_PIXEL = 4 + 4 + 1 + 8 + 1


@dataclass
class InsideTiles:
    """The tiles of each polygon that hold inside pixels.

    Attributes:
        key: (K,) sorted ``polygon * tiles + tile`` (tile = row * grid + column).
        winding: (K, tile * tile) int8 winding numbers of the pixel centres, row-major within the
            tile: clamped to -2 .. 2 for non-zero polygons, 0 or 1 for even-odd ones; a pixel
            centre is inside where it is not 0.
        deep: (polygons,) bool, the polygons with a pixel centre of winding +-2 or more.
    """

    key: torch.Tensor
    winding: torch.Tensor
    deep: torch.Tensor

    def lookup(self, key: torch.Tensor) -> torch.Tensor:
        """(Q, tile * tile) int8 winding numbers of the tiles ``key`` (Q,); all 0 for tiles not kept."""
        if len(self.key) == 0:
            return torch.zeros((len(key), self.winding.shape[1]), dtype=torch.int8, device=key.device)
        at = torch.searchsorted(self.key, key).clamp(max=len(self.key) - 1)
        return self.winding[at] * (self.key[at] == key)[:, None]


def _boxes(
    a: torch.Tensor, b: torch.Tensor, polygon: torch.Tensor, polygons: int, tile: int, grid: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Tile bounding boxes (polygons, 2) ``lo`` and ``hi`` (inclusive, x then y); empty where hi < lo."""
    lo = torch.full((polygons, 2), float("inf"), dtype=a.dtype, device=a.device)
    hi = torch.full((polygons, 2), -float("inf"), dtype=a.dtype, device=a.device)
    index = polygon[:, None].expand(-1, 2)
    for end in (a, b):
        lo.scatter_reduce_(0, index, end, reduce="amin")
        hi.scatter_reduce_(0, index, end, reduce="amax")
    size = grid * tile
    # Pixel centres c + 0.5 inside the polygon lie in [lo, hi]; off-canvas or non-finite -> empty.
    usable = torch.isfinite(lo).all(1) & torch.isfinite(hi).all(1) & (hi >= 0.5).all(1) & (lo <= size - 0.5).all(1)
    tlo = torch.floor(lo.clamp(0, size - 1) / tile).long()
    thi = torch.floor(hi.clamp(0, size - 1) / tile).long()
    thi = torch.where(usable[:, None], thi, tlo - 1)
    return tlo, thi


def inside_tiles(
    a: torch.Tensor,
    b: torch.Tensor,
    polygon: torch.Tensor,
    polygons: int,
    grid: int,
    tile: int,
    budget: int,
    evenodd: torch.Tensor | None = None,
) -> InsideTiles:
    """The inside pixels of closed polygons, per tile of a ``grid`` x ``grid`` raster of tiles.

    ``a -> b`` (E, 2) are the directed edges of closed polygons, ``polygon`` (E,) which of the
    ``polygons`` polygons each edge belongs to; ``budget`` bounds the working memory in bytes
    (a single polygon's box, at most the whole raster, is always taken). ``evenodd`` (polygons,)
    bool marks the polygons filled by the even-odd rule (None: all non-zero).
    """
    with torch.no_grad():
        device = a.device
        tlo, thi = _boxes(a, b, polygon, polygons, tile, grid)
        span = (thi - tlo + 1).clamp(min=0)
        rows, cols = span[:, 1] * tile, span[:, 0] * tile
        area = rows * (cols + 1)  # one spare column catches crossings right of the box
        order = torch.argsort(polygon, stable=True)
        edge_start = torch.searchsorted(polygon[order], torch.arange(polygons + 1, device=device)).tolist()
        area_host = area.tolist()
        keys, windings = [], []
        first = 0
        while first < polygons:
            last, total = first, 0
            while last < polygons and (last == first or total + area_host[last] * BYTES_PER_BOX_PIXEL <= budget):
                total += area_host[last] * BYTES_PER_BOX_PIXEL
                last += 1
            if total:
                args = (a, b, polygon, order[edge_start[first] : edge_start[last]], first, last, tlo, span, area, tile)
                key, wind = _batch(*args, grid) if evenodd is None else _batch(*args, grid, evenodd=evenodd)
                keys.append(key)
                windings.append(wind)
            first = last
        key = torch.cat(keys) if keys else torch.zeros(0, dtype=torch.long, device=device)
        wind = torch.cat(windings) if keys else torch.zeros((0, tile * tile), dtype=torch.int8, device=device)
        deep = torch.zeros(polygons, dtype=torch.bool, device=device)
        deep[torch.div(key, grid * grid, rounding_mode="floor")[(wind.abs() > 1).any(1)]] = True
        return InsideTiles(key, wind, deep)


def _parity(winding: torch.Tensor, odd: torch.Tensor, offset: torch.Tensor, box_area: torch.Tensor) -> None:
    """Reduce the winding numbers in the boxes of even-odd polygons (``odd``) to their lowest bit, in place.

    Each box is the run ``offset .. offset + box_area`` of the flat buffer: a +1 step where an
    even-odd box starts and -1 where it ends, summed, marks its pixels; ANDing with 1 there and
    with -1 (every bit) elsewhere takes the parity without a per-pixel polygon index. Working
    memory is 5 bytes a pixel while the 4-byte deltas are already freed, within BYTES_PER_BOX_PIXEL.
    """
    step = torch.zeros(len(winding) + 1, dtype=torch.int8, device=winding.device)
    marks = odd.to(torch.int8)
    step.index_add_(0, offset, marks)
    step.index_add_(0, offset + box_area, -marks)
    mask = torch.cumsum(step[:-1], 0, dtype=torch.int32)
    del step
    winding.bitwise_and_(mask.mul_(2).sub_(1))


def _batch(a, b, polygon, edges, first, last, tlo, span, area, tile, grid, evenodd=None):
    """Keys and winding numbers of the inside tiles of polygons ``first .. last - 1`` (edges ``edges``);
    ``evenodd`` as :func:`inside_tiles`."""
    device = a.device
    ids = torch.arange(first, last, device=device)
    box_area = area[first:last]
    offset = torch.cumsum(box_area, 0) - box_area
    x0, y0 = (tlo[first:last] * tile).unbind(1)
    rows, cols = span[first:last, 1] * tile, span[first:last, 0] * tile

    ea, eb, ep = a[edges], b[edges], polygon[edges] - first
    lo, hi = torch.minimum(ea[:, 1], eb[:, 1]), torch.maximum(ea[:, 1], eb[:, 1])
    # Rows whose centre y (row + 0.5) lies in [lo, hi): half-open so a vertex counts once.
    top, bottom = y0[ep], y0[ep] + rows[ep]
    r0 = torch.ceil(lo - 0.5).clamp(min=0).long().clamp(min=top, max=bottom)
    r1 = torch.ceil(hi - 0.5).clamp(min=0).long().clamp(min=top, max=bottom)
    count = r1 - r0
    edge = torch.repeat_interleave(torch.arange(len(ea), device=device), count)
    start = torch.cumsum(count, 0) - count
    row = r0[edge] + torch.arange(len(edge), device=device) - start[edge]
    pa, pb, p = ea[edge], eb[edge], ep[edge]
    yc = row.to(a.dtype) + 0.5
    x = pa[:, 0] + (yc - pa[:, 1]) * (pb[:, 0] - pa[:, 0]) / (pb[:, 1] - pa[:, 1])
    col = (torch.floor(x - 0.5) + 1 - x0[p]).clamp(min=0)
    col = torch.minimum(col, cols[p].to(col.dtype)).long()
    direction = torch.where(pb[:, 1] > pa[:, 1], 1, -1).to(torch.int32)
    delta = torch.zeros(int(box_area.sum()), dtype=torch.int32, device=device)
    delta.index_add_(0, offset[p] + (row - y0[p]) * (cols[p] + 1) + col, direction)
    winding = torch.cumsum(delta, 0, dtype=torch.int32)
    del delta
    if evenodd is not None:
        _parity(winding, evenodd[first:last], offset, box_area)
    clamped = winding.clamp_(-2, 2).to(torch.int8)
    del winding

    # Gather each box tile's pixels: tile (ty, tx) of box k, pixel (oy, ox).
    per = span[first:last, 0] * span[first:last, 1]
    k = torch.repeat_interleave(torch.arange(last - first, device=device), per)
    j = torch.arange(len(k), device=device) - (torch.cumsum(per, 0) - per)[k]
    width = span[first:last, 0][k]
    ty, tx = torch.div(j, width, rounding_mode="floor"), j % width
    o = torch.arange(tile, device=device)
    oy, ox = o.repeat_interleave(tile), o.repeat(tile)
    flat = (offset[k] + ty * tile * (cols[k] + 1) + tx * tile)[:, None] + oy * (cols[k] + 1)[:, None] + ox
    wind = clamped[flat]
    keep = wind.any(dim=1)
    tile_id = (tlo[first:last, 1][k] + ty) * grid + (tlo[first:last, 0][k] + tx)
    return (ids[k] * (grid * grid) + tile_id)[keep], wind[keep]
