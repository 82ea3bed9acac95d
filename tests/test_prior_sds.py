"""SDS math checked against a point-mass prior whose noise prediction is exact, so the answer is known.

For a data distribution concentrated at a target c, the exact noise prediction is
eps_hat = (x_t - sqrt(ab) c) / sqrt(1 - ab). SDS on latents z then has gradient
w(t) (eps_hat - eps) = w(t) sqrt(ab / (1 - ab)) (z - c): descending it moves z straight to c.
"""

from __future__ import annotations

import pytest
import torch
from diffusers import DDIMScheduler

from livesketch.prior import Prior, PromptEmbedding, SDSConfig
from livesketch.prior.architecture import component_config
from livesketch.prior.sds import (
    check_config,
    guided_noise,
    sample_timestep,
    score_distillation,
    sds_gradient,
    sds_surrogate,
    sds_weight,
)

SHAPE = (1, 4, 3, 6, 5)  # (B, C, F, h, w)


@pytest.fixture(scope="module")
def scheduler() -> DDIMScheduler:
    return DDIMScheduler.from_config(component_config("modelscope", "scheduler"))


def point_mass(targets: dict[float, torch.Tensor], schedule: DDIMScheduler):
    """A denoiser that knows the answer: prompt code k (the embedding's value) -> target targets[k]."""

    def predict(noisy: torch.Tensor, t: torch.Tensor, embeddings: torch.Tensor) -> torch.Tensor:
        assert not torch.is_grad_enabled(), "the denoiser must run without gradients"
        ab = schedule.alphas_cumprod[t].reshape(-1, 1, 1, 1, 1)
        centre = torch.stack([targets[float(e.flatten()[0])] for e in embeddings])
        return (noisy - ab.sqrt() * centre) / (1 - ab).sqrt()

    return predict


def codes(cond: float, uncond: float) -> PromptEmbedding:
    return PromptEmbedding(cond=torch.full((1, 2, 3), cond), uncond=torch.full((1, 2, 3), uncond))


class PointMassPrior:
    """A ``Prior`` on frames whose 'VAE' is z = 2x - 1, with a point mass at target frames."""

    name = "point-mass"

    def __init__(self, target_frames: torch.Tensor, schedule: DDIMScheduler, config: SDSConfig) -> None:
        self.resolution = tuple(target_frames.shape[-2:])
        self.schedule = schedule
        self.config = config
        target = self._latents(target_frames)[0]
        self.predict = point_mass({1.0: target, 0.0: torch.zeros_like(target)}, schedule)

    @staticmethod
    def _latents(frames: torch.Tensor) -> torch.Tensor:
        return (frames * 2 - 1).permute(1, 0, 2, 3).unsqueeze(0)

    def encode_prompt(self, prompt: str, negative_prompt: str = "") -> PromptEmbedding:
        return codes(1.0, 0.0)

    def sds_loss(self, frames, prompt, guidance_scale, generator=None):
        latents = self._latents(frames)
        return score_distillation(
            latents, self.predict, prompt, guidance_scale, self.schedule, self.config, generator
        ).loss


def test_point_mass_prior_is_a_prior(scheduler):
    assert isinstance(PointMassPrior(torch.rand(2, 3, 4, 4), scheduler, SDSConfig()), Prior)


def test_gradient_is_weighted_noise_residual_by_hand(scheduler):
    gen = torch.Generator().manual_seed(1)
    target = torch.randn(SHAPE[1:], generator=gen)
    latents = torch.randn(SHAPE, generator=gen, requires_grad=True)
    step = score_distillation(
        latents, point_mass({1.0: target, 0.0: target}, scheduler), codes(1.0, 0.0), 7.5, scheduler, SDSConfig(), gen
    )
    step.loss.backward()

    t = int(step.timestep)
    ab = float(scheduler.alphas_cumprod[t])
    noisy = ab**0.5 * latents.detach() + (1 - ab) ** 0.5 * step.noise
    eps_hat = (noisy - ab**0.5 * target) / (1 - ab) ** 0.5
    by_hand = (1 - ab) * (eps_hat - step.noise)
    torch.testing.assert_close(step.gradient, by_hand, rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(latents.grad, by_hand, rtol=1e-4, atol=1e-5)
    # the closed form: the noise cancels, only the distance to the target remains
    closed = (1 - ab) * (ab / (1 - ab)) ** 0.5 * (latents.detach() - target)
    torch.testing.assert_close(latents.grad, closed, rtol=1e-3, atol=1e-4)


def test_guidance_formula(scheduler):
    gen = torch.Generator().manual_seed(2)
    cond_target, uncond_target = torch.randn(2, *SHAPE[1:], generator=gen)
    predict = point_mass({1.0: cond_target, 0.0: uncond_target}, scheduler)
    latents = torch.randn(SHAPE, generator=gen)
    g = 12.0
    step = score_distillation(latents, predict, codes(1.0, 0.0), g, scheduler, SDSConfig(), gen)

    t = step.timestep
    noisy = scheduler.add_noise(latents, step.noise, t)
    with torch.no_grad():
        eps_c = predict(noisy, t, torch.full((1, 2, 3), 1.0))
        eps_u = predict(noisy, t, torch.full((1, 2, 3), 0.0))
    torch.testing.assert_close(step.noise_pred, eps_u + g * (eps_c - eps_u), rtol=1e-4, atol=1e-4)
    torch.testing.assert_close(guided_noise(eps_u, eps_c, g), eps_u + g * (eps_c - eps_u))
    assert not torch.allclose(step.noise_pred, eps_c)  # guidance changed something
    # guidance 1 is the conditional prediction alone
    torch.testing.assert_close(guided_noise(eps_u, eps_c, 1.0), eps_c)


def test_timestep_range_is_uniform_half_open():
    config = SDSConfig(t_min=10, t_max=14)
    gen = torch.Generator().manual_seed(3)
    draws = torch.cat([sample_timestep(config, gen) for _ in range(2000)])
    assert draws.min() == 10 and draws.max() == 13
    counts = torch.bincount(draws - 10, minlength=4).float()
    assert (counts / 2000 - 0.25).abs().max() < 0.05
    default = torch.cat([sample_timestep(SDSConfig(), gen) for _ in range(500)])
    assert default.min() >= 50 and default.max() < 950


def test_score_distillation_uses_the_configured_range(scheduler):
    latents = torch.randn(SHAPE)
    predict = point_mass({1.0: torch.zeros(SHAPE[1:]), 0.0: torch.zeros(SHAPE[1:])}, scheduler)
    for seed in range(5):
        step = score_distillation(
            latents,
            predict,
            codes(1.0, 0.0),
            5.0,
            scheduler,
            SDSConfig(t_min=700, t_max=702),
            torch.Generator().manual_seed(seed),
        )
        assert int(step.timestep) in (700, 701)


def test_weightings(scheduler):
    t = torch.tensor([50, 500, 949])
    torch.testing.assert_close(sds_weight(scheduler.alphas_cumprod, t, "1-alpha_bar"), 1 - scheduler.alphas_cumprod[t])
    assert torch.equal(sds_weight(scheduler.alphas_cumprod, t, "uniform"), torch.ones(3))
    # w grows with t: later (noisier) timesteps weigh more
    w = sds_weight(scheduler.alphas_cumprod, t, "1-alpha_bar")
    assert w[0] < w[1] < w[2]
    noise_pred, noise = torch.randn(2, 3, 4, 5, 6, 7)
    torch.testing.assert_close(sds_gradient(noise_pred, noise, w), w.reshape(3, 1, 1, 1, 1) * (noise_pred - noise))


def test_surrogate_gradient_is_the_given_gradient():
    latents = torch.randn(2, 3, 4, requires_grad=True)
    gradient = torch.randn(2, 3, 4)
    sds_surrogate(latents, gradient).backward()
    torch.testing.assert_close(latents.grad, gradient)


@pytest.mark.parametrize(
    "config", [SDSConfig(t_min=100, t_max=100), SDSConfig(t_min=-1), SDSConfig(t_max=1001), SDSConfig(weighting="sqrt")]
)
def test_bad_configs_are_refused(config):
    with pytest.raises(ValueError):
        check_config(config, 1000)


def test_sds_steps_move_free_latents_to_the_target(scheduler):
    gen = torch.Generator().manual_seed(4)
    target = torch.randn(SHAPE[1:], generator=gen)
    latents = torch.randn(SHAPE, generator=gen, requires_grad=True)
    predict = point_mass({1.0: target, 0.0: torch.zeros_like(target)}, scheduler)
    distances = [float((latents.detach() - target).norm())]
    for _ in range(40):
        latents.grad = None
        score_distillation(latents, predict, codes(1.0, 0.0), 1.0, scheduler, SDSConfig(), gen).loss.backward()
        with torch.no_grad():
            latents -= 1.0 * latents.grad
        distances.append(float((latents.detach() - target).norm()))
    assert all(b < a for a, b in zip(distances, distances[1:]))
    assert distances[-1] < 0.01 * distances[0]


def test_sds_steps_move_free_frames_to_the_target(scheduler):
    gen = torch.Generator().manual_seed(5)
    target = torch.rand(3, 3, 8, 8, generator=gen)
    frames = torch.rand(3, 3, 8, 8, generator=gen, requires_grad=True)
    prior = PointMassPrior(target, scheduler, SDSConfig())
    embedding = prior.encode_prompt("anything")
    start = float((frames.detach() - target).abs().mean())
    for _ in range(40):
        frames.grad = None
        prior.sds_loss(frames, embedding, 1.0, gen).backward()
        with torch.no_grad():
            frames -= 0.25 * frames.grad
    end = float((frames.detach() - target).abs().mean())
    assert end < 0.02 * start


def test_guidance_extrapolates_past_the_conditional_target(scheduler):
    """With guidance g, the effective target is c_u + g (c_c - c_u): SDS follows the guided score."""
    gen = torch.Generator().manual_seed(6)
    cond_target = torch.randn(SHAPE[1:], generator=gen)
    uncond_target = torch.zeros(SHAPE[1:])
    latents = torch.zeros(SHAPE, requires_grad=True)
    predict = point_mass({1.0: cond_target, 0.0: uncond_target}, scheduler)
    for _ in range(60):
        latents.grad = None
        score_distillation(latents, predict, codes(1.0, 0.0), 3.0, scheduler, SDSConfig(), gen).loss.backward()
        with torch.no_grad():
            latents -= latents.grad
    torch.testing.assert_close(latents.detach()[0], 3.0 * cond_target, rtol=1e-2, atol=1e-2)
