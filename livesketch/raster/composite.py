"""Painter's-order "over" compositing of the layers that touch each tile, and its derivative.

Each active (frame, tile) gets a short stack of layers (at most the number of layers touching it),
padded with transparent layers, which composite as no-ops. Stacks are laid out depth-major
(D, G, T) so every step of the short loops over depth is one contiguous tensor op. With colours
``c_l`` over a background ``c_bg`` the result is
``C = sum_l a_l c_l prod_{k > l} (1 - a_k) + c_bg prod_k (1 - a_k)`` and
``dC/da_l = (c_l - C_below_l) prod_{k > l} (1 - a_k)``, which needs no division by ``1 - a``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass
class Stacks:
    """Where each slot sits in the padded (depth, group) layout.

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
    """Scatter per-slot rows (Z, ...) into a zero-padded (D, G, ...) stack layout."""
    out = values.new_zeros((stacks.height, len(stacks.group)) + values.shape[1:])
    out[stacks.depth, stacks.slot_group] = values
    return out


def transmittance_above(alpha: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``(above, total)``: prod_{k > l} (1 - a_k) per layer (D, G, T), and prod_k (1 - a_k) (G, T)."""
    above = torch.empty_like(alpha)
    keep = torch.ones_like(alpha[0]) if len(alpha) else alpha.new_ones(alpha.shape[1:])
    for depth in range(len(alpha) - 1, -1, -1):
        above[depth] = keep
        keep = keep * (1 - alpha[depth])
    return above, keep


def over(alpha: torch.Tensor, colour: torch.Tensor, background: torch.Tensor, above: torch.Tensor, total: torch.Tensor) -> torch.Tensor:
    """(G, C, T) stacks ``alpha`` (D, G, T) of ``colour`` (D, G, C) over ``background`` (C,)."""
    # Plain loops of elementwise ops (not einsum/BLAS), so results do not depend on batch size.
    out = total[:, None, :] * background[None, :, None]
    weight = alpha * above
    for depth in range(len(alpha)):
        out = out + weight[depth][:, None, :] * colour[depth][:, :, None]
    return out


def over_backward(grad: torch.Tensor, alpha: torch.Tensor, colour: torch.Tensor, background: torch.Tensor, above: torch.Tensor) -> torch.Tensor:
    """(D, G, T) gradient wrt ``alpha`` given the gradient (G, C, T) of :func:`over`'s output."""
    gc = (grad[None] * colour[..., None]).sum(dim=2)
    # run = grad . (what lies under layer l, background included), the forward recurrence again.
    run = (grad * background[None, :, None]).sum(dim=1)
    below = torch.empty_like(alpha)
    for depth in range(len(alpha)):
        below[depth] = run
        run = torch.lerp(run, gc[depth], alpha[depth])
    return above * (gc - below)
