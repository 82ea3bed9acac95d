"""Frames to latents: letterbox resize, chunked + checkpointed VAE encoding, gradients into frames."""

from __future__ import annotations

import pytest
import torch

from livesketch.prior.architecture import build_component
from livesketch.prior.frames import fit_frames
from livesketch.prior.latents import encode_latents


@pytest.fixture(scope="module")
def vae():
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        return build_component("tiny", "vae")


def _encode_twice(vae, chunk_size: int, checkpointed: bool, images: torch.Tensor, weights: torch.Tensor):
    images = images.clone().requires_grad_(True)
    latents = encode_latents(
        vae, images, chunk_size=chunk_size, checkpointed=checkpointed, generator=torch.Generator().manual_seed(7)
    )
    (latents * weights).sum().backward()
    return latents.detach(), images.grad


def test_chunked_checkpointed_encoding_equals_plain(vae):
    gen = torch.Generator().manual_seed(1)
    images = torch.rand(5, 3, 64, 64, generator=gen) * 2 - 1
    weights = torch.randn(5, 4, 8, 8, generator=gen)
    calls = []
    hook = vae.encoder.register_forward_hook(lambda *_: calls.append(1))
    try:
        plain, plain_grad = _encode_twice(vae, 5, False, images, weights)
        plain_calls = len(calls)
        chunked, chunked_grad = _encode_twice(vae, 2, True, images, weights)
    finally:
        hook.remove()
    assert plain.shape == (5, 4, 8, 8)
    torch.testing.assert_close(chunked, plain, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(chunked_grad, plain_grad, rtol=1e-4, atol=1e-6)
    assert plain_grad.abs().sum() > 0
    # one encoder pass for the plain run; chunks of 2, 2, 1, each run again in the backward pass
    assert plain_calls == 1
    assert len(calls) - plain_calls == 6


def test_encoding_scales_by_the_vae_factor(vae):
    images = torch.rand(2, 3, 64, 64) * 2 - 1
    with torch.no_grad():
        mean = vae.encode(images).latent_dist.mean
        std = vae.encode(images).latent_dist.std
        latents = encode_latents(vae, images, generator=torch.Generator().manual_seed(0))
    noise = (latents / vae.config.scaling_factor - mean) / std
    # a posterior sample: mean + std * N(0, 1), times the scaling factor
    assert abs(float(noise.mean())) < 0.2 and abs(float(noise.std()) - 1) < 0.2


def test_chunk_size_must_be_positive(vae):
    with pytest.raises(ValueError):
        encode_latents(vae, torch.zeros(1, 3, 64, 64), chunk_size=0)


def test_fit_frames_keeps_native_size_untouched():
    frames = torch.rand(2, 3, 16, 16)
    assert fit_frames(frames, (16, 16)) is frames


def test_fit_frames_letterboxes_a_square_onto_a_wide_canvas_in_white():
    """ZeroScope: a square render becomes a centred 320x320 picture on a white 576x320 canvas."""
    frames = torch.rand(2, 3, 64, 64, requires_grad=True)
    out = fit_frames(frames, (320, 576))
    assert out.shape == (2, 3, 320, 576)
    left = (576 - 320) // 2
    assert torch.equal(out[..., :left], torch.ones_like(out[..., :left]))
    assert torch.equal(out[..., left + 320 :], torch.ones_like(out[..., left + 320 :]))
    middle = out[..., left : left + 320]
    expected = torch.nn.functional.interpolate(frames, size=(320, 320), mode="bilinear", align_corners=False)
    torch.testing.assert_close(middle, expected)
    out.sum().backward()
    assert frames.grad.abs().min() > 0  # every input pixel reaches the letterboxed frame


def test_fit_frames_shrinks_with_antialiasing():
    frames = torch.zeros(1, 3, 64, 64)
    frames[..., ::4, :] = 1.0  # a thin line every 4 px: a quarter grey when shrunk 4x properly
    out = fit_frames(frames, (16, 16))
    assert out.shape == (1, 3, 16, 16)
    # plain bilinear would sample between the lines and see nothing (0); the border rows renormalise
    inner = out[..., 1:-1, :]
    torch.testing.assert_close(inner, torch.full_like(inner, 0.25), atol=0.03, rtol=0)


def test_fit_frames_tall_target_pads_top_and_bottom():
    out = fit_frames(torch.zeros(1, 3, 10, 10), (14, 10))
    assert torch.equal(out[..., :2, :], torch.ones(1, 3, 2, 10))
    assert torch.equal(out[..., 12:, :], torch.ones(1, 3, 2, 10))
    assert torch.equal(out[..., 2:12, :], torch.zeros(1, 3, 10, 10))
