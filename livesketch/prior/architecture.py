"""Backbone architectures kept in the project as data, instantiable without a download.

``configs/<arch>/{unet,vae,text_encoder,scheduler}.json`` hold the component configs (ModelScope's
are the published ones; ``tiny`` is this project's test-sized variant with the same classes, ``toy`` the trained toy
prior's), and
``tiny_encoder.json`` the optional tiny SDS encoder (for ModelScope TAESD's, ``madebyollin/taesd``:
diffusers' ``AutoencoderTiny`` defaults). Built on the ``meta`` device they give parameter counts and
FLOPs for free; built on a real device they give the real architecture at random weights, for
benchmarks, created directly in the wanted dtype (no full-precision copy first).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import torch
from diffusers import AutoencoderKL, AutoencoderTiny, DDIMScheduler, UNet3DConditionModel
from transformers import CLIPTextConfig, CLIPTextModel

ARCHITECTURES = ("modelscope", "tiny", "toy")
COMPONENTS = ("unet", "vae", "text_encoder", "scheduler", "tiny_encoder")


@dataclass
class Components:
    """The model parts of a TextToVideoSD checkpoint (the tokenizer is data, not a model)."""

    unet: UNet3DConditionModel
    vae: AutoencoderKL
    text_encoder: CLIPTextModel
    scheduler: DDIMScheduler

    @classmethod
    def from_folder(cls, folder: str | Path) -> Components:
        """The four parts of a local TextToVideoSD folder in full precision (a ``train-toy`` folder,
        or any checkpoint already resolved to a folder); ``load_prior`` is the guarded path for users."""
        return cls(
            unet=UNet3DConditionModel.from_pretrained(folder, subfolder="unet"),
            vae=AutoencoderKL.from_pretrained(folder, subfolder="vae"),
            text_encoder=CLIPTextModel.from_pretrained(folder, subfolder="text_encoder"),
            scheduler=DDIMScheduler.from_pretrained(folder, subfolder="scheduler"),
        )

    def parameter_counts(self) -> dict[str, int]:
        """Number of parameters of each network."""
        return {
            name: sum(p.numel() for p in getattr(self, name).parameters()) for name in ("unet", "vae", "text_encoder")
        }


def component_config(arch: str, component: str) -> dict:
    """The stored config of one component of ``arch`` (a fresh dict, safe to modify)."""
    if arch not in ARCHITECTURES:
        raise ValueError(f"unknown architecture {arch!r}; choose one of {', '.join(ARCHITECTURES)}")
    if component not in COMPONENTS:
        raise ValueError(f"unknown component {component!r}; choose one of {', '.join(COMPONENTS)}")
    text = resources.files("livesketch.prior").joinpath("configs", arch, f"{component}.json").read_text("utf-8")
    return json.loads(text)


def build_component(
    arch: str,
    component: str,
    *,
    device: str | torch.device = "cpu",
    dtype: torch.dtype = torch.float32,
    overrides: dict | None = None,
) -> UNet3DConditionModel | AutoencoderKL | AutoencoderTiny | CLIPTextModel | DDIMScheduler:
    """One component of ``arch`` with random weights on ``device`` (``"meta"``: shapes only, no memory).

    ``overrides`` patch the stored config (the tiny checkpoint sets its text encoder's vocabulary
    size and special-token ids from the tokenizer it generates).
    """
    config = component_config(arch, component) | (overrides or {})
    if component == "scheduler":
        return DDIMScheduler.from_config(config)
    classes = {
        "unet": UNet3DConditionModel.from_config,
        "vae": AutoencoderKL.from_config,
        "tiny_encoder": AutoencoderTiny.from_config,
    }
    previous = torch.get_default_dtype()
    torch.set_default_dtype(dtype)  # parameters are created in the run dtype, on the device
    try:
        with torch.device(device):
            model = classes[component](config) if component in classes else CLIPTextModel(CLIPTextConfig(**config))
    finally:
        torch.set_default_dtype(previous)
    if any(p.dtype != dtype for p in model.parameters()):  # a layer that forced float32
        model = model.to(dtype=dtype)
    return model.eval()


def build_components(
    arch: str,
    *,
    device: str | torch.device = "cpu",
    dtype: torch.dtype = torch.float32,
    text_encoder_overrides: dict | None = None,
) -> Components:
    """Every component of ``arch`` with random weights (see :func:`build_component`)."""
    return Components(
        unet=build_component(arch, "unet", device=device, dtype=dtype),
        vae=build_component(arch, "vae", device=device, dtype=dtype),
        text_encoder=build_component(
            arch, "text_encoder", device=device, dtype=dtype, overrides=text_encoder_overrides
        ),
        scheduler=build_component(arch, "scheduler"),
    )
