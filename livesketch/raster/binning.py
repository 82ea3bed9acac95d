"""Tile binning: which (piece, tile) pairs can touch each other, so cost follows the ink.

The canvas is cut into ``tile`` x ``tile`` pixel tiles. A piece is paired with every tile that its
bounding box, grown by how far its influence reaches, overlaps, and then kept only if the tile's
centre is within reach plus the centre-to-corner-pixel distance of the piece (this drops the
tiles a diagonal piece's box covers but the piece does not). Pixels of dropped tiles are provably
out of reach, so skipping them changes nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass
class Pairs:
    """(piece, tile) pairs, all (Q,) long tensors: the piece and the tile's column and row."""

    piece: torch.Tensor
    tx: torch.Tensor
    ty: torch.Tensor


def bin_pieces(a: torch.Tensor, b: torch.Tensor, reach: torch.Tensor, tile: int, grid: int) -> Pairs:
    """Pair each piece ``a -> b`` (P, 2) with the tiles within ``reach`` (P,) px of its box.

    ``grid`` is the number of tiles along each side; tiles off the canvas are never paired.
    """
    with torch.no_grad():
        lo = torch.floor((torch.minimum(a, b) - reach[:, None]) / tile).clamp(min=0, max=grid)
        hi = torch.floor((torch.maximum(a, b) + reach[:, None]) / tile).clamp(min=-1, max=grid - 1)
        lo, hi = lo.long(), hi.long()
        span = (hi - lo + 1).clamp(min=0)
        nx, ny = span[:, 0], span[:, 1]
        count = nx * ny
        piece = torch.repeat_interleave(torch.arange(len(a), device=a.device), count)
        start = torch.cumsum(count, 0) - count
        j = torch.arange(len(piece), device=a.device) - start[piece]
        width = nx[piece]
        tx = lo[piece, 0] + j % width
        ty = lo[piece, 1] + torch.div(j, width, rounding_mode="floor")
        # Exact distance from the tile centre to the piece; a pixel centre of the tile is at most
        # (tile - 1) / sqrt(2) from it, so beyond reach + that the tile cannot be touched.
        half = tile / 2
        pa, pb = a[piece], b[piece]
        e = pb - pa
        w = torch.stack([tx * tile + half, ty * tile + half], dim=1).to(a.dtype) - pa
        len2 = (e * e).sum(1)
        t = ((w * e).sum(1) / len2.clamp(min=1e-30)).clamp(0, 1)
        dist = (w - t[:, None] * e).norm(dim=1)
        keep = dist <= reach[piece] + (tile - 1) * 0.7072 + 1e-3
        return Pairs(piece[keep], tx[keep], ty[keep])
