"""Flow-matching SDS: each formula against a known answer, diffusers' own scheduler, and a
point-mass velocity whose SDS must lead latents straight to the target.

For data concentrated at a target c, the exact velocity at z_s is v = (z_s - c) / s (z_s =
(1 - s) c + s e gives e - c = (z_s - c) / s). Flow SDS on free latents z then has gradient
w(s) (v - (e - z)) = w(s) (z - c) / s: descending it moves z to c, with no noise left in it.
"""

from __future__ import annotations

import pytest
import torch
from diffusers import FlowMatchEulerDiscreteScheduler

from livesketch.prior import PromptEmbedding
from livesketch.prior.base import FlowSDSConfig
from livesketch.prior.flow_sds import (
    check_flow_config,
    flow_score_distillation,
    flow_sds_gradient,
    flow_weight,
    guided_velocity,
    implied_noise,
    model_timestep,
    noisy_latents,
    sample_sigma,
    shift_sigma,
    velocity_target,
)

SHAPE = (1, 4, 3, 6, 5)  # (B, C, T, h, w)


def randn(seed: int, shape=SHAPE) -> torch.Tensor:
    return torch.randn(shape, generator=torch.Generator().manual_seed(seed))


def test_noisy_latents_are_the_straight_path_and_match_diffusers_scale_noise():
    z, e = torch.full(SHAPE, 2.0), torch.full(SHAPE, -1.0)
    assert torch.allclose(noisy_latents(z, e, torch.tensor([0.25])), torch.full(SHAPE, 0.75 * 2.0 - 0.25))
    scheduler = FlowMatchEulerDiscreteScheduler(shift=3.0)
    scheduler.set_timesteps(10)
    z, e = randn(0), randn(1)
    for index in (0, 4, 9):
        t, sigma = scheduler.timesteps[index : index + 1], scheduler.sigmas[index : index + 1]
        ours = noisy_latents(z, e, sigma)
        torch.testing.assert_close(ours, scheduler.scale_noise(z, t, e))
        # diffusers' flow schedulers give the network sigma * num_train_timesteps, as we do
        torch.testing.assert_close(model_timestep(sigma), t.float())


def test_model_timestep_is_a_thousand_times_the_level():
    assert model_timestep(torch.tensor([0.25])).item() == pytest.approx(250.0)
    assert model_timestep(torch.tensor([1.0])).item() == pytest.approx(1000.0)


def test_the_velocity_target_points_from_the_latents_to_the_noise():
    z, e = torch.tensor([1.0, 0.0]), torch.tensor([0.0, 3.0])
    assert torch.equal(velocity_target(z, e), torch.tensor([-1.0, 3.0]))
    # moving along it from z for the whole level range lands on the noise
    assert torch.equal(z + velocity_target(z, e), e)


def test_guidance_combines_unconditional_and_conditional():
    u, c = torch.tensor([1.0]), torch.tensor([3.0])
    assert guided_velocity(u, c, 1.0).item() == 3.0
    assert guided_velocity(u, c, 0.0).item() == 1.0
    assert guided_velocity(u, c, 7.5).item() == 1.0 + 7.5 * 2.0


def test_weightings_have_their_known_values():
    half = torch.tensor([0.5])
    assert flow_weight(half, "1-alpha_bar").item() == pytest.approx(0.25)  # (1 - s) (1 - alpha_bar), ab = 1/2
    assert flow_weight(half, "1-s").item() == pytest.approx(0.5)
    assert flow_weight(half, "uniform").item() == 1.0
    s = torch.tensor([0.2])
    assert flow_weight(s, "1-alpha_bar").item() == pytest.approx(0.8 * 0.04 / (0.64 + 0.04))
    with pytest.raises(ValueError, match="unknown flow SDS weighting"):
        flow_weight(half, "1-alpha")


def test_the_gradient_is_the_guided_minus_the_true_velocity_weighted():
    z, e, v = randn(0), randn(1), randn(2)
    weight = torch.tensor([0.3])
    torch.testing.assert_close(flow_sds_gradient(v, z, e, weight), 0.3 * (v - (e - z)))
    assert flow_sds_gradient(e - z, z, e, weight).abs().max() == 0  # the exact velocity: nothing to learn


def test_epsilon_and_flow_sds_differ_by_one_minus_s():
    """e_hat - e = (1 - s) (v_hat - (e - z)) for any velocity: epsilon SDS is flow SDS with (1 - s) w."""
    z, e, v = randn(0), randn(1), randn(2)
    for level in (0.1, 0.5, 0.9):
        s = torch.tensor([level])
        e_hat = implied_noise(noisy_latents(z, e, s), s, v)
        torch.testing.assert_close(e_hat - e, (1 - level) * (v - (e - z)), rtol=1e-5, atol=1e-5)
    s = torch.tensor([0.4])
    torch.testing.assert_close(implied_noise(noisy_latents(z, e, s), s, e - z), e)


def test_the_shift_matches_diffusers_and_keeps_the_ends():
    u = torch.linspace(0, 1, 11)
    assert torch.allclose(shift_sigma(u, 1.0), u)
    assert shift_sigma(torch.tensor([0.5]), 3.0).item() == pytest.approx(0.75)
    assert shift_sigma(torch.tensor([0.0, 1.0]), 5.0).tolist() == [0.0, 1.0]
    # the training sigmas of diffusers' flow scheduler, shifted and not
    shifted, plain = FlowMatchEulerDiscreteScheduler(shift=3.0).sigmas, FlowMatchEulerDiscreteScheduler().sigmas
    torch.testing.assert_close(shift_sigma(plain, 3.0), shifted)


def test_levels_are_drawn_in_the_shifted_range():
    config = FlowSDSConfig(s_min=0.2, s_max=0.6, shift=3.0)
    gen = torch.Generator().manual_seed(0)
    draws = torch.cat([sample_sigma(config, gen) for _ in range(200)])
    low, high = shift_sigma(torch.tensor(0.2), 3.0), shift_sigma(torch.tensor(0.6), 3.0)
    assert draws.min() >= low and draws.max() < high
    assert draws.min() < low + 0.05 and draws.max() > high - 0.05


@pytest.mark.parametrize(
    "config",
    [
        FlowSDSConfig(s_min=0.5, s_max=0.5),
        FlowSDSConfig(s_max=1.2),
        FlowSDSConfig(shift=0.0),
        FlowSDSConfig(weighting="x"),
    ],
)
def test_unusable_configs_are_refused(config):
    with pytest.raises(ValueError):
        check_flow_config(config)


def codes(cond: float, uncond: float) -> PromptEmbedding:
    return PromptEmbedding(cond=torch.full((1, 2, 3), cond), uncond=torch.full((1, 2, 3), uncond))


def test_one_evaluation_guides_weights_and_hands_the_gradient_to_autograd():
    """A velocity that tells the two prompts apart: the unconditional half must get A, the
    conditional half B, the timestep must be 1000 s, and autograd must receive w (v_hat - (e - z))."""
    seen = {}
    a, b = randn(5), randn(6)

    def predict(noisy, timesteps, embeddings):
        assert not torch.is_grad_enabled()
        seen["timesteps"] = timesteps.clone()
        return torch.cat([a if float(e.flatten()[0]) == 0.0 else b for e in embeddings])

    latents = randn(3).requires_grad_(True)
    config = FlowSDSConfig(weighting="1-s")
    step = flow_score_distillation(latents, predict, codes(1.0, 0.0), 4.0, config, torch.Generator().manual_seed(9))
    assert seen["timesteps"].shape == (2,)
    torch.testing.assert_close(seen["timesteps"], (1000 * step.sigma).expand(2))
    torch.testing.assert_close(step.velocity, a + 4.0 * (b - a))
    expected = (1 - step.sigma) * (step.velocity - (step.noise - latents.detach()))
    torch.testing.assert_close(step.gradient, expected)
    step.loss.backward()
    torch.testing.assert_close(latents.grad, expected)


def point_mass_velocity(target: torch.Tensor):
    """The exact velocity of data at ``target``: (z_s - c) / s, for any prompt."""

    def predict(noisy, timesteps, embeddings):
        s = (timesteps / 1000).reshape(-1, 1, 1, 1, 1)
        return (noisy - target) / s

    return predict


def test_flow_sds_steps_lead_free_latents_to_the_target():
    target = randn(1)
    latents = torch.zeros(SHAPE, requires_grad=True)
    optimiser = torch.optim.SGD([latents], lr=0.5)
    gen = torch.Generator().manual_seed(0)
    config = FlowSDSConfig(weighting="uniform", s_min=0.3, s_max=0.9, shift=1.0)
    for _ in range(60):
        optimiser.zero_grad()
        flow_score_distillation(latents, point_mass_velocity(target), codes(1.0, 0.0), 1.0, config, gen).loss.backward()
        optimiser.step()
    assert (latents.detach() - target).abs().max() < 1e-3
