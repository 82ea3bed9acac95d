"""Score-distillation sampling (SDS) in latent space, as pure functions of tensors.

For latents z, a timestep t ~ U[t_min, t_max) and noise e ~ N(0, I), the noisy latents are
z_t = sqrt(ab_t) z + sqrt(1 - ab_t) e (the scheduler's ``add_noise``). A frozen denoiser predicts
the noise with and without the prompt; classifier-free guidance combines them as
e_hat = e_u + g (e_c - e_u). The SDS gradient on z is w(t) (e_hat - e) with w(t) = 1 - ab_t; the
denoiser is never differentiated. It is handed to autograd as the surrogate
0.5 * ||z - stopgrad(z - grad)||^2, whose gradient with respect to z is exactly ``grad``, so the
gradient continues into whatever produced z (the VAE encoder, the renderer, the sketch).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import torch

from livesketch.prior.base import PromptEmbedding, SDSConfig

WEIGHTINGS = ("1-alpha_bar", "uniform")

#: (noisy latents (B, C, F, h, w), timesteps (B,), text embeddings (B, L, D)) -> predicted noise
NoisePredictor = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]


class NoiseSchedule(Protocol):
    """What SDS needs from a diffusers scheduler (``DDIMScheduler`` has both)."""

    alphas_cumprod: torch.Tensor

    def add_noise(self, original_samples: torch.Tensor, noise: torch.Tensor, timesteps: torch.Tensor) -> torch.Tensor:
        """z_t = sqrt(ab_t) z + sqrt(1 - ab_t) noise."""
        ...


@dataclass
class SDSStep:
    """One SDS evaluation: the surrogate loss and what went into its gradient."""

    #: scalar whose gradient w.r.t. the latents is ``gradient``
    loss: torch.Tensor
    #: the timestep drawn, shape (1,)
    timestep: torch.Tensor
    #: the noise added, shaped like the latents (float32)
    noise: torch.Tensor
    #: guided noise prediction e_hat (float32)
    noise_pred: torch.Tensor
    #: w(t) (e_hat - e) (float32)
    gradient: torch.Tensor


def check_config(config: SDSConfig, num_train_timesteps: int) -> None:
    """Raise ValueError unless the timestep range and weighting are usable."""
    if not 0 <= config.t_min < config.t_max <= num_train_timesteps:
        raise ValueError(
            f"SDS timesteps need 0 <= t_min < t_max <= {num_train_timesteps}, got [{config.t_min}, {config.t_max})"
        )
    if config.weighting not in WEIGHTINGS:
        raise ValueError(f"unknown SDS weighting {config.weighting!r}; choose one of {', '.join(WEIGHTINGS)}")


def sample_timestep(config: SDSConfig, generator: torch.Generator | None = None) -> torch.Tensor:
    """One integer timestep uniform in [t_min, t_max), shape (1,), on the generator's device."""
    device = generator.device if generator is not None else "cpu"
    return torch.randint(config.t_min, config.t_max, (1,), generator=generator, device=device)


def guided_noise(noise_uncond: torch.Tensor, noise_cond: torch.Tensor, guidance_scale: float) -> torch.Tensor:
    """Classifier-free guidance: e_u + g (e_c - e_u)."""
    return noise_uncond + guidance_scale * (noise_cond - noise_uncond)


def sds_weight(alphas_cumprod: torch.Tensor, timestep: torch.Tensor, weighting: str) -> torch.Tensor:
    """w(t): ``1 - alpha_bar_t`` (the paper's) or 1 (``uniform``), as a float32 tensor like ``timestep``."""
    if weighting == "1-alpha_bar":
        return 1.0 - alphas_cumprod.to(timestep.device, torch.float32)[timestep]
    if weighting == "uniform":
        return torch.ones(timestep.shape, device=timestep.device)
    raise ValueError(f"unknown SDS weighting {weighting!r}; choose one of {', '.join(WEIGHTINGS)}")


def sds_gradient(noise_pred: torch.Tensor, noise: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """The SDS gradient w(t) (e_hat - e); ``weight`` broadcasts over the batch dimension."""
    return weight.reshape(-1, *([1] * (noise.dim() - 1))) * (noise_pred - noise)


def draw_noise(latents: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
    """e ~ N(0, I) shaped like ``latents``, drawn on the generator's device (the latents' without
    one), then moved to the latents' device."""
    noise_device = generator.device if generator is not None else latents.device
    return torch.randn(latents.shape, generator=generator, device=noise_device).to(latents.device)


def predict_both(
    predict: Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor],
    noisy: torch.Tensor,
    timestep: torch.Tensor,
    prompt: PromptEmbedding,
) -> tuple[torch.Tensor, torch.Tensor]:
    """The network's unconditional and conditional predictions (float32) for ``noisy`` (B, ...) at
    ``timestep`` (1,), from one call on the batch [unconditional, conditional] that classifier-free
    guidance needs."""
    batch = noisy.shape[0]
    embeddings = torch.cat([prompt.uncond.expand(batch, -1, -1), prompt.cond.expand(batch, -1, -1)])
    both = predict(torch.cat([noisy, noisy]), timestep.expand(2 * batch), embeddings).float()
    uncond, cond = both.chunk(2)
    return uncond, cond


def sds_surrogate(latents: torch.Tensor, gradient: torch.Tensor) -> torch.Tensor:
    """0.5 ||z - stopgrad(z - grad)||^2: a scalar whose gradient w.r.t. ``latents`` is ``gradient``."""
    target = (latents - gradient).detach()
    return 0.5 * (latents - target).pow(2).sum()


def score_distillation(
    latents: torch.Tensor,
    predict_noise: NoisePredictor,
    prompt: PromptEmbedding,
    guidance_scale: float,
    schedule: NoiseSchedule,
    config: SDSConfig = SDSConfig(),
    generator: torch.Generator | None = None,
) -> SDSStep:
    """One SDS evaluation on ``latents`` (B, C, F, h, w); one timestep shared by all frames.

    The denoiser runs once on the batch [unconditional, conditional] without gradients. Timestep and
    noise come from ``generator`` (drawn on its device, then moved), so runs are reproducible.
    """
    check_config(config, len(schedule.alphas_cumprod))
    timestep = sample_timestep(config, generator).to(latents.device)
    noise = draw_noise(latents, generator)
    with torch.no_grad():
        clean = latents.detach()
        noisy = schedule.add_noise(clean, noise.to(clean.dtype), timestep)
        noise_uncond, noise_cond = predict_both(predict_noise, noisy, timestep, prompt)
        noise_pred = guided_noise(noise_uncond, noise_cond, guidance_scale)
        gradient = sds_gradient(noise_pred, noise, sds_weight(schedule.alphas_cumprod, timestep, config.weighting))
    loss = sds_surrogate(latents.float(), gradient)
    return SDSStep(loss=loss, timestep=timestep, noise=noise, noise_pred=noise_pred, gradient=gradient)
