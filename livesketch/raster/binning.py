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

from livesketch.raster.coverage import piece_columns


@dataclass
class Pairs:
    """(piece, tile) pairs, all (Q,) long tensors: the piece and the tile's column and row."""

    piece: torch.Tensor
    tx: torch.Tensor
    ty: torch.Tensor


def box_tiles(
    a: torch.Tensor, b: torch.Tensor, reach: torch.Tensor, tile: int, grid: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """``(lo, span)`` (P, 2) long: first tile and tile count (x, y) of each piece's box grown by ``reach``."""
    with torch.no_grad():
        lo = torch.floor((torch.minimum(a, b) - reach[:, None]) / tile).clamp(min=0, max=grid)
        hi = torch.floor((torch.maximum(a, b) + reach[:, None]) / tile).clamp(min=-1, max=grid - 1)
        lo, hi = lo.long(), hi.long()
        return lo, (hi - lo + 1).clamp(min=0)


def bin_pieces(a: torch.Tensor, b: torch.Tensor, reach: torch.Tensor, tile: int, grid: int) -> Pairs:
    """Pair each piece ``a -> b`` (P, 2) with the tiles within ``reach`` (P,) px of it.

    ``grid`` is the number of tiles along each side; tiles off the canvas are never paired.
    """
    with torch.no_grad():
        lo, span = box_tiles(a, b, reach, tile, grid)
        nx = span[:, 0]
        count = nx * span[:, 1]
        piece = torch.repeat_interleave(torch.arange(len(a), device=a.device), count)
        start = torch.cumsum(count, 0) - count
        j = torch.arange(len(piece), device=a.device) - start.index_select(0, piece)
        width = nx.index_select(0, piece)
        row = torch.div(j, width, rounding_mode="floor")
        tx = lo[:, 0].index_select(0, piece) + (j - row * width)
        ty = lo[:, 1].index_select(0, piece) + row

        # Exact distance from the tile centre to the piece; a pixel centre of the tile is at most
        # (tile - 1) / sqrt(2) from it, so beyond reach + that the tile cannot be touched.
        ax, ay, ex, ey, inv = (c[:, 0] for c in piece_columns(a, b, piece))
        bound = (reach + (tile - 1) * 0.7072 + 1e-3).index_select(0, piece)
        half = tile / 2
        wx = (tx * tile).to(a.dtype) + (half - ax)
        wy = (ty * tile).to(a.dtype) + (half - ay)
        t = ((wx * ex + wy * ey) * inv).clamp_(0, 1)
        dx = wx - t * ex
        dy = wy - t * ey
        keep = (dx * dx + dy * dy <= bound * bound).nonzero().squeeze(1)
        return Pairs(piece.index_select(0, keep), tx.index_select(0, keep), ty.index_select(0, keep))
