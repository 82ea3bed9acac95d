"""Frames to Wan latents: the causal VAE's 4k+1 frame rule and its per-channel normalisation.

Frame count. ``AutoencoderKLWan`` encodes frame 0 alone and then chunks of four, into
1 + (F - 1) // 4 latent frames; frames past the last whole chunk are dropped without a word (16
frames give 4 latent frames that see only 13). Frames are therefore *padded*, never dropped or
resampled: an animation of F frames is continued cyclically to the next count of the form 4k + 1,
frames[0], ..., frames[F - 1], frames[0], frames[1], ... The usual counts 8, 16 and 24 get one
extra frame, frame 0 again: the loop closed, as the SVG export closes it. Every animation frame is
scored, its timing is kept (no frame is stretched or interpolated), and a padded copy's gradient
adds to its original's. A count that is already 4k + 1 (17, 25) is scored as is.

Normalisation. The encoder's posterior mean is taken (diffusers' Wan pipelines encode with
``sample_mode="argmax"``) and normalised per channel as they do,
(mean - latents_mean) * (1 / latents_std), with both vectors from the VAE's config.
"""

from __future__ import annotations

import torch
from diffusers.models.autoencoders.vae import DiagonalGaussianDistribution
from torch.utils.checkpoint import checkpoint

#: the VAE's temporal compression: one latent frame per this many frames after the first
TEMPORAL = 4


def causal_frame_count(frames: int) -> int:
    """The smallest 4k + 1 >= ``frames``: what ``frames`` frames are padded to."""
    if frames < 1:
        raise ValueError(f"need at least one frame, got {frames}")
    return 1 + TEMPORAL * -(-(frames - 1) // TEMPORAL)


def latent_frame_count(frames: int) -> int:
    """Latent frames of ``frames`` (4k + 1) input frames: 1 + (frames - 1) // 4."""
    return 1 + (frames - 1) // TEMPORAL


def pad_frames(frames: torch.Tensor) -> torch.Tensor:
    """(F, ...) frames continued cyclically to :func:`causal_frame_count` (F) frames."""
    count = frames.shape[0]
    order = torch.arange(causal_frame_count(count), device=frames.device) % count
    return frames if order.numel() == count else frames[order]


def latent_statistics(vae, like: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(latents_mean, 1 / latents_std) from the VAE's config, shaped (1, C, 1, 1, 1) like ``like``."""
    channels = vae.config.z_dim
    mean = torch.tensor(vae.config.latents_mean).view(1, channels, 1, 1, 1).to(like.device, like.dtype)
    inverse_std = 1.0 / torch.tensor(vae.config.latents_std).view(1, channels, 1, 1, 1).to(like.device, like.dtype)
    return mean, inverse_std


def normalise(latents: torch.Tensor, vae) -> torch.Tensor:
    """(z - latents_mean) * (1 / latents_std), per channel: the space Wan's transformer denoises."""
    mean, inverse_std = latent_statistics(vae, latents)
    return (latents - mean) * inverse_std


def posterior_mean(vae, video: torch.Tensor) -> torch.Tensor:
    """The posterior mean of ``video`` by diffusers' own ``AutoencoderKLWan.encode``."""
    return vae.encode(video).latent_dist.mode()


def _encode_chunk(encoder, chunk: torch.Tensor, *cache):
    """One causal chunk through ``encoder`` from the cache the chunks before it left; (output,
    *the cache it leaves). Pure in its arguments, so a checkpoint can recompute it."""
    cache = list(cache)
    out = encoder(chunk, feat_cache=cache, feat_idx=[0])
    return (out, *cache)


def chunked_posterior_mean(vae, video: torch.Tensor) -> torch.Tensor:
    """The posterior mean as ``AutoencoderKLWan.encode`` computes it (frame 0, then four frames at
    a time through the encoder, carrying its causal cache; then ``quant_conv``), each chunk
    checkpointed on its own: the backward pass recomputes one chunk at a time, so it keeps one
    chunk's activations, not the clip's. The cache tensors are the chunk's inputs and outputs, so
    gradients flow through them from later frames to earlier ones as in the plain encode."""
    cache: tuple = (None,) * vae._cached_conv_counts["encoder"]
    chunks = [video[:, :, :1]] + list(video[:, :, 1:].split(TEMPORAL, dim=2))
    outputs = []
    for chunk in chunks:
        out, *cache = checkpoint(_encode_chunk, vae.encoder, chunk, *cache, use_reentrant=False)
        outputs.append(out)
    moments = vae.quant_conv(torch.cat(outputs, dim=2))
    return DiagonalGaussianDistribution(moments).mode()


def encode_video(vae, video: torch.Tensor, *, checkpointed: bool = False) -> torch.Tensor:
    """Normalised latents (1, C, T, h, w) of ``video`` (1, 3, 4k + 1, H, W) in [-1, 1].

    ``checkpointed`` (with gradients recorded): :func:`chunked_posterior_mean`, the same latents
    with one causal chunk's activations kept at a time instead of the whole clip's.
    """
    if (video.shape[2] - 1) % TEMPORAL:
        raise ValueError(f"the Wan VAE needs 4k + 1 frames, got {video.shape[2]}; pad them with pad_frames")
    if checkpointed and torch.is_grad_enabled() and video.requires_grad:
        latents = chunked_posterior_mean(vae, video)
    else:
        latents = posterior_mean(vae, video)
    return normalise(latents, vae)
