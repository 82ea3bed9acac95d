"""Counting what a computation costs without running it on a GPU: FLOPs and live tensor bytes.

:class:`CostMode` is a ``TorchDispatchMode``: every aten operation passes through it, on real
tensors or on ``meta`` tensors (shapes only, no memory, no arithmetic), so the real ModelScope
networks can be costed on any machine in seconds.

FLOPs (a multiply-add is 2):
- matrix products, convolutions (and their backward) and fused attention: the formulas of
  ``torch.utils.flop_counter`` (exact for these ops);
- pointwise ops (``torch.Tag.pointwise``): one per output element; reductions, normalisations,
  softmax and scatters: one per input element. An estimate (a sqrt or exp costs more than one
  FLOP on paper), and small next to the networks' matrix work, but it is what the rasterizer does.
- views, copies and allocations: none.

Live bytes: every storage an op creates is counted from its creation until Python frees it
(a ``weakref.finalize`` on the storage; a view shares its base's storage and adds nothing), on top
of the ``resident`` tensors (weights) and ``extra_bytes`` (optimiser state) the caller names; ``peak`` is the
largest sum seen. This is the allocator's view without fragmentation or workspace:
``torch.cuda.max_memory_allocated`` on a GPU reads somewhat higher.
Attention on ``meta`` tensors would otherwise take PyTorch's math path and materialise the
(L x L) score matrices; :func:`fused_attention` routes it to the memory-efficient kernel's op, as
a GPU's scaled-dot-product attention does.
"""

from __future__ import annotations

import weakref
from collections import defaultdict
from contextlib import contextmanager

import torch
import torch.nn.functional as F
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils._pytree import tree_flatten
from torch.utils.flop_counter import flop_registry

_aten = torch.ops.aten
#: ops that read every element of their first input once
_PER_INPUT = {
    _aten.sum,
    _aten.mean,
    _aten.amax,
    _aten.amin,
    _aten.max,
    _aten.min,
    _aten.prod,
    _aten.var_mean,
    _aten.scatter_reduce,
    _aten.scatter_add,
    _aten.index_add,
    _aten.cumsum,
    _aten.native_group_norm,
    _aten.native_group_norm_backward,
    _aten.native_layer_norm,
    _aten.native_layer_norm_backward,
    _aten._softmax,
    _aten._softmax_backward_data,
    _aten._safe_softmax,
    _aten.grid_sampler_2d,
    _aten.grid_sampler_2d_backward,
    _aten.upsample_bilinear2d,
}


def op_flops(func, args: tuple, kwargs: dict, out) -> tuple[int, int]:
    """(dense, elementwise) FLOPs of one aten call (see the module docstring for the rules)."""
    packet = func._overloadpacket
    if packet in flop_registry:
        return int(flop_registry[packet](*args, **kwargs, out_val=out)), 0
    if packet in _PER_INPUT:
        first = next((a for a in tree_flatten(args)[0] if isinstance(a, torch.Tensor)), None)
        return 0, first.numel() if first is not None else 0
    if torch.Tag.pointwise in func.tags:
        outs = [t for t in tree_flatten(out)[0] if isinstance(t, torch.Tensor)]
        return 0, sum(t.numel() for t in outs)
    return 0, 0


class CostMode(TorchDispatchMode):
    """Adds up FLOPs per (phase, device type) and tracks live tensor bytes and their peak.

    ``resident``: tensors alive before and after (weights), counted once from the start.

    Set ``phase`` to label what runs next (``render``, ``encode``...); ``flops[(phase,
    device_type)]`` then holds that phase's FLOPs on that device (in a backward pass the device
    tells the parts apart: ``meta`` networks vs the CPU rasterizer).
    """

    def __init__(self, resident=(), extra_bytes: int = 0) -> None:
        super().__init__()
        self.phase = "other"
        self.flops: dict[tuple[str, str], int] = defaultdict(int)
        #: the matrix-product/convolution/attention part of ``flops``
        self.dense: dict[tuple[str, str], int] = defaultdict(int)
        # tensors alive throughout (weights): counted once, and views of them are not new memory
        self._resident = {t.untyped_storage()._cdata for t in resident}
        self.live = self.peak = storage_bytes(resident) + int(extra_bytes)
        #: the phase during which the peak was reached
        self.peak_phase = self.phase
        self._sizes: dict[int, int] = {}

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        out = func(*args, **kwargs)
        tensors = [t for t in tree_flatten(out)[0] if isinstance(t, torch.Tensor)]
        device = tensors[0].device.type if tensors else "cpu"
        dense, elementwise = op_flops(func, args, kwargs, out)
        self.flops[(self.phase, device)] += dense + elementwise
        self.dense[(self.phase, device)] += dense
        for t in tensors:
            self._track(t.untyped_storage())
        return out

    def _track(self, storage: torch.UntypedStorage) -> None:
        key = storage._cdata
        if key in self._sizes or key in self._resident:
            return
        size = storage.nbytes()
        self._sizes[key] = size
        self.live += size
        if self.live > self.peak:
            self.peak, self.peak_phase = self.live, self.phase
        weakref.finalize(storage, self._free, key)

    def _free(self, key: int) -> None:
        self.live -= self._sizes.pop(key, 0)

    def total(self, phase: str | None = None, device: str | None = None) -> int:
        """FLOPs of one phase and/or device type (None: all)."""
        return sum(v for (p, d), v in self.flops.items() if phase in (None, p) and device in (None, d))


def _efficient_attention(query, key, value, attn_mask=None, dropout_p=0.0, is_causal=False, scale=None, **_):
    """``F.scaled_dot_product_attention``'s signature (diffusers' Wan attention names its arguments)."""
    if attn_mask is not None and attn_mask.dtype == torch.bool:
        attn_mask = torch.zeros(attn_mask.shape, dtype=query.dtype, device=query.device)
    backward = torch.is_grad_enabled() and any(t.requires_grad for t in (query, key, value))
    return _aten._scaled_dot_product_efficient_attention(
        query, key, value, attn_mask, backward, dropout_p, is_causal, scale=scale
    )[0]


@contextmanager
def fused_attention():
    """Within it, ``F.scaled_dot_product_attention`` runs as the memory-efficient attention op.

    The function is swapped on the module (and put back after), not intercepted by a mode: a
    checkpointed encoder recomputes its forward inside the backward pass, where modes set up by
    the caller's thread may not apply, and the recomputation must take the same path.
    """
    original = F.scaled_dot_product_attention
    F.scaled_dot_product_attention = _efficient_attention
    try:
        yield
    finally:
        F.scaled_dot_product_attention = original


def storage_bytes(tensors) -> int:
    """Bytes of the distinct storages behind ``tensors`` (weights shared between modules once)."""
    seen: dict[int, int] = {}
    for t in tensors:
        st = t.untyped_storage()
        seen[st._cdata] = st.nbytes()
    return sum(seen.values())


class ToMeta(torch.autograd.Function):
    """Hands CPU-rendered frames to the meta networks, and a gradient of ones back to the render."""

    @staticmethod
    def forward(ctx, frames: torch.Tensor) -> torch.Tensor:
        return torch.empty(frames.shape, dtype=frames.dtype, device="meta")

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:
        return torch.ones(grad.shape, dtype=grad.dtype, device="cpu")
