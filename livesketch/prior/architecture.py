"""Backbone architectures kept in the project as data, instantiable without a download.

``configs/<arch>/{unet,vae,text_encoder,scheduler}.json`` hold the component configs (ModelScope's
are the published ones; ``tiny`` is this project's test-sized variant with the same classes, ``toy`` the trained toy
prior's), and
``tiny_encoder.json`` the optional tiny SDS encoder (for ModelScope TAESD's, ``madebyollin/taesd``:
diffusers' ``AutoencoderTiny`` defaults). The Wan family's architectures (``wan``: Wan 2.1 T2V 1.3B's
published configs, ``wan-tiny``: the test-sized one, ``toy-wan``: the toy prior's in Wan's classes)
have a ``transformer`` in place of the ``unet`` and a umT5 text encoder; each component's class is
read from its config (``_class_name``, or ``model_type`` for a text encoder). Built on the ``meta``
device they give parameter counts and FLOPs for free; built on a real device they give the real
architecture at random weights, for benchmarks, created directly in the wanted dtype (no
full-precision copy first).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import torch
from diffusers import (
    AutoencoderKL,
    AutoencoderKLWan,
    AutoencoderTiny,
    DDIMScheduler,
    FlowMatchEulerDiscreteScheduler,
    UNet3DConditionModel,
    UniPCMultistepScheduler,
    WanTransformer3DModel,
)
from transformers import CLIPTextConfig, CLIPTextModel, UMT5Config, UMT5EncoderModel

ARCHITECTURES = ("modelscope", "tiny", "toy", "wan", "wan-tiny", "toy-wan")
#: the family (``livesketch.prior.family``) of each architecture
ARCH_FAMILY = {
    "modelscope": "modelscope",
    "tiny": "modelscope",
    "toy": "modelscope",
    "wan": "wan",
    "wan-tiny": "wan",
    "toy-wan": "wan",
}
COMPONENTS = ("unet", "transformer", "vae", "text_encoder", "scheduler", "tiny_encoder")
#: diffusers model and scheduler classes by the ``_class_name`` their configs carry
MODEL_CLASSES = {
    c.__name__: c
    for c in (UNet3DConditionModel, AutoencoderKL, AutoencoderTiny, WanTransformer3DModel, AutoencoderKLWan)
}
SCHEDULER_CLASSES = {c.__name__: c for c in (DDIMScheduler, UniPCMultistepScheduler, FlowMatchEulerDiscreteScheduler)}
#: text encoders by their config's ``model_type``
TEXT_ENCODERS = {"clip_text_model": (CLIPTextConfig, CLIPTextModel), "umt5": (UMT5Config, UMT5EncoderModel)}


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
    path = resources.files("livesketch.prior").joinpath("configs", arch, f"{component}.json")
    if not path.is_file():
        raise ValueError(f"architecture {arch!r} has no component {component!r}")
    return json.loads(path.read_text("utf-8"))


def build_component(
    arch: str,
    component: str,
    *,
    device: str | torch.device = "cpu",
    dtype: torch.dtype = torch.float32,
    overrides: dict | None = None,
):
    """One component of ``arch`` with random weights on ``device`` (``"meta"``: shapes only, no memory).

    ``overrides`` patch the stored config (the tiny checkpoints set their text encoder's vocabulary
    size and special-token ids from the tokenizer they generate).
    """
    config = component_config(arch, component) | (overrides or {})
    if component == "scheduler":
        return SCHEDULER_CLASSES[config.get("_class_name", "DDIMScheduler")].from_config(config)
    previous = torch.get_default_dtype()
    torch.set_default_dtype(dtype)  # parameters are created in the run dtype, on the device
    try:
        with torch.device(device):
            if component == "text_encoder":
                config_class, model_class = TEXT_ENCODERS[config.get("model_type", "clip_text_model")]
                model = model_class(config_class(**config))
            else:
                model = MODEL_CLASSES[config["_class_name"]].from_config(config)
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
