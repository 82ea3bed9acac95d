"""How much memory an encode with gradients keeps, and whether to checkpoint it.

Without checkpointing, every activation the encoder's backward needs stays alive from the encode
until the backward pass. Their size is measured, not guessed: the encoder is rebuilt on the
``meta`` device (shapes only, no memory, well under a second) and one frame is encoded under a
saved-tensors hook that adds up the bytes autograd keeps (weights excluded). ``auto`` turns
checkpointing on only when the activations of the frames that get encoder gradients (all, or
``grad_frames`` of them) would not fit in half of the device's free memory (the other half is
headroom for the UNet's transient activations and the allocator).
"""

from __future__ import annotations

import os

import torch

POLICIES = ("auto", "on", "off")
#: the share of free memory the kept activations may take before ``auto`` checkpoints
FREE_SHARE = 0.5


def saved_activation_bytes(twin, run) -> int:
    """Bytes of activations autograd keeps while ``run(twin)`` runs (a model rebuilt on ``meta``),
    its weights excluded."""
    weights = {p.untyped_storage()._cdata for p in twin.parameters()}
    total = 0

    def pack(t: torch.Tensor) -> torch.Tensor:
        nonlocal total
        if t.untyped_storage()._cdata not in weights:
            total += t.untyped_storage().nbytes()
        return t

    with torch.autograd.graph.saved_tensors_hooks(pack, lambda t: t):
        run(twin)
    return total


def meta_twin(model, dtype: torch.dtype):
    """``model``'s architecture rebuilt on the ``meta`` device in ``dtype`` (shapes only), frozen."""
    from livesketch.prior.logs import quiet_libraries

    quiet_libraries()  # AutoencoderTiny's config carries a key its constructor ignores, noisily
    with torch.device("meta"):
        twin = type(model).from_config(model.config)
    return twin.to(dtype=dtype).requires_grad_(False)


def saved_bytes_per_frame(vae, resolution: tuple[int, int], dtype: torch.dtype) -> int:
    """Bytes of activations autograd keeps for encoding one frame at ``resolution`` (meta run)."""
    from livesketch.prior.latents import _encode

    image = torch.zeros((1, 3, *resolution), device="meta", dtype=dtype, requires_grad=True)
    return saved_activation_bytes(meta_twin(vae, dtype), lambda twin: _encode(twin, image))


def free_bytes(device: torch.device) -> int:
    """Free memory of a CUDA device, or available RAM for the CPU."""
    if device.type == "cuda":
        return torch.cuda.mem_get_info(device)[0]
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def should_checkpoint(policy: str, kept_bytes: int, free: int) -> bool:
    """``on``/``off`` as asked; ``auto``: on when ``kept_bytes`` exceed ``FREE_SHARE`` of ``free``."""
    if policy not in POLICIES:
        raise ValueError(f"unknown checkpointing policy {policy!r}; choose one of {', '.join(POLICIES)}")
    if policy == "auto":
        return kept_bytes > FREE_SHARE * free
    return policy == "on"
