"""A prior of a real architecture at random weights, for benchmarks.

Random weights cost exactly what trained ones cost, so speed, memory and FLOPs are measured
without a download. The networks are created directly in the run dtype on the device (``meta``:
shapes only). With ``text_encoder`` the prior can also encode prompts (a random text encoder of
the architecture behind the tiny checkpoint's tokenizer of its family), so ``animate`` runs on it
unchanged. A TextToVideoSD architecture gives a :class:`DiffusersPrior`, a Wan one a
:class:`~livesketch.prior.wan_prior.WanPrior` with its family's recommended flow-SDS settings.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import torch

from livesketch.prior.architecture import ARCH_FAMILY, build_component
from livesketch.prior.diffusers_prior import DiffusersPrior
from livesketch.prior.loading import WAN_RESOLUTION, native_resolution


def random_prior(
    arch: str,
    *,
    device: str | torch.device,
    dtype: torch.dtype,
    frames: int = 24,
    encoder: str = "vae",
    chunk_size: int = 4,
    checkpointing: str = "auto",
    text_encoder: bool = False,
    resolution: tuple[int, int] | None = None,
):
    """``arch``'s denoiser and encoder (``vae``, or ``taesd``: its tiny encoder) at random weights;
    ``resolution`` None: the architecture's native one (Wan: ``WAN_RESOLUTION``)."""
    if ARCH_FAMILY[arch] == "wan":
        return _random_wan(arch, device, dtype, frames, checkpointing, text_encoder, resolution)
    unet = build_component(arch, "unet", device=device, dtype=dtype)
    vae = build_component(arch, "vae" if encoder == "vae" else "tiny_encoder", device=device, dtype=dtype)
    return DiffusersPrior(
        name=f"{arch} (random weights)",
        unet=unet,
        vae=vae,
        scheduler=build_component(arch, "scheduler"),
        text_encoder=_text_encoder_loader(arch, device, dtype) if text_encoder else None,
        resolution=resolution or native_resolution(arch, unet, vae),
        num_frames=frames,
        chunk_size=chunk_size,
        checkpointing=checkpointing,
    )


def _random_wan(arch, device, dtype, frames, checkpointing, text_encoder, resolution):
    from livesketch.prior.base import FlowSDSConfig
    from livesketch.prior.recommended import family_settings
    from livesketch.prior.wan_prior import WanPrior

    return WanPrior(
        name=f"{arch} (random weights)",
        transformer=build_component(arch, "transformer", device=device, dtype=dtype),
        vae=build_component(arch, "vae", device=device, dtype=dtype),
        text_encoder=_text_encoder_loader(arch, device, dtype) if text_encoder else None,
        resolution=resolution or WAN_RESOLUTION,
        num_frames=frames,
        sds=FlowSDSConfig(**family_settings("wan")["sds"]),
        checkpointing=checkpointing,
    )


def _text_encoder_loader(arch: str, device: str | torch.device, dtype: torch.dtype):
    """A function that builds (tokenizer, text encoder) when called: the tiny checkpoint's tokenizer
    of ``arch``'s family (CLIP's, or T5's for Wan) and ``arch``'s text encoder at random weights."""

    def load():
        from transformers import AutoTokenizer, CLIPTokenizer

        from livesketch.prior.t5_tokenizer import write_tiny_t5_tokenizer
        from livesketch.prior.tokenizer import write_tiny_tokenizer

        wan = ARCH_FAMILY[arch] == "wan"
        with tempfile.TemporaryDirectory() as folder:
            (write_tiny_t5_tokenizer if wan else write_tiny_tokenizer)(Path(folder))
            tokenizer = (AutoTokenizer if wan else CLIPTokenizer).from_pretrained(folder)
        return tokenizer, build_component(arch, "text_encoder", device=device, dtype=dtype)

    return load
