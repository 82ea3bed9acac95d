"""The rasterizer's memory budget: an estimate of a render's working memory, known before any
pixel work, and the frame chunks that keep it under the budget.

The kernel's large tensors are per (piece, tile) pair and per slot (one layer on one tile of one
frame), ``T = tile * tile`` pixels each. A piece is paired with at most the tiles of its box grown
by its reach (what :func:`~livesketch.raster.binning.box_tiles` counts), so ``P``, the sum of
those, bounds a frame's pairs. A fill's slots lie in the box around its pieces; a stroke's are
at most its pairs and in its box, and were measured at about a third of its pairs, so ``S`` takes
half. A frame then needs about ``T * itemsize * (PAIR * P + SLOT * S)`` bytes plus its images.
The factors were fitted, with headroom, to the peak memory of forward + backward (24 frames at
256 px, tile 4): estimate / measured was 1.4 for 1200 small filled squares, 2.2 for 300 long
random strokes and 1.3 for 60 large overlapping filled and stroked circles.
Frames without gradients are rendered in chunks that each fit; with gradients every frame's saved
tensors live until the backward pass, so the whole call must fit.
"""

from __future__ import annotations

import torch

from livesketch.errors import SketchError
from livesketch.raster.binning import box_tiles

#: float-sized tensors per pair pixel (distances, candidates, temporaries)
PAIR = 7
#: float-sized tensors per slot pixel over forward, saved state and backward
SLOT = 16
#: the fills' winding count may use this fraction (1 / FILL_SHARE) of the budget at once
FILL_SHARE = 16
#: image-sized float tensors per frame (output, its gradient, supersampled copies)
IMAGE = 4


def frame_bytes(
    a, b, frame, layer, reach, frames: int, layers: int, tile: int, grid: int, channels: int, budget: int
) -> torch.Tensor:
    """(F,) estimate in bytes of each frame's working memory (see the module docstring).

    ``a -> b`` (P, 2) are every piece (stroke pieces and fill boundary edges) with its ``frame``,
    ``layer`` and ``reach`` (P,). When even every layer on every tile fits ``budget``, that
    coarse bound is returned without the per-layer boxes (the common case costs little).
    """
    with torch.no_grad():
        lo, span = box_tiles(a, b, reach, tile, grid)
        count = (span[:, 0] * span[:, 1]).double()
        pairs = torch.zeros(frames, dtype=torch.float64, device=a.device).index_add_(0, frame, count)
        pixel = tile * tile * a.element_size()
        image = IMAGE * channels * (grid * tile) ** 2 * a.element_size()
        coarse = pixel * (PAIR * pairs + SLOT * layers * grid * grid) + image
        if float(coarse.sum()) <= budget:
            return coarse
        # The box around all of a layer's pieces.
        key = (frame * layers + layer)[:, None].expand(-1, 2)
        first = torch.full((frames * layers, 2), grid, dtype=torch.long, device=a.device).scatter_reduce_(
            0, key, lo, reduce="amin"
        )
        last = torch.full((frames * layers, 2), -1, dtype=torch.long, device=a.device).scatter_reduce_(
            0, key, lo + span - 1, reduce="amax"
        )
        box = (last - first + 1).clamp(min=0).prod(dim=1).double()
        layer_pairs = torch.zeros(frames * layers, dtype=torch.float64, device=a.device).index_add_(0, key[:, 0], count)
        # A fill's slots lie in its box; a stroke's are at most its pairs, and measured about a
        # third of them (neighbouring pieces share tiles): half is the estimate.
        is_fill = torch.arange(frames * layers, device=a.device) % 2 == 0
        slots = torch.where(is_fill, box, torch.minimum(box, layer_pairs / 2)).view(frames, layers).sum(1)
        return pixel * (PAIR * pairs + SLOT * slots) + image


def chunks(need: list[float], budget: int, most: int, grad: bool) -> list[tuple[int, int]]:
    """Frame ranges ``[lo, hi)`` of at most ``most`` frames whose bound fits ``budget`` bytes.

    Raises :class:`SketchError` when even one frame (or, with ``grad``, the whole call) does not fit.
    """
    refuse = (
        "the sketch is too complex to render at this size within the memory budget; simplify it or render it smaller"
    )
    if grad and sum(need) > budget:
        raise SketchError(refuse)
    out, lo, total = [], 0, 0.0
    for i, n in enumerate(need):
        if n > budget:
            raise SketchError(refuse)
        if i > lo and (total + n > budget or i - lo >= most):
            out.append((lo, i))
            lo, total = i, 0.0
        total += n
    if lo < len(need):
        out.append((lo, len(need)))
    return out
