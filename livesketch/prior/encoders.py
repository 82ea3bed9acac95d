"""The optional tiny SDS encoder: diffusers' ``AutoencoderTiny`` (TAESD) instead of the SD VAE.

TAESD (``madebyollin/taesd``) is distilled to encode images into the Stable Diffusion VAE's latent
space, the one ModelScope's UNet denoises, at about 1/27 of the VAE encoder's parameters (1.2M vs
34.2M) and a ninth of its FLOPs. Scaling convention: the SD VAE's posterior is multiplied by its
``scaling_factor`` 0.18215 before the UNet sees it; TAESD's output *is* already that scaled latent
(its diffusers config says ``scaling_factor`` 1.0), and diffusers' ``AutoencoderTiny.encode`` takes
images in [-1, 1] like ``AutoencoderKL``. So both go through ``encode_latents`` the same way:
encoder output (a posterior sample for the VAE, the latents for TAESD) times the config's
``scaling_factor``. TAESD is deterministic: no posterior noise is drawn.
"""

from __future__ import annotations

from pathlib import Path

import torch

from livesketch.errors import PriorError
from livesketch.prior.checkpoint import _first_line, _looks_like_path, materialised

#: the Hub id ``--encoder taesd`` stands for
TAESD = "madebyollin/taesd"


def load_tiny_encoder(name: str, *, device: torch.device, dtype: torch.dtype):
    """An ``AutoencoderTiny`` from ``"taesd"``, a Hub id or a local diffusers folder, on ``device``.

    A Hub id is read from the Hugging Face cache, or downloaded (config + weights, ~10 MB) unless
    HF_HUB_OFFLINE is set. Raises PriorError (one line) when it cannot be had or read.
    """
    from diffusers import AutoencoderTiny
    from huggingface_hub import is_offline_mode

    source = TAESD if name == "taesd" else str(name)
    folder = Path(source).expanduser()
    if not folder.is_dir() and (folder.exists() or _looks_like_path(source)):
        raise PriorError(
            f"encoder folder {source} does not exist; give a diffusers AutoencoderTiny folder, a Hub id or taesd"
        )
    try:
        model = AutoencoderTiny.from_pretrained(
            source, torch_dtype=dtype, local_files_only=folder.is_dir() or is_offline_mode()
        )
    except (OSError, ValueError, RuntimeError, KeyError) as exc:
        raise PriorError(
            f"cannot load the tiny encoder {source} ({_first_line(exc)}); download it once online, "
            "or give a local diffusers AutoencoderTiny folder with --encoder /path/to/folder"
        ) from None
    return materialised(model, f"encoder {source}").to(device)
