"""The interface the optimiser needs from a text-to-video prior, independent of diffusers.

A prior turns rendered frames into a score-distillation loss: a scalar whose gradient with respect
to the frames is the SDS gradient. Anything that implements :class:`Prior` can drive the animator
(a diffusers checkpoint, a test prior with a known answer, a future video model).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import torch

from livesketch.prior.prompts import PromptRead


@dataclass(frozen=True)
class SDSConfig:
    """Score-distillation settings.

    Attributes:
        t_min: smallest diffusion timestep drawn (inclusive), of the scheduler's 1000.
        t_max: largest diffusion timestep drawn (exclusive).
        weighting: ``"1-alpha_bar"`` (the paper's w(t) = 1 - alpha_bar_t) or ``"uniform"``.
    """

    t_min: int = 50
    t_max: int = 950
    weighting: str = "1-alpha_bar"


@dataclass(frozen=True)
class FlowSDSConfig:
    """Flow-matching score-distillation settings (the Wan family; ``flow_sds.py`` has the math).

    Attributes:
        s_min, s_max: range [s_min, s_max) the noise level u is drawn from uniformly, before the
            shift; 0 is clean, 1 pure noise.
        shift: the flow shift applied to u, s = shift u / (1 + (shift - 1) u) (1: none).
        weighting: w(s): ``"1-alpha_bar"`` (the paper's epsilon-SDS weight carried over),
            ``"1-s"`` (epsilon SDS with uniform weight) or ``"uniform"`` (w = 1, rectified-flow SDS's).

    Defaults: u in [0.02, 0.98) keeps away from the two ends, where the noisy latents are the clean
    ones or pure noise and the gradient says nothing the other draws do not; shift 3 is the flow
    shift of the scheduler Wan 2.1 1.3B ships for 480p, so the levels are drawn with the density
    its sampler spends steps on; ``1-alpha_bar`` makes the gradient on the latents exactly the
    paper's epsilon SDS at the equivalent noise level, so the learning rates tuned for it carry
    over.
    """

    s_min: float = 0.02
    s_max: float = 0.98
    shift: float = 3.0
    weighting: str = "1-alpha_bar"


@dataclass
class PromptEmbedding:
    """A prompt encoded once: conditional and unconditional (empty or negative) embeddings, and
    how much of the prompt the encoder read (None when the prior cannot tell)."""

    cond: torch.Tensor
    uncond: torch.Tensor
    read: PromptRead | None = None


@runtime_checkable
class Prior(Protocol):
    """What the animator calls on a text-to-video prior."""

    #: name or path the prior was loaded from, recorded in run.json
    name: str
    #: (height, width) the frames are scored at
    resolution: tuple[int, int]

    def encode_prompt(self, prompt: str, negative_prompt: str = "") -> PromptEmbedding:
        """Encode a prompt (and its negative) once, for every later SDS step."""
        ...

    def sds_loss(
        self,
        frames: torch.Tensor,
        prompt: PromptEmbedding,
        guidance_scale: float,
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        """A scalar whose gradient w.r.t. ``frames`` (F, 3, H, W) in [0, 1] is the SDS gradient."""
        ...


def stack_prompts(prompts: list[PromptEmbedding]) -> PromptEmbedding:
    """One embedding of a batch: sample ``b`` conditioned on ``prompts[b]`` (the SDS denoiser then
    runs the whole batch, each sample with its own text, in one call)."""
    return PromptEmbedding(
        cond=torch.cat([p.cond for p in prompts]), uncond=torch.cat([p.uncond for p in prompts]), read=None
    )


def batched_sds_loss(
    prior: Any,
    clips: torch.Tensor,
    prompts: list[PromptEmbedding],
    guidance_scale: float,
    weights: list[float],
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """``sum_b weights[b] * SDS(clips[b], prompts[b])`` for clips (B, F, 3, H, W): a scene's views.

    A prior with ``sds_loss_batch`` scores every clip in one denoiser call (one timestep for all);
    any other prior is called once per clip. For one clip of weight 1 both equal ``sds_loss``.
    """
    batch = getattr(prior, "sds_loss_batch", None)
    if callable(batch):
        return batch(clips, prompts, guidance_scale, weights, generator=generator)
    losses = [w * prior.sds_loss(c, p, guidance_scale, generator=generator) for c, p, w in zip(clips, prompts, weights)]
    return torch.stack(losses).sum()


def encoder_gradients(prior: Any, frames: int | None) -> contextlib.AbstractContextManager:
    """``prior.encoder_gradients(frames)`` (encoder gradients for ``frames`` frames of each
    evaluation) when the prior encodes frames itself; nothing for a prior without an encoder."""
    accept = getattr(prior, "encoder_gradients", None)
    return accept(frames) if callable(accept) else contextlib.nullcontext()
