"""Tile binning: which (piece, tile) pairs can touch each other, so cost follows the ink.

The canvas is cut into ``tile`` x ``tile`` pixel tiles. A piece is paired with every tile that its
bounding box, grown by how far its influence reaches, overlaps. Pixels of other tiles are provably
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
        return Pairs(piece, tx, ty)
