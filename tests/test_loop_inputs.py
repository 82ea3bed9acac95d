"""What the optimisation loop hands its loss: warped frames when augmenting (API and CLI), a prior
generator that follows the seed, and fit's coarse-to-fine weights.

A recording prior keeps every batch of frames and the first numbers it draws from its generator;
its loss is zero, so the field stays at its start (the still sketch: the heads start at zero) and
the unwarped frames are simply the still sketch's render.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import torch
from conftest import FIGURE

import livesketch
from livesketch.cli import main
from livesketch.optim.animate import animate
from livesketch.optim.config import AnimateConfig
from livesketch.optim.fit import FitConfig, fit
from livesketch.prior.base import PromptEmbedding
from livesketch.raster import Rasterizer

SIZE = 32
FRAMES = 4


class RecordingPrior:
    """A prior that scores nothing: it records the frames it is shown and draws from its generator."""

    name = "recording"
    resolution = (SIZE, SIZE)

    def __init__(self) -> None:
        self.frames: list[torch.Tensor] = []
        self.draws: list[torch.Tensor] = []

    def encode_prompt(self, prompt: str, negative_prompt: str = "") -> PromptEmbedding:
        return PromptEmbedding(cond=torch.ones(1, 1, 1), uncond=torch.zeros(1, 1, 1))

    def sds_loss(self, frames, prompt, guidance_scale, generator=None):
        self.frames.append(frames.detach().clone())
        self.draws.append(torch.rand(4, generator=generator))
        return frames.sum() * 0.0


@pytest.fixture(scope="module")
def sketch():
    return livesketch.load_svg(FIGURE)


@pytest.fixture(scope="module")
def still(sketch):
    """The unwarped render of the still sketch, every frame."""
    points = torch.as_tensor(sketch.points, dtype=torch.float32).expand(FRAMES, -1, -1)
    return Rasterizer(sketch, size=SIZE)(points).detach()


def config(**kw) -> AnimateConfig:
    return AnimateConfig(**{"steps": 2, "frames": FRAMES, "size": SIZE, "device": "cpu", "seed": 3, **kw})


def assert_warped(seen: list[torch.Tensor], still: torch.Tensor) -> None:
    assert len(seen) == 4  # two passes per step
    for frames in seen:
        assert (frames - still).abs().max() > 0.2  # moved ink: the frames were resampled
        assert torch.equal(frames, frames[:1].expand_as(frames))  # one warp for every frame of the video
    assert not torch.equal(seen[0], seen[1])  # a new warp per pass


def test_the_api_scores_warped_frames_by_default_and_plain_ones_when_asked(sketch, still):
    prior = RecordingPrior()
    animate(sketch, "m", prior=prior, config=config())
    assert_warped(prior.frames, still)
    plain = RecordingPrior()
    animate(sketch, "m", prior=plain, config=config(augment=False))
    assert all(torch.allclose(f, still, atol=1e-6) for f in plain.frames)


def test_the_cli_scores_warped_frames(sketch, still, tmp_path, monkeypatch):
    prior = RecordingPrior()
    monkeypatch.setattr("livesketch.prior.load_prior", lambda name, **kw: prior)
    args = ["animate", str(FIGURE), "--prompt", "m", "-o", str(tmp_path / "out"), "--prior", "recording"]
    assert main(args + ["--steps", "2", "--frames", str(FRAMES), "--size", str(SIZE), "--device", "cpu"]) == 0
    assert_warped(prior.frames, still)


def test_the_priors_noise_follows_the_seed(sketch):
    def first_draws(seed: int) -> torch.Tensor:
        prior = RecordingPrior()
        animate(sketch, "m", prior=prior, config=config(steps=1, seed=seed, augment=False))
        return torch.stack(prior.draws)

    a, b, c = first_draws(3), first_draws(3), first_draws(4)
    assert torch.equal(a, b) and not torch.equal(a, c)
    assert not torch.equal(a[0], a[1])  # one generator, advancing pass to pass


def test_fit_decays_the_coarse_levels_to_nothing(sketch, monkeypatch):
    # the module's promise: coarse levels weighted (1 - s / steps) ** 2 at step s, the finest always 1
    weights: list[float] = []
    module = importlib.import_module("livesketch.optim.fit")  # the package's ``fit`` attribute is the function
    original = module.pyramid_loss

    def recording(frames, target, levels, coarse_weight):
        weights.append(coarse_weight)
        return original(frames, target, levels, coarse_weight)

    monkeypatch.setattr(module, "pyramid_loss", recording)
    reference = np.full((2, SIZE, SIZE, 3), 255, dtype=np.uint8)
    fit(sketch, reference, config=FitConfig(steps=5, frames=2, size=SIZE, device="cpu"))
    assert weights == pytest.approx([1.0, 0.64, 0.36, 0.16, 0.04])
