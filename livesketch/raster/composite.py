"""Painter's-order "over" compositing of the layers that touch each tile, and its derivative.

Each active (frame, tile) gets a short stack of layers (at most the number of strokes touching it),
padded with transparent layers, which composite as no-ops. With premultiplied RGBA colours
``c_l = (r, g, b, 1)`` the result is ``C = sum_l a_l c_l prod_{k > l} (1 - a_k)`` and
``dC/da_l = (c_l - C_below_l) prod_{k > l} (1 - a_k)``, which needs no division by ``1 - a``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass
class Stacks:
    """Where each slot sits in the padded (group, depth) layout.

    Attributes:
        group: (G,) the flat (frame, tile) index of each active tile, ascending.
        slot_group: (Z,) the group of each slot.
        depth: (Z,) the slot's position in its group's stack, bottom first.
        height: the tallest stack D.
    """

    group: torch.Tensor
    slot_group: torch.Tensor
    depth: torch.Tensor
    height: int


def stack_slots(keys: torch.Tensor, layers: int) -> Stacks:
    """Group sorted slot keys ``(frame, tile) * layers + layer`` into per-tile stacks."""
    group, slot_group, counts = torch.unique_consecutive(torch.div(keys, layers, rounding_mode="floor"), return_inverse=True, return_counts=True)
    start = torch.cumsum(counts, 0) - counts
    depth = torch.arange(len(keys), device=keys.device) - start[slot_group]
    height = int(counts.max()) if len(counts) else 0
    return Stacks(group, slot_group, depth, height)


def pad(values: torch.Tensor, stacks: Stacks) -> torch.Tensor:
    """Scatter per-slot rows (Z, ...) into a zero-padded (G, D, ...) stack layout."""
    out = values.new_zeros((len(stacks.group), stacks.height) + values.shape[1:])
    out[stacks.slot_group, stacks.depth] = values
    return out


def _above(alpha: torch.Tensor) -> torch.Tensor:
    """(G, D, T) transmittance of the layers strictly above each layer: prod_{k > l} (1 - a_k)."""
    keep = torch.flip(torch.cumprod(torch.flip(1 - alpha, [1]), dim=1), [1])
    return torch.cat([keep[:, 1:], torch.ones_like(keep[:, :1])], dim=1)


def over(alpha: torch.Tensor, colour: torch.Tensor) -> torch.Tensor:
    """(G, T, 4) premultiplied RGBA of stacks ``alpha`` (G, D, T) with ``colour`` (G, D, 4)."""
    return torch.einsum("gdt,gdc->gtc", alpha * _above(alpha), colour)


def over_backward(grad: torch.Tensor, alpha: torch.Tensor, colour: torch.Tensor) -> torch.Tensor:
    """(G, D, T) gradient wrt ``alpha`` given the gradient (G, T, 4) of :func:`over`'s output."""
    gc = torch.einsum("gtc,gdc->gdt", grad, colour)
    # below[l] = grad . (composite of layers under l), by the same recurrence as the forward pass.
    below = torch.empty_like(alpha)
    run = torch.zeros_like(alpha[:, 0])
    for depth in range(alpha.shape[1]):
        below[:, depth] = run
        run = run * (1 - alpha[:, depth]) + gc[:, depth] * alpha[:, depth]
    return _above(alpha) * (gc - below)
