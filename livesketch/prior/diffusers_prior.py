"""The text-to-video prior backed by diffusers TextToVideoSD components (ModelScope, ZeroScope...).

Frames -> native resolution -> 2x-1 -> encode (the VAE, or TAESD; chunked, checkpointed when memory
asks for it, with gradients) -> SDS with the frozen UNet. The text encoder is loaded only to encode
a prompt and freed straight after; the VAE's decoder is dropped (SDS never decodes). With
``grad_frames`` k the encoder records gradients for k random frames of each evaluation only
(:mod:`livesketch.prior.latents`), drawn from the evaluation's generator. On CUDA the
encoder runs channels-last (cuDNN's fastest layout for fp16/bf16 convolutions) and
``torch.backends.cudnn.benchmark`` is switched on: every step has the same shapes, so the
convolution algorithms are searched once. ``load_prior`` (loading.py) builds one from a checkpoint.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

import torch
from diffusers import AutoencoderKL, AutoencoderTiny, DDIMScheduler, UNet3DConditionModel
from diffusers.models.attention_processor import AttnProcessor2_0
from transformers import CLIPTextModel, CLIPTokenizer

from livesketch.errors import PriorError
from livesketch.prior.base import PromptEmbedding, SDSConfig, stack_prompts
from livesketch.prior.frames import fit_frames
from livesketch.prior.frozen import FrozenPrior
from livesketch.prior.latents import choose_grad_frames, encode_latents
from livesketch.prior.memory import free_bytes, saved_bytes_per_frame, should_checkpoint
from livesketch.prior.sds import SDSStep, check_config, score_distillation

TextEncoderLoader = Callable[[], tuple[CLIPTokenizer, CLIPTextModel]]


def prompt_embeddings(
    tokenizer: CLIPTokenizer, text_encoder: CLIPTextModel, prompts: list[str], device: torch.device
) -> torch.Tensor:
    """(len(prompts), 77, D) CLIP last hidden states as TextToVideoSDPipeline computes them: each
    prompt padded to the tokenizer's ``model_max_length``."""
    tokens = tokenizer(
        prompts,
        padding="max_length",
        max_length=tokenizer.model_max_length,
        truncation=True,
        return_tensors="pt",
    )
    return text_encoder(tokens.input_ids.to(device))[0]


class DiffusersPrior(FrozenPrior):
    """A frozen TextToVideoSD UNet + VAE scoring rendered frames with SDS (implements ``Prior``)."""

    def __init__(
        self,
        *,
        name: str,
        unet: UNet3DConditionModel,
        vae: AutoencoderKL | AutoencoderTiny,
        scheduler: DDIMScheduler,
        text_encoder: TextEncoderLoader | None,
        resolution: tuple[int, int],
        num_frames: int = 24,
        sds: SDSConfig = SDSConfig(),
        chunk_size: int = 4,
        checkpointing: str = "auto",
        grad_frames: int | None = None,
    ) -> None:
        """Wrap loaded components; ``text_encoder`` loads (tokenizer, encoder) on demand.

        ``checkpointing``: ``on``/``off`` forces recomputing the encoder in the backward pass;
        ``auto`` decides at the first encode from the measured activation size of the frames that
        keep gradients and the free memory (:mod:`livesketch.prior.memory`). ``grad_frames``: how
        many frames of an evaluation get encoder gradients (None: all; ``encoder_gradients``
        changes it for a run).
        """
        check_config(sds, scheduler.config.num_train_timesteps)
        super().__init__(name, num_frames, text_encoder)
        self.unet = unet.eval().requires_grad_(False)
        self.vae = vae.eval().requires_grad_(False)
        self.scheduler = scheduler
        self.resolution = resolution
        self.sds = sds
        self.chunk_size = chunk_size
        should_checkpoint(checkpointing, 0, 0)  # rejects an unknown policy now
        self.checkpointing = checkpointing
        self.grad_frames = grad_frames
        self._checkpointed: dict[int, bool] = {}  # auto's decision per number of frames with gradients
        if isinstance(vae, AutoencoderKL):
            vae.decoder = vae.post_quant_conv = None  # 49M parameters SDS never uses
        if self.device.type == "cuda":
            torch.backends.cudnn.benchmark = True
            self.vae.to(memory_format=torch.channels_last)
        for model in (self.unet, self.vae):
            if hasattr(model, "set_attn_processor"):  # TAESD has no attention
                model.set_attn_processor(AttnProcessor2_0())

    @property
    def device(self) -> torch.device:
        """Where the UNet and VAE live."""
        return self.unet.device

    @property
    def dtype(self) -> torch.dtype:
        """The UNet/VAE compute dtype."""
        return self.unet.dtype

    def _embed(self, tokenizer: CLIPTokenizer, text_encoder: CLIPTextModel, prompts: list[str]) -> torch.Tensor:
        """CLIP's last hidden states (len(prompts), 77, D), as the pipeline makes them."""
        return prompt_embeddings(tokenizer, text_encoder, prompts, self.device)

    @property
    def checkpointed(self) -> bool:
        """Whether the encoder is recomputed in the backward pass (``auto`` decided here, once per
        number of frames with encoder gradients)."""
        frames = min(self.grad_frames or self.num_frames, self.num_frames)
        if frames not in self._checkpointed:
            if self.checkpointing == "auto":
                kept = saved_bytes_per_frame(self.vae, self.resolution, self.dtype) * frames
                self._checkpointed[frames] = should_checkpoint("auto", kept, free_bytes(self.device))
            else:
                self._checkpointed[frames] = should_checkpoint(self.checkpointing, 0, 0)
        return self._checkpointed[frames]

    @contextlib.contextmanager
    def encoder_gradients(self, frames: int | None) -> Iterator[None]:
        """Give ``frames`` frames of each evaluation encoder gradients (None: all) while the block
        runs (a run's setting on a prior loaded once for many runs)."""
        previous, self.grad_frames = self.grad_frames, frames
        try:
            yield
        finally:
            self.grad_frames = previous

    def encode_frames(self, frames: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """Latents (1, C, F, h, w) of frames (F, 3, H, W) in [0, 1], differentiable w.r.t. ``frames``."""
        images = fit_frames(frames.to(self.device), self.resolution) * 2.0 - 1.0
        images = images.to(self.dtype)
        if self.device.type == "cuda":
            images = images.contiguous(memory_format=torch.channels_last)
        latents = encode_latents(
            self.vae,
            images,
            chunk_size=self.chunk_size,
            checkpointed=self.checkpointed,
            generator=generator,
            grad_frames=choose_grad_frames(images.shape[0], self.grad_frames, generator),
        )
        return latents.permute(1, 0, 2, 3).unsqueeze(0)

    def predict_noise(self, noisy: torch.Tensor, timesteps: torch.Tensor, embeddings: torch.Tensor) -> torch.Tensor:
        """The UNet's noise prediction for (B, C, F, h, w) noisy latents.

        When memory is short (the encoder is checkpointed) the batch runs one sample at a time:
        the same FLOPs, half the UNet's transient activations (about 1 GB of its 2 GB at 24
        frames in fp16).
        """
        noisy, embeddings = noisy.to(self.dtype), embeddings.to(self.dtype)
        if not self.checkpointed:
            return self.unet(noisy, timesteps, encoder_hidden_states=embeddings).sample
        parts = zip(noisy.split(1), timesteps.split(1), embeddings.split(1))
        return torch.cat([self.unet(x, t, encoder_hidden_states=e).sample for x, t, e in parts])

    def sds_step(
        self,
        frames: torch.Tensor,
        prompt: PromptEmbedding,
        guidance_scale: float,
        generator: torch.Generator | None = None,
    ) -> SDSStep:
        """One SDS evaluation on rendered frames, with everything that went into it."""
        self._check_frames(frames)
        with self._timed_encode():
            latents = self.encode_frames(frames, generator)
        return score_distillation(
            latents, self.predict_noise, prompt, guidance_scale, self.scheduler, self.sds, generator
        )

    def sds_loss_batch(
        self,
        clips: torch.Tensor,
        prompts: list[PromptEmbedding],
        guidance_scale: float,
        weights: list[float],
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        """``sum_b weights[b] * SDS(clips[b], prompts[b])`` for clips (B, F, 3, H, W), the UNet run
        once on the whole batch (each clip encoded as ``sds_step`` does, one timestep for all)."""
        if clips.dim() != 5 or len(clips) != len(prompts) or len(prompts) != len(weights):
            raise PriorError("clips must be (B, F, 3, H, W) with one prompt and one weight per clip")
        for clip in clips:
            if clip.shape[0] != self.num_frames or clip.shape[1] != 3:
                raise PriorError(f"each clip must be ({self.num_frames}, 3, H, W), got {tuple(clip.shape)}")
        with self._timed_encode():
            latents = torch.cat([self.encode_frames(clip, generator) for clip in clips])
        step = score_distillation(
            latents, self.predict_noise, stack_prompts(prompts), guidance_scale, self.scheduler, self.sds, generator
        )
        z = latents.float()
        per_clip = 0.5 * (z - (z - step.gradient).detach()).pow(2).flatten(1).sum(dim=1)
        return (per_clip * torch.as_tensor(weights, dtype=per_clip.dtype, device=per_clip.device)).sum()

    def summary(self) -> dict:
        """Name, resolution, frames, device, dtype and parameter counts (JSON-ready)."""
        return {
            "name": self.name,
            "resolution": list(self.resolution),
            "num_frames": self.num_frames,
            "device": str(self.device),
            "dtype": str(self.dtype).removeprefix("torch."),
            "encoder": type(self.vae).__name__,
            "checkpointing": self.checkpointing,
            "grad_frames": self.grad_frames,
            "parameters": {
                "unet": sum(p.numel() for p in self.unet.parameters()),
                "vae": sum(p.numel() for p in self.vae.parameters()),
            },
        }
