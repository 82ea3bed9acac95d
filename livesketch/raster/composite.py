"""Painter's-order "over" compositing of the layers that touch each tile, and its derivative.

Each active (frame, tile) is a group with a short stack of slots (one per layer touching it).
Groups are ranked tallest first and slots laid out depth by depth, so at depth ``l`` the groups
that still have a layer are exactly ranks ``0 .. n_l - 1`` and every step of the short loops
over depth is one contiguous slice: no padding, work in proportion to the slots. With colours
``c_l`` over a background ``c_bg`` the result is
``C = sum_l a_l c_l prod_{k > l} (1 - a_k) + c_bg prod_k (1 - a_k)`` and
``dC/da_l = (c_l - C_below_l) prod_{k > l} (1 - a_k)``, which needs no division by ``1 - a``.
Only elementwise ops are used (no BLAS), so a frame's result does not depend on the batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass
class Stacks:
    """The depth-major layout of slots.

    Attributes:
        group: (G,) the flat (frame, tile) index of each group, tallest stack first.
        order: (Z,) slot indices in layout order (depth by depth, then by group rank).
        starts: D + 1 offsets; depth ``l`` is layout rows ``starts[l]:starts[l + 1]``, which
            belong to the groups of rank ``0 .. starts[l + 1] - starts[l] - 1``.
    """

    group: torch.Tensor
    order: torch.Tensor
    starts: list[int]


def stack_slots(keys: torch.Tensor, layers: int) -> Stacks:
    """Lay out sorted slot keys ``(frame, tile) * layers + layer`` as stacks, bottom layer first."""
    group, slot_group, counts = torch.unique_consecutive(
        torch.div(keys, layers, rounding_mode="floor"), return_inverse=True, return_counts=True
    )
    start = torch.cumsum(counts, 0) - counts
    depth = torch.arange(len(keys), device=keys.device) - start[slot_group]
    by_height = torch.argsort(counts, descending=True, stable=True)
    rank = torch.empty_like(by_height)
    rank[by_height] = torch.arange(len(by_height), device=keys.device)
    order = torch.argsort(depth * max(len(group), 1) + rank[slot_group])
    per_depth = torch.bincount(depth, minlength=0).tolist() if len(keys) else []
    starts = [0]
    for n in per_depth:
        starts.append(starts[-1] + n)
    return Stacks(group[by_height], order, starts)


def _spans(stacks: Stacks) -> list[tuple[int, int]]:
    return [(stacks.starts[k], stacks.starts[k + 1]) for k in range(len(stacks.starts) - 1)]


def transmittance_above(alpha: torch.Tensor, stacks: Stacks) -> tuple[torch.Tensor, torch.Tensor]:
    """``(above, total)``: prod_{k > l} (1 - a_k) per slot (Z, T) and prod_k (1 - a_k) (G, T)."""
    above = torch.empty_like(alpha)
    keep = alpha.new_ones((len(stacks.group), alpha.shape[1]))
    for lo, hi in reversed(_spans(stacks)):
        above[lo:hi] = keep[: hi - lo]
        keep[: hi - lo] *= 1 - alpha[lo:hi]
    return above, keep


def over(
    alpha: torch.Tensor,
    colour: torch.Tensor,
    background: torch.Tensor,
    above: torch.Tensor,
    total: torch.Tensor,
    stacks: Stacks,
) -> torch.Tensor:
    """(G, C, T) image of the stacks: ``alpha`` (Z, T) and ``colour`` (Z, C) in layout order."""
    out = total[:, None, :] * background[None, :, None]
    weight = alpha * above
    for lo, hi in _spans(stacks):
        out[: hi - lo] += weight[lo:hi, None, :] * colour[lo:hi, :, None]
    return out


def over_backward(
    grad: torch.Tensor,
    alpha: torch.Tensor,
    colour: torch.Tensor,
    background: torch.Tensor,
    above: torch.Tensor,
    stacks: Stacks,
) -> torch.Tensor:
    """(Z, T) gradient wrt ``alpha`` (layout order) given the gradient (G, C, T) of :func:`over`."""
    # run = grad . (what lies under the current layer, background included).
    run = (grad * background[None, :, None]).sum(dim=1)
    out = torch.empty_like(alpha)
    for lo, hi in _spans(stacks):
        n = hi - lo
        gc = (grad[:n] * colour[lo:hi, :, None]).sum(dim=1)
        out[lo:hi] = above[lo:hi] * (gc - run[:n])
        run[:n] = torch.lerp(run[:n], gc, alpha[lo:hi])
    return out
