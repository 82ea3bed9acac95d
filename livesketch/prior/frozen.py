"""What the priors of frozen pretrained networks share, whatever their family (``FrozenPrior``).

``DiffusersPrior`` (TextToVideoSD, epsilon SDS) and ``WanPrior`` (Wan 2.1, flow-matching SDS)
differ in their networks, their latents and their SDS; the rest of the ``Prior`` interface is the
same: a prompt pair embedded once and cached, the text encoder loaded for that and freed straight
after (it is not needed for SDS), the frames checked before they are encoded, the encode timed on a
step clock while one is open, and ``sds_loss`` as the loss of ``sds_step``.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Callable, Iterator
from typing import Any

import torch

from livesketch.errors import PriorError
from livesketch.prior.base import PromptEmbedding
from livesketch.prior.prompts import read_prompt


class FrozenPrior:
    """The family-independent part of a prior of frozen networks (a base class).

    A subclass has ``device`` and ``dtype``, and implements ``_embed`` (its text encoder's hidden
    states for a list of prompts) and ``sds_step`` (its family's SDS on rendered frames, whose
    result has a ``loss``).
    """

    #: tokens of a prompt the text encoder reads; None: the tokenizer's ``model_max_length``
    text_tokens: int | None = None

    def __init__(self, name: str, num_frames: int, text_encoder: Callable[[], tuple[Any, Any]] | None) -> None:
        """``text_encoder`` loads (tokenizer, encoder) on demand; None: prompts cannot be embedded."""
        self.name = name
        self.num_frames = num_frames
        self._clock: Any = None  # a StepClock while clocked() is open
        self._load_text_encoder = text_encoder
        self._prompts: dict[tuple[str, str], PromptEmbedding] = {}

    def _embed(self, tokenizer, text_encoder, prompts: list[str]) -> torch.Tensor:
        """(len(prompts), L, D) hidden states of ``prompts`` (the encoder already on ``device``)."""
        raise NotImplementedError

    def encode_prompt(self, prompt: str, negative_prompt: str = "") -> PromptEmbedding:
        """Embed the prompt and the negative (empty by default) prompt; cached per pair.

        The text encoder is loaded for this and freed afterwards: it is not needed for SDS.
        """
        key = (prompt, negative_prompt)
        if key not in self._prompts:
            if self._load_text_encoder is None:
                raise PriorError(f"prior {self.name} was built without a text encoder; pass a PromptEmbedding instead")
            tokenizer, text_encoder = self._load_text_encoder()
            with torch.no_grad():
                hidden = self._embed(tokenizer, text_encoder.to(self.device), [negative_prompt, prompt]).to(self.dtype)
            del text_encoder
            gc.collect()
            if self.device.type == "cuda":
                torch.cuda.empty_cache()
            self._prompts[key] = PromptEmbedding(
                cond=hidden[1:2], uncond=hidden[0:1], read=read_prompt(tokenizer, prompt, self.text_tokens)
            )
        return self._prompts[key]

    def _check_frames(self, frames: torch.Tensor) -> None:
        """PriorError unless ``frames`` is (num_frames, 3, H, W)."""
        if frames.dim() != 4 or frames.shape[1] != 3:
            raise PriorError(f"frames must be (F, 3, H, W), got {tuple(frames.shape)}; render RGB frames")
        if frames.shape[0] != self.num_frames:
            raise PriorError(
                f"prior {self.name} was loaded for {self.num_frames} frames but got {frames.shape[0]}; "
                "load it with num_frames matching the animation"
            )

    def _timed_encode(self) -> contextlib.AbstractContextManager:
        """The clock's ``encode`` part while ``clocked`` is open, else nothing."""
        return self._clock.part("encode") if self._clock is not None else contextlib.nullcontext()

    @contextlib.contextmanager
    def clocked(self, clock: Any) -> Iterator[None]:
        """Time the VAE encode as ``encode`` on ``clock`` (a :class:`livesketch.optim.timing.StepClock`)
        while the block runs, so a profiled run tells the encoder from the denoiser."""
        self._clock = clock
        try:
            yield
        finally:
            self._clock = None

    def sds_loss(
        self,
        frames: torch.Tensor,
        prompt: PromptEmbedding,
        guidance_scale: float,
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        """A scalar whose gradient w.r.t. ``frames`` is the family's SDS gradient (through the VAE encoder)."""
        return self.sds_step(frames, prompt, guidance_scale, generator).loss
