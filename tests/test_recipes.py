"""Recipes drive the animator's passes; progress callbacks build previews only when asked."""

from __future__ import annotations

import pytest
import torch

import livesketch
from livesketch.errors import AnimationError
from livesketch.optim import loop, passes
from livesketch.optim.animate import animate
from livesketch.optim.config import AnimateConfig
from livesketch.optim.recipes import RECIPES
from livesketch.prior.base import PromptEmbedding


class CountingPrior:
    """Pulls every pixel towards grey; records the guidance of every SDS call."""

    name = "counting"
    resolution = (32, 32)

    def __init__(self) -> None:
        self.guidance: list[float] = []

    def encode_prompt(self, prompt: str, negative_prompt: str = "") -> PromptEmbedding:
        return PromptEmbedding(cond=torch.ones(1), uncond=torch.zeros(1))

    def sds_loss(self, frames, prompt, guidance_scale, generator=None):
        self.guidance.append(guidance_scale)
        return (frames - 0.5).pow(2).mean()


@pytest.fixture(scope="module")
def sketch():
    return livesketch.Sketch.from_strokes([[(8, 8), (12, 20), (20, 12), (24, 24)]], width=2.0, canvas=32)


def _config(**kw) -> AnimateConfig:
    return AnimateConfig(**{"frames": 2, "size": 32, "device": "cpu", "augment": False, "checkpoint_every": 1000, **kw})


def test_recipes_set_steps_and_reject_unknown_names():
    assert AnimateConfig(recipe="fast").steps == RECIPES["fast"].steps == 400 and AnimateConfig().steps == 1000
    assert RECIPES["paper"].evaluations == 2000 and RECIPES["fast"].evaluations == 400
    with pytest.raises(AnimationError, match="unknown recipe"):
        AnimateConfig(recipe="slow")


@pytest.mark.parametrize(
    "recipe, losses, guidance", [("paper", {"local", "global"}, [30.0, 40.0] * 3), ("fast", {"joint"}, [30.0] * 3)]
)
def test_a_recipe_sets_the_passes_of_each_step(sketch, recipe, losses, guidance):
    prior = CountingPrior()
    anim = animate(sketch, "x", prior=prior, config=_config(recipe=recipe, steps=3))
    assert set(anim.info["loss"]) == losses and prior.guidance == guidance
    assert all(len(v) == 3 for v in anim.info["loss"].values())


def test_fast_steps_the_global_path_too(sketch):
    """The joint pass updates every parameter: the global heads move as well as the local ones."""
    field_ = passes.build_field(sketch, _config(recipe="fast"))
    groups = passes.field_groups(field_, 1e-3, 1e-3)["joint"]
    stepped = [id(p) for ps, _ in groups for p in ps]
    assert sorted(stepped) == sorted(id(p) for p in field_.parameters())  # each once, none left out


def test_progress_builds_the_animation_only_when_read(sketch, monkeypatch):
    built = []
    original = loop.Run.animation

    def counting(self, cancelled):
        built.append(cancelled)
        return original(self, cancelled)

    monkeypatch.setattr(loop.Run, "animation", counting)
    seen = []
    animate(
        sketch,
        "x",
        prior=CountingPrior(),
        config=_config(recipe="fast", steps=4, preview_every=1),
        callback=lambda p: seen.append(p.step),
    )
    assert seen == [1, 2, 3, 4] and len(built) == 1  # only the final result was built
    got = []
    animate(
        sketch,
        "x",
        prior=CountingPrior(),
        config=_config(recipe="fast", steps=2, preview_every=1),
        callback=lambda p: got.append(p.animation),
    )
    assert len(got) == 2 and got[0].frames.shape == (2, 4, 2)
