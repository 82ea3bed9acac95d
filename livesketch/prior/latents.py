"""Encoding many frames to latents with gradients, in chunks and optionally checkpointed.

The 2D encoder (the SD VAE's, or TAESD's) encodes each frame on its own, so frames can be encoded
a few at a time. Keeping every chunk's activations for the backward pass costs memory (about
0.41 GB per 256 px frame for ModelScope's VAE in fp16); checkpointing keeps one chunk's at a time
and recomputes the encoder forward in the backward pass instead (6.55 TFLOP more per 24-frame
evaluation). :func:`livesketch.prior.memory.should_checkpoint` decides. Only the deterministic
part (the VAE posterior's mean and log-variance) is checkpointed; the posterior is sampled
afterwards, so a recomputation cannot draw different noise.

Encoder gradients on a subset of frames (4D-fy's memory trick). The SDS gradient reaches the sketch
through every frame's encoding, but one step need not carry all of them: with ``grad_frames`` the
encoder records gradients for k of the F frames only (drawn afresh each step,
:func:`choose_grad_frames`) and encodes the others under ``torch.no_grad``. The latents are put
back in frame order before the posterior is sampled, so the UNet sees exactly what the full encode
gives; only the gradient of the other F - k frames' latents stops at the latents. The backward pass
costs the encoder's for k frames (and, unless checkpointed, keeps only k frames' activations);
over the steps every frame's encoder path is differentiated, on average k / F of the time.
"""

from __future__ import annotations

import torch
from diffusers import AutoencoderKL, AutoencoderTiny
from diffusers.models.autoencoders.vae import DiagonalGaussianDistribution
from torch.utils.checkpoint import checkpoint

Encoder = AutoencoderKL | AutoencoderTiny


def _encode(vae: Encoder, images: torch.Tensor) -> torch.Tensor:
    """The deterministic encoder output: posterior parameters (VAE) or latents (TAESD)."""
    out = vae.encode(images)
    return out.latents if isinstance(vae, AutoencoderTiny) else out.latent_dist.parameters


def choose_grad_frames(frames: int, k: int | None, generator: torch.Generator | None = None) -> torch.Tensor | None:
    """``k`` distinct frame indices of ``frames``, sorted, uniformly at random from ``generator``;
    None (every frame, and nothing drawn, so the generator's later draws are the full path's) when
    ``k`` is None or at least ``frames``."""
    if k is None or k >= frames:
        return None
    device = generator.device if generator is not None else "cpu"
    return torch.randperm(frames, generator=generator, device=device)[:k].sort().values


def _encode_chunks(vae: Encoder, images: torch.Tensor, chunk_size: int, checkpointed: bool) -> torch.Tensor:
    """``_encode`` of ``images`` ``chunk_size`` at a time (each chunk recomputed in the backward
    pass when ``checkpointed`` and gradients are recorded)."""
    record = checkpointed and torch.is_grad_enabled() and images.requires_grad
    parts = []
    for chunk in images.split(chunk_size):
        if record:
            parts.append(checkpoint(_encode, vae, chunk, use_reentrant=False))
        else:
            parts.append(_encode(vae, chunk))
    return torch.cat(parts)


def _encode_subset(
    vae: Encoder, images: torch.Tensor, grad_frames: torch.Tensor, chunk_size: int, checkpointed: bool
) -> torch.Tensor:
    """``_encode_chunks`` of all frames, recording gradients only for the ``grad_frames``; the
    outputs in frame order."""
    count = images.shape[0]
    chosen = torch.zeros(count, dtype=torch.bool)
    chosen[grad_frames.cpu()] = True
    with_grad, without = chosen.nonzero().squeeze(1), (~chosen).nonzero().squeeze(1)
    order = torch.cat([with_grad, without]).argsort().to(images.device)
    kept = _encode_chunks(vae, images[with_grad.to(images.device)], chunk_size, checkpointed)
    with torch.no_grad():
        rest = _encode_chunks(vae, images[without.to(images.device)], chunk_size, False)
    return torch.cat([kept, rest])[order]


def encode_latents(
    vae: Encoder,
    images: torch.Tensor,
    *,
    chunk_size: int = 4,
    checkpointed: bool = True,
    generator: torch.Generator | None = None,
    grad_frames: torch.Tensor | None = None,
) -> torch.Tensor:
    """Latents (F, C, h, w) of ``images`` (F, 3, H, W) in [-1, 1], in the UNet's scaled latent space.

    The VAE gives a posterior sample (as the paper's code takes) times its ``scaling_factor``
    (0.18215); TAESD's output is already in that space (``scaling_factor`` 1.0). ``chunk_size``
    frames go through the encoder at a time; ``checkpointed`` recomputes each chunk's activations
    in the backward pass instead of keeping them (it only applies when gradients are recorded).
    ``grad_frames`` (indices, from :func:`choose_grad_frames`): only those frames' encodings record
    gradients, the others are encoded without; None: every frame's.
    """
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be at least 1, got {chunk_size}")
    if grad_frames is None:
        out = _encode_chunks(vae, images, chunk_size, checkpointed)
    else:
        out = _encode_subset(vae, images, grad_frames, chunk_size, checkpointed)
    if isinstance(vae, AutoencoderKL):
        out = DiagonalGaussianDistribution(out).sample(generator=generator)
    return out * vae.config.scaling_factor
