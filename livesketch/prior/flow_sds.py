"""Flow-matching score distillation (the Wan family), as pure functions of tensors.

Flow matching noises clean latents z along a straight line: for a noise level s in [0, 1] and
e ~ N(0, I), z_s = (1 - s) z + s e (diffusers' ``FlowMatchEulerDiscreteScheduler.scale_noise``).
The network predicts the velocity dz_s/ds = e - z, and takes the level as timestep 1000 s
(diffusers' flow schedulers' ``timesteps = sigmas * num_train_timesteps``). Classifier-free
guidance combines its unconditional and conditional velocities as v_hat = v_u + g (v_c - v_u).
The SDS gradient on z is

    w(s) (v_hat - (e - z)),

the guided velocity minus the velocity that would lead back to exactly this z (rectified-flow SDS,
whose loss is w(s) ||v_hat - (e - z)||^2 / 2 with v_hat held fixed). The network is never
differentiated: it runs once on the batch [unconditional, conditional] (``sds.predict_both``, as in
epsilon SDS), and the gradient reaches z through the same surrogate (``sds.sds_surrogate``).

Relation to epsilon SDS. The noise the velocity implies is e_hat = z_s + (1 - s) v_hat, so

    e_hat - e = (1 - s) (v_hat - (e - z)):

epsilon SDS with weight w_eps is flow SDS with w(s) = (1 - s) w_eps. Dividing z_s by
sqrt((1 - s)^2 + s^2) gives the variance-preserving form with alpha_bar(s) = (1 - s)^2 /
((1 - s)^2 + s^2) and the same e, so the paper's w_eps = 1 - alpha_bar becomes the weighting
``1-alpha_bar``: w(s) = (1 - s) s^2 / ((1 - s)^2 + s^2).

Noise levels. u ~ U[s_min, s_max) is shifted as the flow schedulers shift their sigmas,
s = shift u / (1 + (shift - 1) u), which keeps 0 and 1 fixed and, for shift > 1, moves the draws
towards noise (:class:`livesketch.prior.base.FlowSDSConfig` has the defaults and why).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch

from livesketch.prior.base import FlowSDSConfig, PromptEmbedding
from livesketch.prior.sds import draw_noise, predict_both, sds_surrogate

FLOW_WEIGHTINGS = ("1-alpha_bar", "1-s", "uniform")
#: the flow schedulers' num_train_timesteps: the network's timestep is this times s
TIMESTEPS = 1000
#: the largest flow shift accepted (Wan's README goes up to 12 for sampling)
MAX_SHIFT = 100.0

#: (noisy latents (B, C, F, h, w), timesteps (B,) = 1000 s, text embeddings (B, L, D)) -> velocity
VelocityPredictor = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]


@dataclass
class FlowSDSStep:
    """One flow-SDS evaluation: the surrogate loss and what went into its gradient."""

    #: scalar whose gradient w.r.t. the latents is ``gradient``
    loss: torch.Tensor
    #: the noise level s drawn, shape (1,), float32
    sigma: torch.Tensor
    #: the network's timestep 1000 s, shape (1,)
    timestep: torch.Tensor
    #: the noise added, shaped like the latents (float32)
    noise: torch.Tensor
    #: guided velocity v_hat (float32)
    velocity: torch.Tensor
    #: w(s) (v_hat - (e - z)) (float32)
    gradient: torch.Tensor


def check_flow_config(config: FlowSDSConfig) -> None:
    """Raise ValueError unless the level range, shift and weighting are usable."""
    if not 0.0 <= config.s_min < config.s_max <= 1.0:
        raise ValueError(f"flow SDS levels need 0 <= s_min < s_max <= 1, got [{config.s_min}, {config.s_max})")
    if not 0.0 < config.shift <= MAX_SHIFT:
        raise ValueError(f"flow SDS shift must be in (0, {MAX_SHIFT:g}], got {config.shift}")
    if config.weighting not in FLOW_WEIGHTINGS:
        raise ValueError(f"unknown flow SDS weighting {config.weighting!r}; choose one of {', '.join(FLOW_WEIGHTINGS)}")


def shift_sigma(u: torch.Tensor, shift: float) -> torch.Tensor:
    """The flow shift: s = shift u / (1 + (shift - 1) u)."""
    return shift * u / (1.0 + (shift - 1.0) * u)


def sample_sigma(config: FlowSDSConfig, generator: torch.Generator | None = None) -> torch.Tensor:
    """One noise level: u ~ U[s_min, s_max) shifted, shape (1,), float32 on the generator's device."""
    device = generator.device if generator is not None else "cpu"
    u = config.s_min + (config.s_max - config.s_min) * torch.rand((1,), generator=generator, device=device)
    return shift_sigma(u, config.shift)


def noisy_latents(latents: torch.Tensor, noise: torch.Tensor, sigma: torch.Tensor) -> torch.Tensor:
    """z_s = (1 - s) z + s e; ``sigma`` (B,) broadcasts over each sample."""
    s = sigma.reshape(-1, *([1] * (latents.dim() - 1))).to(latents.dtype)
    return (1.0 - s) * latents + s * noise


def model_timestep(sigma: torch.Tensor) -> torch.Tensor:
    """The timestep the transformer takes for level s: 1000 s."""
    return TIMESTEPS * sigma


def guided_velocity(velocity_uncond: torch.Tensor, velocity_cond: torch.Tensor, guidance_scale: float) -> torch.Tensor:
    """Classifier-free guidance: v_u + g (v_c - v_u)."""
    return velocity_uncond + guidance_scale * (velocity_cond - velocity_uncond)


def velocity_target(latents: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
    """The velocity of the straight path from z to e: e - z (the flow objective's target)."""
    return noise - latents


def flow_weight(sigma: torch.Tensor, weighting: str) -> torch.Tensor:
    """w(s) as float32: ``1-alpha_bar`` (1 - s) s^2 / ((1 - s)^2 + s^2), ``1-s`` or ``uniform`` 1."""
    s = sigma.float()
    if weighting == "1-alpha_bar":
        return (1.0 - s) * s.square() / ((1.0 - s).square() + s.square())
    if weighting == "1-s":
        return 1.0 - s
    if weighting == "uniform":
        return torch.ones_like(s)
    raise ValueError(f"unknown flow SDS weighting {weighting!r}; choose one of {', '.join(FLOW_WEIGHTINGS)}")


def flow_sds_gradient(
    velocity: torch.Tensor, latents: torch.Tensor, noise: torch.Tensor, weight: torch.Tensor
) -> torch.Tensor:
    """The flow-SDS gradient w(s) (v_hat - (e - z)); ``weight`` broadcasts over the batch dimension."""
    w = weight.reshape(-1, *([1] * (latents.dim() - 1)))
    return w * (velocity - velocity_target(latents, noise))


def implied_noise(noisy: torch.Tensor, sigma: torch.Tensor, velocity: torch.Tensor) -> torch.Tensor:
    """The noise a velocity implies: e_hat = z_s + (1 - s) v (so e_hat - e = (1 - s)(v - (e - z)))."""
    s = sigma.reshape(-1, *([1] * (noisy.dim() - 1)))
    return noisy + (1.0 - s) * velocity


def flow_score_distillation(
    latents: torch.Tensor,
    predict_velocity: VelocityPredictor,
    prompt: PromptEmbedding,
    guidance_scale: float,
    config: FlowSDSConfig = FlowSDSConfig(),
    generator: torch.Generator | None = None,
) -> FlowSDSStep:
    """One flow-SDS evaluation on ``latents`` (B, C, F, h, w); one level shared by all frames.

    The network runs once on the batch [unconditional, conditional] without gradients. Level and
    noise come from ``generator`` (drawn on its device, then moved), so runs are reproducible.
    """
    check_flow_config(config)
    sigma = sample_sigma(config, generator).to(latents.device)
    noise = draw_noise(latents, generator)
    with torch.no_grad():
        clean = latents.detach().float()
        noisy = noisy_latents(clean, noise, sigma)
        timestep = model_timestep(sigma)
        velocity_uncond, velocity_cond = predict_both(predict_velocity, noisy, timestep, prompt)
        velocity = guided_velocity(velocity_uncond, velocity_cond, guidance_scale)
        gradient = flow_sds_gradient(velocity, clean, noise, flow_weight(sigma, config.weighting))
    loss = sds_surrogate(latents.float(), gradient)
    return FlowSDSStep(loss=loss, sigma=sigma, timestep=timestep, noise=noise, velocity=velocity, gradient=gradient)
