"""Encoder gradients on a subset of frames: which frames get them, how they are drawn, what it costs."""

from __future__ import annotations

import json

import pytest
import torch

import livesketch
from livesketch.bench.flops import count
from livesketch.bench.random_prior import random_prior
from livesketch.errors import AnimationError
from livesketch.optim.animate import animate
from livesketch.optim.config import AnimateConfig
from livesketch.optim.recipes import RECIPES
from livesketch.prior.architecture import build_component
from livesketch.prior.base import PromptEmbedding
from livesketch.prior.latents import choose_grad_frames, encode_latents


@pytest.fixture(scope="module")
def vae():
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        return build_component("tiny", "vae").requires_grad_(False)  # frozen, as the prior keeps it


@pytest.fixture(scope="module")
def prior():
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        return random_prior("tiny", device="cpu", dtype=torch.float32, frames=6, chunk_size=2)


def _images(frames: int = 6, size: int = 64) -> torch.Tensor:
    return torch.rand(frames, 3, size, size, generator=torch.Generator().manual_seed(1)) * 2 - 1


def _encode(vae, images, grad_frames, weights):
    images = images.clone().requires_grad_(True)
    latents = encode_latents(
        vae,
        images,
        chunk_size=2,
        checkpointed=False,
        generator=torch.Generator().manual_seed(7),
        grad_frames=grad_frames,
    )
    (latents * weights).sum().backward()
    return latents.detach(), images.grad


def test_only_the_chosen_frames_encoder_path_gets_a_gradient(vae):
    images = _images()
    weights = torch.randn(6, 4, 8, 8, generator=torch.Generator().manual_seed(2))
    calls = []  # (frames, gradients recorded) of every encoder call
    hook = vae.encoder.register_forward_hook(lambda m, i, o: calls.append((i[0].shape[0], torch.is_grad_enabled())))
    try:
        full, full_grad = _encode(vae, images, None, weights)
        calls.clear()
        subset, subset_grad = _encode(vae, images, torch.tensor([1, 4]), weights)
    finally:
        hook.remove()
    # the UNet sees the same latents, in frame order (the posterior noise too: one draw after reordering)
    torch.testing.assert_close(subset, full, rtol=1e-5, atol=1e-6)
    per_frame = subset_grad.abs().flatten(1).sum(1)
    assert (per_frame[[1, 4]] > 0).all() and (per_frame[[0, 2, 3, 5]] == 0).all()
    torch.testing.assert_close(subset_grad[[1, 4]], full_grad[[1, 4]], rtol=1e-4, atol=1e-6)
    # two frames encoded with gradients (one chunk), four without (two chunks of two)
    assert sorted(calls) == [(2, False), (2, False), (2, True)]


def test_the_encoder_parameters_see_only_the_chosen_frames(vae):
    """The encoder's own gradient (as if it were trained) is the chosen frames' part of the full one."""
    images = _images()
    weights = torch.randn(6, 4, 8, 8, generator=torch.Generator().manual_seed(3))
    conv = vae.encoder.conv_in.weight
    chosen_only = weights.clone()
    chosen_only[[1, 2, 4, 5]] = 0  # the full path's gradient from frames 0 and 3 alone

    def conv_grad(grad_frames, w):
        conv.requires_grad_(True)
        try:
            _encode(vae, images, grad_frames, w)
            return conv.grad.clone()
        finally:
            conv.grad = None
            conv.requires_grad_(False)

    subset = conv_grad(torch.tensor([0, 3]), weights)
    assert subset.abs().sum() > 0
    torch.testing.assert_close(subset, conv_grad(None, chosen_only), rtol=1e-4, atol=1e-6)
    assert not torch.allclose(subset, conv_grad(None, weights), rtol=1e-3, atol=1e-5)


def test_the_choice_is_k_distinct_frames_varying_per_step_and_reproducible():
    gen = torch.Generator().manual_seed(5)
    draws = [choose_grad_frames(8, 3, gen) for _ in range(10)]
    for d in draws:
        assert d.shape == (3,) and len(set(d.tolist())) == 3 and 0 <= int(d.min()) and int(d.max()) < 8
    assert len({tuple(d.tolist()) for d in draws}) > 1  # a new choice each step
    again = torch.Generator().manual_seed(5)
    assert all(torch.equal(d, choose_grad_frames(8, 3, again)) for d in draws)  # the same seed, the same choices


def test_k_of_at_least_the_frame_count_draws_nothing():
    gen = torch.Generator().manual_seed(5)
    state = gen.get_state()
    assert choose_grad_frames(8, None, gen) is None and choose_grad_frames(8, 8, gen) is None
    assert choose_grad_frames(8, 12, gen) is None
    assert torch.equal(gen.get_state(), state)


def _sds(prior, grad_frames, seed=11):
    frames = torch.rand(6, 3, 64, 64, generator=torch.Generator().manual_seed(4)).requires_grad_(True)
    cond = torch.randn(1, 77, prior.unet.config.cross_attention_dim, generator=torch.Generator().manual_seed(9))
    prompt = PromptEmbedding(cond=cond, uncond=torch.zeros_like(cond))
    gen = torch.Generator().manual_seed(seed)
    with prior.encoder_gradients(grad_frames):
        step = prior.sds_step(frames, prompt, 7.5, gen)
    step.loss.backward()
    return step, frames.grad


def test_k_at_least_the_frame_count_is_the_full_path_exactly(prior):
    full, full_grad = _sds(prior, None)
    for k in (6, 9):
        same, same_grad = _sds(prior, k)
        assert torch.equal(same.loss, full.loss) and torch.equal(same.timestep, full.timestep)
        assert torch.equal(same_grad, full_grad)


def test_the_prior_differentiates_k_frames_a_step_chosen_afresh_from_its_generator(prior):
    chosen = []
    for seed in (11, 12, 13, 14, 15):
        step, grad = _sds(prior, 2, seed)
        frames = set((grad.abs().flatten(1).sum(1) > 0).nonzero().flatten().tolist())
        assert len(frames) == 2
        chosen.append(frames)
        again_step, again = _sds(prior, 2, seed)
        assert torch.equal(again, grad) and torch.equal(again_step.loss, step.loss)  # reproducible from the seed
    assert len({tuple(sorted(c)) for c in chosen}) > 1
    assert prior.grad_frames is None  # the run's setting is undone after it


class RecordingPrior:
    """Pulls every pixel to grey; records the encoder-gradient setting seen at each SDS call."""

    name = "recording"
    resolution = (32, 32)

    def __init__(self) -> None:
        self.grad_frames: int | None = None
        self.seen: list[int | None] = []

    def encode_prompt(self, prompt: str, negative_prompt: str = "") -> PromptEmbedding:
        return PromptEmbedding(cond=torch.ones(1), uncond=torch.zeros(1))

    def sds_loss(self, frames, prompt, guidance_scale, generator=None):
        self.seen.append(self.grad_frames)
        return (frames - 0.5).pow(2).mean()

    def encoder_gradients(self, frames):
        from contextlib import contextmanager

        @contextmanager
        def scope():
            previous, self.grad_frames = self.grad_frames, frames
            try:
                yield
            finally:
                self.grad_frames = previous

        return scope()


def test_the_run_passes_its_setting_to_the_prior_and_records_it(tmp_path):
    sketch = livesketch.Sketch.from_strokes([[(8, 8), (12, 20), (20, 12), (24, 24)]], width=2.0, canvas=32)
    prior = RecordingPrior()
    config = AnimateConfig(frames=3, size=32, device="cpu", augment=False, steps=2, encoder_grad_frames=2)
    animation = animate(sketch, "x", prior=prior, config=config, out_dir=tmp_path)
    assert prior.seen == [2] * 4 and prior.grad_frames is None
    assert animation.info["config"]["encoder_grad_frames"] == 2
    assert json.loads((tmp_path / "run.json").read_text())["config"]["encoder_grad_frames"] == 2


def test_the_setting_defaults_to_the_recipes_and_is_validated(monkeypatch):
    assert AnimateConfig().encoder_grad_frames == RECIPES["paper"].encoder_grad_frames
    assert AnimateConfig(recipe="fast").encoder_grad_frames == RECIPES["fast"].encoder_grad_frames
    assert AnimateConfig(encoder_grad_frames=3).encoder_grad_frames == 3
    for bad in (0, -1, 2.5, True, "4", 10**6):
        with pytest.raises(AnimationError, match="encoder_grad_frames"):
            AnimateConfig(encoder_grad_frames=bad).validate()


def test_the_flags_reach_the_settings():
    from livesketch.bench.follow import overrides
    from livesketch.cli import build_parser

    parser = build_parser()
    assert overrides(parser.parse_args(["bench", "follow", "--encoder-grad-frames", "2"]))["encoder_grad_frames"] == 2
    assert "encoder_grad_frames" not in overrides(parser.parse_args(["bench", "follow"]))
    args = parser.parse_args(["animate", "a.svg", "-o", "out", "--prompt", "p", "--encoder-grad-frames", "3"])
    assert args.encoder_grad_frames == 3


def test_bench_flops_counts_the_encoder_backward_for_k_frames_only():
    full = count("tiny", frames=4, size=64, recipe="fast", encoder_grad_frames=4)
    one = count("tiny", frames=4, size=64, recipe="fast", encoder_grad_frames=1)
    assert full["encoder_grad_frames"] == 4 and one["encoder_grad_frames"] == 1
    assert one["per_step_tflop"]["encode"] == full["per_step_tflop"]["encode"]  # every frame is still encoded
    assert one["backward_parts_tflop"]["encode"] == pytest.approx(full["backward_parts_tflop"]["encode"] / 4, rel=0.02)
    assert one["peak_gb"] < full["peak_gb"]


@pytest.mark.timeout(900)  # two meta-device counts of the full model: ~30 s of CPU, more on a loaded box
def test_four_frames_with_encoder_gradients_meet_both_goals_at_once():
    """The issue's goals at 24 frames, 256 px, fp16 (ModelScope's configs), with 4D-fy's k = 4."""
    paper = count(recipe="paper", checkpointing="off", encoder_grad_frames=4)
    assert paper["animation_pflop"] <= 56 and paper["peak_gb"] <= 6
    fast = count(recipe="fast", checkpointing="on", encoder_grad_frames=4)
    assert fast["animation_pflop"] <= 10 and fast["peak_gb"] <= 4


def test_auto_checkpointing_weighs_only_the_frames_with_gradients(monkeypatch):
    from livesketch.prior import diffusers_prior
    from livesketch.prior.memory import saved_bytes_per_frame

    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        auto = random_prior("tiny", device="cpu", dtype=torch.float32, frames=6, checkpointing="auto")
    per_frame = saved_bytes_per_frame(auto.vae, auto.resolution, torch.float32)
    # free memory for three frames' activations (at half of it): six must be recomputed, two need not
    monkeypatch.setattr(diffusers_prior, "free_bytes", lambda device: 2 * 3 * per_frame)
    assert auto.checkpointed
    with auto.encoder_gradients(2):
        assert not auto.checkpointed
    assert auto.checkpointed
