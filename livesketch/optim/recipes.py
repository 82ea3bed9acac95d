"""Optimisation recipes: how many SDS evaluations a step makes, what each one steps, how many steps.

A recipe is data (:class:`Recipe`), chosen by name with ``--recipe`` / ``AnimateConfig(recipe=...)``.
Its cost is almost entirely SDS evaluations (one VAE encode with gradients, one UNet call on the
[unconditional, conditional] batch, one backward through the encoder), so the recipes differ in how
many evaluations an animation makes (``livesketch bench flops`` counts them):

``paper`` (the authors' loop): 1000 steps of two passes. Pass ``local`` scores with guidance
``guidance_local`` (30) and steps the shared + local parameters; pass ``global`` draws its own
augmentation, timestep and noise, scores with ``guidance_global`` (40) and steps the shared + global
parameters. 2000 evaluations.

``fast``: 400 steps of one shared pass. One evaluation (guidance ``guidance_local``: the local
offsets carry most of the motion) gives the gradient of every parameter, and one Adam steps them
all (the shared and local parameters at the local learning rate, the global ones at the global
rate: the same groups ``fit`` uses). 400 evaluations, a fifth of the paper's, while each parameter
still gets 400 updates (the paper's global parameters get 1000, its local ones 1000). 400 rather
than 500 keeps it under a quarter of ``paper``'s FLOPs even when the encoder must be
checkpointed (34.4 TFLOP per evaluation). Its encoder runs two frames at a time
(``encoder_chunk``), which bounds the checkpointed encode's activations to two frames'.

``encoder_grad_frames`` k: each evaluation back-propagates through the VAE encoder for k random
frames of the F only and encodes the others without gradients (4D-fy's trick,
:mod:`livesketch.prior.latents`); None: every frame. The backward pass then costs the encoder's for
k frames and keeps k frames' activations, so the encoder need not be checkpointed to fit.

Whether ``fast`` follows prompts as well as ``paper`` is measured with the toy prior's
``livesketch bench follow``; switching is this config change only.
"""

from __future__ import annotations

from dataclasses import dataclass

from livesketch.checks import shown
from livesketch.errors import AnimationError


@dataclass(frozen=True)
class PassPlan:
    """One SDS evaluation within a step.

    Attributes:
        name: label in the loss curve and the parameter groups it steps (``local``: shared +
            local, ``global``: shared + global, ``joint``: everything, one optimiser).
        guidance: which config guidance it scores with (``local`` -> ``guidance_local``,
            ``global`` -> ``guidance_global``).
    """

    name: str
    guidance: str


@dataclass(frozen=True)
class Recipe:
    """Steps, passes per step and encoder chunking of an animation run."""

    name: str
    steps: int
    passes: tuple[PassPlan, ...]
    #: frames per VAE-encoder chunk when animate loads the prior itself
    encoder_chunk: int = 4
    #: frames of each evaluation that get encoder gradients (None: all)
    encoder_grad_frames: int | None = None

    @property
    def evaluations(self) -> int:
        """SDS evaluations of a whole animation."""
        return self.steps * len(self.passes)


RECIPES: dict[str, Recipe] = {
    "paper": Recipe(
        "paper", steps=1000, passes=(PassPlan("local", "local"), PassPlan("global", "global")), encoder_chunk=4
    ),
    "fast": Recipe("fast", steps=400, passes=(PassPlan("joint", "local"),), encoder_chunk=1),
}


def get_recipe(name: str) -> Recipe:
    """The recipe called ``name``; AnimationError (one line) for an unknown one."""
    if not isinstance(name, str) or name not in RECIPES:  # a list or dict would not even hash
        raise AnimationError(f"unknown recipe {shown(name)}; choose one of {', '.join(RECIPES)}")
    return RECIPES[name]
