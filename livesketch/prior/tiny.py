"""A tiny, randomly initialised checkpoint in diffusers format, of either family.

``family="modelscope"`` has the component classes and folder layout of
``ali-vilab/text-to-video-ms-1.7b`` (TextToVideoSDPipeline), ``family="wan"`` those of
``Wan-AI/Wan2.1-T2V-1.3B-Diffusers`` (WanPipeline: WanTransformer3DModel, AutoencoderKLWan,
UMT5EncoderModel, a T5 tokenizer built here, the flow-prediction UniPC scheduler), so
``load_prior(path)`` reads it by the same code path as the real models. Its weights are random: the
motion it produces means nothing. It exists so that tests and offline dry runs exercise everything.
"""

from __future__ import annotations

import json
from pathlib import Path

import diffusers
import torch

from livesketch.prior.architecture import Components, build_component, build_components
from livesketch.prior.logs import quiet_libraries
from livesketch.prior.tokenizer import BOS, EOS, write_tiny_tokenizer

FAMILIES = ("modelscope", "wan")
#: the side the tiny Wan checkpoint recommends scoring at (its livesketch.json)
TINY_WAN_SIDE = 32


def save_components(parts: Components, directory: Path) -> None:
    """Save every component with ``save_pretrained`` and write ``model_index.json`` (the
    TextToVideoSDPipeline layout ``load_prior`` reads); the tokenizer is written separately."""
    parts.unet.save_pretrained(directory / "unet")
    parts.vae.save_pretrained(directory / "vae")
    parts.text_encoder.save_pretrained(directory / "text_encoder")
    parts.scheduler.save_pretrained(directory / "scheduler")
    _forget_paths(directory, ("unet", "vae"))
    index = {
        "_class_name": "TextToVideoSDPipeline",
        "_diffusers_version": diffusers.__version__,
        "scheduler": ["diffusers", "DDIMScheduler"],
        "text_encoder": ["transformers", "CLIPTextModel"],
        "tokenizer": ["transformers", "CLIPTokenizer"],
        "unet": ["diffusers", "UNet3DConditionModel"],
        "vae": ["diffusers", "AutoencoderKL"],
    }
    (directory / "model_index.json").write_text(json.dumps(index, indent=2) + "\n", encoding="utf-8")


def _forget_paths(directory: Path, names: tuple[str, ...]) -> None:
    """Drop ``_name_or_path`` from saved configs: a model loaded from a folder records its path."""
    for name in names:
        path = directory / name / "config.json"
        config = json.loads(path.read_text(encoding="utf-8"))
        if config.pop("_name_or_path", None) is not None:
            path.write_text(json.dumps(config, indent=2, sort_keys=True) + "\n", encoding="utf-8")


def save_wan_components(parts: dict, directory: Path, *, arch: str = "wan-tiny") -> None:
    """Save a Wan checkpoint's ``transformer``, ``vae``, ``text_encoder`` and ``scheduler`` with
    ``save_pretrained`` and write the WanPipeline ``model_index.json``; the tokenizer is separate."""
    for name in ("transformer", "vae", "text_encoder", "scheduler"):
        parts[name].save_pretrained(directory / name)
    _forget_paths(directory, ("transformer", "vae"))
    index = {
        "_class_name": "WanPipeline",
        "_diffusers_version": diffusers.__version__,
        "scheduler": ["diffusers", type(parts["scheduler"]).__name__],
        "text_encoder": ["transformers", "UMT5EncoderModel"],
        "tokenizer": ["transformers", "T5TokenizerFast"],
        "transformer": ["diffusers", "WanTransformer3DModel"],
        "vae": ["diffusers", "AutoencoderKLWan"],
    }
    (directory / "model_index.json").write_text(json.dumps(index, indent=2) + "\n", encoding="utf-8")


def make_tiny_wan(directory: str | Path, *, seed: int = 0) -> Path:
    """Write the tiny Wan checkpoint into ``directory`` and return its path (same seed, same weights)."""
    from livesketch.prior.t5_tokenizer import write_tiny_t5_tokenizer

    quiet_libraries()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    vocab_size = write_tiny_t5_tokenizer(directory / "tokenizer")
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        parts = {
            name: build_component(
                "wan-tiny", name, overrides={"vocab_size": vocab_size} if name == "text_encoder" else None
            )
            for name in ("transformer", "vae", "text_encoder", "scheduler")
        }
    save_wan_components(parts, directory)
    # scored small so that CPU tests are fast; the Wan family's other settings apply
    settings = {"prior": {"resolution": [TINY_WAN_SIDE, TINY_WAN_SIDE]}}
    (directory / "livesketch.json").write_text(json.dumps(settings, indent=1) + "\n", encoding="utf-8")
    (directory / "README.md").write_text(
        "# livesketch tiny Wan prior\n\nA randomly initialised WanPipeline checkpoint for tests and dry runs "
        f"(a T5 tokenizer of {vocab_size} pieces). Its motion means nothing.\n",
        encoding="utf-8",
    )
    return directory


def make_tiny(directory: str | Path, *, seed: int = 0, family: str = "modelscope") -> Path:
    """Write the tiny checkpoint of ``family`` (``modelscope`` or ``wan``) into ``directory``
    (created if needed) and return its path.

    The same ``seed`` gives the same weights.
    """
    if family not in FAMILIES:
        raise ValueError(f"unknown prior family {family!r}; choose one of {', '.join(FAMILIES)}")
    if family == "wan":
        return make_tiny_wan(directory, seed=seed)
    quiet_libraries()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    vocab_size = write_tiny_tokenizer(directory / "tokenizer")
    token_ids = {"vocab_size": vocab_size, "bos_token_id": vocab_size - 2, "eos_token_id": vocab_size - 1}
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        parts = build_components("tiny", text_encoder_overrides=token_ids | {"pad_token_id": vocab_size - 1})
    save_components(parts, directory)
    (directory / "README.md").write_text(
        "# livesketch tiny prior\n\nA randomly initialised TextToVideoSD checkpoint for tests and dry runs "
        f"(tokens {BOS} ... {EOS}, vocabulary {vocab_size}). Its motion means nothing.\n",
        encoding="utf-8",
    )
    return directory
