"""The per-pixel work as one autograd Function: binned distances, coverage, compositing.

The minimum distance within a layer takes the union of its pieces (round joins and caps for
free). Forward keeps only per-slot results (a slot is one layer on one tile of one frame): the
minimum distance and which (piece, tile) pair gave it, never the per-pair tensors, which keeps
memory lean. Backward works on slots, and only on the pixels where the coverage has a slope: for
each it recomputes the offset to its nearest piece. Where pieces tie for the minimum (a pixel
nearest to a vertex two pieces share) the lowest-numbered one gets the whole gradient, which
reaches the shared vertex either way, so it is counted once, not once per piece.

A fill's ramp is ``ramp(+-d, h)`` with ``d`` the distance to the nearest edge that bounds the
fill there, signed by whether the pixel centre is inside. An edge bounds a non-zero fill only
where the winding number is 0 on one side of it: crossing a directed edge changes the winding
by 1, the side with ``cross(e, p - q) < 0`` (``q`` the nearest point, ``e`` the edge) being the
higher one, so at a pixel of winding ``w`` the edge bounds the fill when ``w = 0``, or ``w = 1``
on the higher side, or ``w = -1`` on the lower one; edges between two inside regions (a star's
inner pentagon, two overlapping loops) are left out, as cairo leaves no seam there. Only a
polygon with a pixel centre of winding +-2 has such edges in sight, so only its edges are
tested; every edge bounds an even-odd fill (its winding is kept as a parity, never 2). The
pixel's own winding is the one beside its nearest edge (the segment to it crosses no other
edge), so the test is exact for the edge that decides the ramp except where two edges are both
within the ramp of a pixel and a region between them is thinner than that (a sliver or a
crossing point), and where edges coincide (a path traced twice, a cut to a hole).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from livesketch.raster.binning import bin_pieces
from livesketch.raster.composite import over, over_backward, stack_slots, transmittance_above
from livesketch.raster.coverage import (
    nearest_on_piece,
    piece_columns,
    ramp,
    ramp_slope,
    stroke_coverage,
    stroke_coverage_grads,
    tile_offsets,
)
from livesketch.raster.winding import inside_tiles

# Squared distance standing for "no piece of this layer nearby" (a fill's interior tiles).
_FAR2 = 1e8


def _side_code(winding: torch.Tensor, dtype: torch.dtype) -> torch.Tensor:
    """Per slot pixel of a non-zero fill, ``u`` such that an edge bounds the fill there iff
    ``u * cross >= 0``: 0 (every edge) at winding 0, -1 at winding 1 (the lower side is outside),
    +1 at winding -1, NaN deeper inside (no edge). ``winding`` (S, T) int8 as
    :class:`~livesketch.raster.winding.InsideTiles` keeps it.
    """
    return torch.where(winding.abs() > 1, torch.nan, -winding.to(dtype))


@dataclass
class Scene:
    """One chunk of frames, flattened: the non-differentiable description of its pieces.

    Attributes:
        frames: number of frames F.
        grid: tiles along each side; the raster is ``grid * tile`` px square.
        tile: tile side in px.
        ramp: half width of the anti-aliasing ramp in px.
        frame: (P,) frame of each piece.
        layer: (P,) layer of each piece (fill ``2s``, stroke ``2s + 1``).
        fill_of_stroke: (S,) index among filled strokes, -1 where not filled.
        fills: number of filled strokes (known on the host, so no device sync is needed).
        colours: (L, C) layer colours: RGB for output on a background, RGBA (alpha 1) for
            premultiplied output.
        opacities: (L,) layer opacities.
        fill: the value of every channel where nothing is drawn: 1 (white) or 0 (transparent).
        fill_budget: bytes of working memory the winding count of the fills may use at once.
        fill_evenodd: (fills,) bool, the fills painted by the even-odd rule; None when all are non-zero.
    """

    frames: int
    grid: int
    tile: int
    ramp: float
    frame: torch.Tensor
    layer: torch.Tensor
    fill_of_stroke: torch.Tensor
    fills: int
    colours: torch.Tensor
    opacities: torch.Tensor
    fill: float
    fill_budget: int
    fill_evenodd: torch.Tensor | None = None

    @property
    def background(self) -> torch.Tensor:
        """(C,) the background colour."""
        return torch.full((self.colours.shape[1],), self.fill, dtype=self.colours.dtype, device=self.colours.device)

    @property
    def layers(self) -> int:
        """L = 2S."""
        return len(self.opacities)

    @property
    def size(self) -> int:
        """Side of the (tile-padded) raster in px."""
        return self.grid * self.tile


def _tile_coords(group: torch.Tensor, grid: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Frame, tile row and tile column of flat (frame, tile) indices."""
    tiles = grid * grid
    frame = torch.div(group, tiles, rounding_mode="floor")
    rest = group - frame * tiles
    return frame, torch.div(rest, grid, rounding_mode="floor"), rest % grid


class RasterFunction(torch.autograd.Function):
    """``(a, b, radii) -> (F, C, size, size)`` image of a :class:`Scene`."""

    @staticmethod
    def forward(ctx, a: torch.Tensor, b: torch.Tensor, radii: torch.Tensor, scene: Scene) -> torch.Tensor:
        h, tile, grid, layers = scene.ramp, scene.tile, scene.grid, scene.layers
        tiles = grid * grid
        stroke_of = torch.div(scene.layer, 2, rounding_mode="floor")
        is_stroke = scene.layer % 2 == 1
        reach = torch.where(is_stroke, radii[scene.frame, stroke_of].clamp(min=0), torch.zeros_like(a[:, 0])) + h
        pairs = bin_pieces(a, b, reach, tile, grid)
        pair_key = ((scene.frame[pairs.piece] * grid + pairs.ty) * grid + pairs.tx) * layers + scene.layer[pairs.piece]
        keys = [pair_key]

        fills = scene.fills
        inside = None
        if fills:
            # Winding numbers per tile: interiors reach tiles no boundary piece touches.
            edges = ~is_stroke
            polygon = scene.frame[edges] * fills + scene.fill_of_stroke[stroke_of[edges]]
            evenodd = None if scene.fill_evenodd is None else scene.fill_evenodd.repeat(scene.frames)
            inside = inside_tiles(
                a[edges], b[edges], polygon, scene.frames * fills, grid, tile, scene.fill_budget, evenodd
            )
            k = torch.div(inside.key, tiles, rounding_mode="floor")
            fill_stroke = (scene.fill_of_stroke >= 0).nonzero()[:, 0]
            f, t = torch.div(k, fills, rounding_mode="floor"), inside.key % tiles
            keys.append((f * tiles + t) * layers + 2 * fill_stroke[k % fills])
        slot_key, inverse = torch.unique(torch.cat(keys), return_inverse=True)
        pair_slot = inverse[: len(pair_key)]

        ox, oy = tile_offsets(tile, a.dtype, a.device)
        cx, cy = (pairs.tx * tile).to(a.dtype)[:, None], (pairs.ty * tile).to(a.dtype)[:, None]
        columns = piece_columns(a, b, pairs.piece)
        d2, dx, dy, _ = nearest_on_piece(columns, ox, oy, cx, cy)

        slot_layer = slot_key % layers
        slot_frame = torch.div(slot_key, layers * tiles, rounding_mode="floor")
        slot_tile = torch.div(slot_key, layers, rounding_mode="floor") % tiles
        slot_stroke = torch.div(slot_layer, 2, rounding_mode="floor")
        slot_is_stroke = (slot_layer % 2 == 1)[:, None]
        if inside is not None:
            k = scene.fill_of_stroke[slot_stroke].clamp(min=0)
            winding = inside.lookup((slot_frame * fills + k) * tiles + slot_tile)
            sign = torch.where(winding != 0, 1.0, -1.0).to(a.dtype)
            # Fill edges are the last pieces, so their pairs are the last rows (pairs follow pieces);
            # only the edges of polygons that wind twice somewhere can lie between two inside regions.
            first = int(torch.searchsorted(pairs.piece, int(is_stroke.sum())))
            piece = pairs.piece[first:]
            polygon = scene.frame[piece] * fills + scene.fill_of_stroke[stroke_of[piece]]
            rows = inside.deep[polygon].nonzero()[:, 0] + first
            if len(rows):
                u = _side_code(winding, a.dtype).index_select(0, pair_slot[rows])
                _, _, ex, ey, _ = (c[rows] for c in columns)
                # A pixel centre on the edge's line takes the side the winding count gave it: left
                # of the crossing (then below, for a level edge), as if moved by (-1, 1e-6) * 1e-20 px.
                tie = (ey + ex * 1e-6) * 1e-20
                cross = dy[rows].mul_(ex).addcmul_(ey, dx[rows], value=-1).add_(tie).mul_(u)
                d2[rows] = d2[rows].masked_fill_((cross >= 0).logical_not_(), _FAR2)
                del u, cross
            del winding
        else:
            sign = d2.new_ones((len(slot_key), tile * tile))
        del dx, dy, columns
        index = pair_slot[:, None].expand_as(d2)
        d2min = torch.full((len(slot_key), tile * tile), _FAR2, dtype=a.dtype, device=a.device)
        d2min.scatter_reduce_(0, index, d2, reduce="amin")
        nearest = None
        if any(ctx.needs_input_grad[:2]):
            # The nearest pair of every slot pixel (lowest index on ties); len(pairs) = none.
            npairs = len(pairs.piece)
            candidate = torch.where(
                d2 == d2min.gather(0, index), torch.arange(npairs, device=a.device, dtype=torch.int32)[:, None], npairs
            )
            nearest = torch.full(d2min.shape, npairs, dtype=torch.int32, device=a.device)
            nearest.scatter_reduce_(0, index, candidate, reduce="amin")
        d = d2min.sqrt()
        r = radii[slot_frame, slot_stroke].clamp(min=0)[:, None]
        coverage = torch.where(slot_is_stroke, stroke_coverage(d, r, h), ramp(sign * d, h))
        opacity = scene.opacities[slot_layer][:, None]
        alpha = opacity * coverage

        stacks = stack_slots(slot_key, layers)
        alpha_s = alpha[stacks.order]
        colour_s = scene.colours[slot_layer[stacks.order]]
        above, total = transmittance_above(alpha_s, stacks)
        channels = len(scene.background)
        out = torch.full((scene.frames, channels, scene.size * scene.size), scene.fill, dtype=a.dtype, device=a.device)
        # Write the active tiles straight into the (F, C, H, W) image through a tiled view.
        tiled = out.view(scene.frames, channels, grid, tile, grid, tile)
        gf, gy, gx = _tile_coords(stacks.group, grid)
        tiled[gf, :, gy, :, gx, :] = over(alpha_s, colour_s, scene.background, above, total, stacks).view(
            -1, channels, tile, tile
        )

        ctx.save_for_backward(a, b, radii)
        ctx.scene, ctx.pairs, ctx.nearest = scene, pairs, nearest
        ctx.slot = (slot_frame, slot_stroke, slot_is_stroke, r, sign, opacity, d)
        ctx.stacks, ctx.alpha_s, ctx.colour_s, ctx.above = stacks, alpha_s, colour_s, above
        return out.view(scene.frames, channels, scene.size, scene.size)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        a, b, radii = ctx.saved_tensors
        scene, pairs, stacks = ctx.scene, ctx.pairs, ctx.stacks
        slot_frame, slot_stroke, slot_is_stroke, r, sign, opacity, d = ctx.slot
        h, tile, grid = scene.ramp, scene.tile, scene.grid

        channels = len(scene.background)
        gf, gy, gx = _tile_coords(stacks.group, grid)
        g = grad.reshape(scene.frames, channels, grid, tile, grid, tile)[gf, :, gy, :, gx, :].reshape(
            -1, channels, tile * tile
        )
        g_alpha = torch.empty_like(d)
        g_alpha[stacks.order] = over_backward(g, ctx.alpha_s, ctx.colour_s, scene.background, ctx.above, stacks)
        g_cov = g_alpha * opacity

        dcov_dd, dcov_dr = stroke_coverage_grads(d, r, h)
        g_radii = None
        if ctx.needs_input_grad[2]:
            g_r = (g_cov * dcov_dr * slot_is_stroke).sum(dim=1)
            g_radii = torch.zeros_like(radii).index_put_((slot_frame, slot_stroke), g_r, accumulate=True)
            # Negative widths render as zero width, so they get no gradient either.
            g_radii = g_radii * (radii > 0)
        if ctx.nearest is None:
            return None, None, g_radii, None

        g_d = g_cov * torch.where(slot_is_stroke, dcov_dd, sign * ramp_slope(sign * d, h))
        # Only slot pixels on a slope of the profile move; find their nearest piece again.
        slot, pixel = g_d.nonzero(as_tuple=True)
        pair = ctx.nearest[slot, pixel].long()
        piece = pairs.piece[pair]
        ox, oy = tile_offsets(tile, a.dtype, a.device)
        cx, cy = (pairs.tx[pair] * tile).to(a.dtype)[:, None], (pairs.ty[pair] * tile).to(a.dtype)[:, None]
        _, dx, dy, t = nearest_on_piece(piece_columns(a, b, piece), ox[pixel][:, None], oy[pixel][:, None], cx, cy)
        dist = d[slot, pixel][:, None]
        coef = torch.where(
            dist > 0,
            g_d[slot, pixel][:, None] / torch.where(dist > 0, dist, torch.ones_like(dist)),
            torch.zeros_like(dist),
        )
        # d dist / d a = -(1 - t) (p - q) / dist, d dist / d b = -t (p - q) / dist.
        step = torch.cat([dx, dy], dim=1) * coef
        g_b_entry = -t * step
        g_a = torch.zeros_like(a).index_add_(0, piece, -step - g_b_entry)
        g_b = torch.zeros_like(b).index_add_(0, piece, g_b_entry)
        return g_a, g_b, g_radii, None
