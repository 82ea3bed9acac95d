"""VAE encoding of many frames with gradients, in chunks and with gradient checkpointing.

The 2D VAE encodes each frame on its own, so frames can be encoded a few at a time. With
checkpointing only one chunk's encoder activations exist during the backward pass (they are
recomputed), which is what lets 24 frames fit in a small GPU. Only the deterministic part (the
posterior's mean and log-variance) is checkpointed; the posterior is sampled afterwards, so the
recomputation cannot draw different noise.
"""

from __future__ import annotations

import torch
from diffusers import AutoencoderKL
from diffusers.models.autoencoders.vae import DiagonalGaussianDistribution
from torch.utils.checkpoint import checkpoint


def _moments(vae: AutoencoderKL, images: torch.Tensor) -> torch.Tensor:
    return vae.encode(images).latent_dist.parameters


def encode_latents(
    vae: AutoencoderKL,
    images: torch.Tensor,
    *,
    chunk_size: int = 4,
    checkpointed: bool = True,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """Latents (F, C, h, w) of ``images`` (F, 3, H, W) in [-1, 1], times the VAE scaling factor.

    A posterior sample, as the paper's code takes. ``chunk_size`` frames go through the encoder at a
    time; ``checkpointed`` recomputes each chunk's activations in the backward pass instead of
    keeping them (it only applies when gradients are being recorded).
    """
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be at least 1, got {chunk_size}")
    record = checkpointed and torch.is_grad_enabled() and images.requires_grad
    parts = []
    for chunk in images.split(chunk_size):
        if record:
            parts.append(checkpoint(_moments, vae, chunk, use_reentrant=False))
        else:
            parts.append(_moments(vae, chunk))
    posterior = DiagonalGaussianDistribution(torch.cat(parts))
    return posterior.sample(generator=generator) * vae.config.scaling_factor
