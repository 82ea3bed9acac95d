"""A tiny, randomly initialised TextToVideoSD checkpoint in diffusers format.

It has the same component classes and folder layout as ``ali-vilab/text-to-video-ms-1.7b``, so
``load_prior(path)`` reads it by the same code path as the real models. Its weights are random: the
motion it produces means nothing. It exists so that tests and offline dry runs exercise everything.
"""

from __future__ import annotations

import json
from pathlib import Path

import diffusers
import torch

from livesketch.prior.architecture import Components, build_components
from livesketch.prior.logs import quiet_libraries
from livesketch.prior.tokenizer import BOS, EOS, write_tiny_tokenizer


def save_components(parts: Components, directory: Path) -> None:
    """Save every component with ``save_pretrained`` and write ``model_index.json`` (the
    TextToVideoSDPipeline layout ``load_prior`` reads); the tokenizer is written separately."""
    parts.unet.save_pretrained(directory / "unet")
    parts.vae.save_pretrained(directory / "vae")
    parts.text_encoder.save_pretrained(directory / "text_encoder")
    parts.scheduler.save_pretrained(directory / "scheduler")
    for name in ("unet", "vae"):  # a model loaded from a folder records its path: keep machine paths out
        path = directory / name / "config.json"
        config = json.loads(path.read_text(encoding="utf-8"))
        if config.pop("_name_or_path", None) is not None:
            path.write_text(json.dumps(config, indent=2, sort_keys=True) + "\n", encoding="utf-8")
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


def make_tiny(directory: str | Path, *, seed: int = 0) -> Path:
    """Write the tiny checkpoint into ``directory`` (created if needed) and return its path.

    The same ``seed`` gives the same weights.
    """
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
