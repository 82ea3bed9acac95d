"""The text-to-video prior backed by diffusers' Wan 2.1 components (implements ``Prior``).

Frames -> native resolution (letterboxed on white) -> 2x - 1 -> padded to 4k + 1 frames and encoded
by the causal VAE with gradients, normalised per channel (:mod:`livesketch.prior.wan_latents`) ->
flow-matching SDS with the frozen transformer (:mod:`livesketch.prior.flow_sds`). The umT5 text
encoder (11 GB in bf16 for the real model) is loaded only to embed a prompt and its empty
negative, once per pair, and freed straight after, so a run's memory is the transformer, the VAE
encoder and activations; the VAE's decoder is dropped (SDS never decodes). Prompt embeddings are
made as diffusers' ``WanPipeline`` makes them: 512 tokens with the attention mask, the hidden
states past each prompt's length set to zero. ``load_prior`` (loading.py) builds one from a
checkpoint.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

import torch

from livesketch.errors import PriorError
from livesketch.prior.base import FlowSDSConfig, PromptEmbedding
from livesketch.prior.flow_sds import FlowSDSStep, check_flow_config, flow_score_distillation
from livesketch.prior.frames import fit_frames
from livesketch.prior.frozen import FrozenPrior
from livesketch.prior.memory import free_bytes, meta_twin, saved_activation_bytes, should_checkpoint
from livesketch.prior.wan_latents import causal_frame_count, encode_video, pad_frames, posterior_mean

#: tokens of a prompt the text encoder reads (WanPipeline's max_sequence_length)
TEXT_TOKENS = 512

TextEncoderLoader = Callable[[], tuple[Any, Any]]


def prompt_embeddings(tokenizer, text_encoder, prompts: list[str], length: int, device: torch.device) -> torch.Tensor:
    """(len(prompts), length, D) umT5 hidden states as WanPipeline computes them: padded to
    ``length`` with the attention mask, every position past a prompt's tokens zero."""
    tokens = tokenizer(
        prompts,
        padding="max_length",
        max_length=length,
        truncation=True,
        add_special_tokens=True,
        return_attention_mask=True,
        return_tensors="pt",
    )
    mask = tokens.attention_mask.to(device)
    hidden = text_encoder(tokens.input_ids.to(device), mask).last_hidden_state
    return hidden * mask.unsqueeze(-1).to(hidden.dtype)


class WanPrior(FrozenPrior):
    """A frozen Wan transformer + causal VAE encoder scoring rendered frames with flow-matching SDS."""

    #: the family whose recommended settings apply to it (``recommended.py``), whatever its name
    family = "wan"

    def __init__(
        self,
        *,
        name: str,
        transformer,
        vae,
        text_encoder: TextEncoderLoader | None,
        resolution: tuple[int, int],
        num_frames: int = 17,
        sds: FlowSDSConfig = FlowSDSConfig(),
        checkpointing: str = "auto",
        text_tokens: int = TEXT_TOKENS,
    ) -> None:
        """Wrap loaded components; ``text_encoder`` loads (tokenizer, encoder) on demand.

        ``checkpointing``: ``on``/``off`` forces recomputing the VAE encode in the backward pass;
        ``auto`` decides at the first encode from the measured activation size of the padded clip
        and the free memory (:mod:`livesketch.prior.memory`).
        """
        check_flow_config(sds)
        should_checkpoint(checkpointing, 0, 0)  # rejects an unknown policy now
        super().__init__(name, num_frames, text_encoder)
        self.transformer = transformer.eval().requires_grad_(False)
        self.vae = vae.eval().requires_grad_(False)
        vae.decoder = vae.post_quant_conv = None  # SDS never decodes
        self.resolution = resolution
        self.sds = sds
        self.checkpointing = checkpointing
        self.text_tokens = text_tokens
        self._checkpointed: bool | None = None

    @property
    def device(self) -> torch.device:
        """Where the transformer and VAE live."""
        return self.transformer.device

    @property
    def dtype(self) -> torch.dtype:
        """The transformer/VAE compute dtype."""
        return self.transformer.dtype

    @property
    def scored_frames(self) -> int:
        """Frames the VAE sees per evaluation: ``num_frames`` padded to 4k + 1."""
        return causal_frame_count(self.num_frames)

    def _embed(self, tokenizer, text_encoder, prompts: list[str]) -> torch.Tensor:
        """umT5's hidden states (len(prompts), text_tokens, D), as WanPipeline makes them."""
        return prompt_embeddings(tokenizer, text_encoder, prompts, self.text_tokens, self.device)

    @property
    def checkpointed(self) -> bool:
        """Whether the VAE encode is recomputed in the backward pass (``auto`` decided once)."""
        if self._checkpointed is None:
            if self.checkpointing == "auto":
                video = torch.zeros(
                    (1, 3, self.scored_frames, *self.resolution), device="meta", dtype=self.dtype, requires_grad=True
                )
                kept = saved_activation_bytes(meta_twin(self.vae, self.dtype), lambda t: posterior_mean(t, video))
                self._checkpointed = should_checkpoint("auto", kept, free_bytes(self.device))
            else:
                self._checkpointed = should_checkpoint(self.checkpointing, 0, 0)
        return self._checkpointed

    @contextlib.contextmanager
    def encoder_gradients(self, frames: int | None) -> Iterator[None]:
        """Every frame gets encoder gradients: the causal VAE's frames depend on the ones before
        them, so encoding some without gradients is not offered (PriorError for fewer frames)."""
        if frames is not None and frames < self.num_frames:
            raise PriorError(
                f"prior {self.name} encodes frames causally and cannot give encoder gradients to {frames} of "
                f"{self.num_frames} frames; leave encoder_grad_frames unset for Wan priors"
            )
        yield

    def encode_frames(self, frames: torch.Tensor) -> torch.Tensor:
        """Normalised latents (1, C, T, h, w) of frames (F, 3, H, W) in [0, 1], differentiable
        w.r.t. ``frames``; T = 1 + (F' - 1) / 4 for the padded count F'."""
        images = fit_frames(frames.to(self.device), self.resolution) * 2.0 - 1.0
        video = pad_frames(images.to(self.dtype)).permute(1, 0, 2, 3).unsqueeze(0)
        return encode_video(self.vae, video, checkpointed=self.checkpointed)

    def predict_velocity(self, noisy: torch.Tensor, timesteps: torch.Tensor, embeddings: torch.Tensor) -> torch.Tensor:
        """The transformer's velocity for (B, C, T, h, w) noisy latents at timesteps 1000 s (kept in
        float32, as WanPipeline passes them: bfloat16 would round 747.3 to 748)."""
        return self.transformer(
            noisy.to(self.dtype), timesteps.float(), encoder_hidden_states=embeddings.to(self.dtype)
        ).sample

    def sds_step(
        self,
        frames: torch.Tensor,
        prompt: PromptEmbedding,
        guidance_scale: float,
        generator: torch.Generator | None = None,
    ) -> FlowSDSStep:
        """One flow-SDS evaluation on rendered frames, with everything that went into it."""
        self._check_frames(frames)
        with self._timed_encode():
            latents = self.encode_frames(frames)
        return flow_score_distillation(latents, self.predict_velocity, prompt, guidance_scale, self.sds, generator)

    def summary(self) -> dict:
        """Name, family, resolution, frames, device, dtype and parameter counts (JSON-ready)."""
        return {
            "name": self.name,
            "family": self.family,
            "resolution": list(self.resolution),
            "num_frames": self.num_frames,
            "scored_frames": self.scored_frames,
            "device": str(self.device),
            "dtype": str(self.dtype).removeprefix("torch."),
            "encoder": type(self.vae).__name__,
            "checkpointing": self.checkpointing,
            "parameters": {
                "transformer": sum(p.numel() for p in self.transformer.parameters()),
                "vae": sum(p.numel() for p in self.vae.parameters()),
            },
        }
