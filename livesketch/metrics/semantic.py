"""The paper's two learnt metrics, through transformers.

- Sketch-to-video consistency: the mean cosine similarity between the CLIP image embedding of
  every frame and that of the input sketch (CLIP ViT-B/32, ``openai/clip-vit-base-patch32``).
- Text-to-video alignment: the cosine similarity between X-CLIP's video embedding of 8 frames
  sampled uniformly (the centre frame of each of 8 equal stretches of the loop) and its
  video-conditioned text embedding of the prompt (``microsoft/xclip-large-patch14``).

Frames are the per-frame SVGs rasterised by cairosvg on white at the working canvas's 256 px, then
handed to each model's own processor (resize + centre crop to 224 px, its normalisation). Any id
or local folder in the transformers format works; ids are looked up in the Hugging Face cache
first (offline), then on the Hub (config, processor, tokenizer and one weight format are
downloaded). A model that is neither cached nor reachable fails at once with a one-line
:class:`~livesketch.errors.MetricModelError` that names it and says how to point at a folder,
before torch or transformers are imported, so the message comes in a fraction of a second.
"""

from __future__ import annotations

import pickle
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from livesketch.errors import MetricModelError, one_line

DEFAULT_CLIP = "openai/clip-vit-base-patch32"
DEFAULT_XCLIP = "microsoft/xclip-large-patch14"
#: frames X-CLIP sees when its config does not say (the paper's protocol: 8, sampled uniformly)
XCLIP_FRAMES = 8
#: side in pixels the frames are rasterised at before the processors take them to 224
RENDER_SIZE = 256


@dataclass(frozen=True)
class ModelSpec:
    """Which model plays which part: ``what`` names it in messages, ``flag`` is the CLI option."""

    what: str
    name: str
    flag: str


def _how(spec: ModelSpec) -> str:
    return f"point at a local folder with {spec.flag} /path/to/folder"


def _why(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {one_line(str(exc), 160)}"


def locate(spec: ModelSpec) -> str:
    """A local folder: the one given, the cached snapshot, or (online) a fresh download."""
    from huggingface_hub import constants, is_offline_mode, try_to_load_from_cache

    folder = Path(spec.name).expanduser()
    if folder.is_dir():
        if not (folder / "config.json").is_file():
            raise MetricModelError(
                f"{spec.name} is not a transformers {spec.what} folder (no config.json); {_how(spec)}"
            )
        return str(folder)
    if folder.exists() or spec.name.startswith((".", "/", "~")) or spec.name.count("/") > 1:
        raise MetricModelError(
            f"{spec.what} model folder {spec.name} does not exist; give an existing folder or a Hugging Face model id"
        )
    try:
        cached = try_to_load_from_cache(spec.name, "config.json")
    except ValueError:
        raise MetricModelError(f"{spec.name!r} is neither a folder nor a Hugging Face model id; {_how(spec)}") from None
    if isinstance(cached, str):
        return str(Path(cached).parent)
    where = f"the Hugging Face cache ({constants.HF_HUB_CACHE})"
    if is_offline_mode():
        raise MetricModelError(
            f"the {spec.what} model {spec.name} is not in {where} and HF_HUB_OFFLINE is set; "
            f"download it once online, or {_how(spec)}"
        )
    return _download(spec, where)


def _download(spec: ModelSpec, where: str) -> str:
    """Fetch config, processor, tokenizer and one weight format (safetensors when the repo has it)."""
    from huggingface_hub import HfApi, snapshot_download
    from huggingface_hub.errors import RepositoryNotFoundError

    from livesketch.prior.checkpoint import HUB_TIMEOUT_S

    try:
        files = [s.rfilename for s in HfApi().model_info(spec.name, timeout=HUB_TIMEOUT_S).siblings or []]
    except RepositoryNotFoundError:
        raise MetricModelError(
            f"{spec.what} model {spec.name} is not on the Hugging Face Hub (or it is private); "
            f"check the id, or {_how(spec)}"
        ) from None
    except Exception as exc:  # noqa: BLE001 - whatever broke the connection, the user's options are the same
        raise MetricModelError(
            f"cannot reach the Hugging Face Hub for the {spec.what} model {spec.name} ({_why(exc)}) "
            f"and it is not in {where}; connect to the internet, or {_how(spec)}"
        ) from None
    weights = "*.safetensors" if any(f.endswith(".safetensors") for f in files) else "*.bin"
    try:
        return snapshot_download(spec.name, allow_patterns=["*.json", "*.txt", weights])
    except Exception as exc:  # noqa: BLE001 - interrupted or refused downloads
        raise MetricModelError(
            f"downloading the {spec.what} model {spec.name} failed ({_why(exc)}); retry, or {_how(spec)}"
        ) from None


def _load(spec: ModelSpec, load):
    """Run ``load``; a damaged folder, or weights pickled with more than tensors (torch refuses to
    unpickle those, running none of it), becomes one line."""
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Detected pickle protocol", category=UserWarning)
            return load()
    except pickle.UnpicklingError:
        raise MetricModelError(
            f"the {spec.what} model {spec.name} has pickled weights that are not plain tensors; they were refused "
            f"unread: use its safetensors weights, or {_how(spec)}"
        ) from None
    except (OSError, ValueError, KeyError) as exc:
        raise MetricModelError(
            f"cannot load the {spec.what} model {spec.name} ({_why(exc)}); its files look damaged: {_how(spec)}"
        ) from None


def _unit(x):
    return x / x.norm(dim=-1, keepdim=True)


def _pooled(out):
    """transformers 5 returns a model output whose pooler_output is the projected embedding."""
    return out if hasattr(out, "norm") else out.pooler_output


def uniform_indices(num_frames: int, count: int) -> np.ndarray:
    """``count`` frame indices, the centres of ``count`` equal stretches of ``num_frames``."""
    return np.floor((np.arange(count) + 0.5) * num_frames / count).astype(np.int64)


class _Scorer:
    """A model in the transformers format with its image processor, on ``device``."""

    model_class = ""

    def __init__(self, spec: ModelSpec, device: str = "cpu") -> None:
        import transformers

        from livesketch.prior.logs import quiet_libraries

        quiet_libraries()
        where = locate(spec)
        self.name = spec.name
        self.device = device
        self.processor = _load(spec, lambda: transformers.AutoImageProcessor.from_pretrained(where))
        self.model = (
            _load(spec, lambda: getattr(transformers, self.model_class).from_pretrained(where)).to(device).eval()
        )
        self.setup(spec, where)

    def setup(self, spec: ModelSpec, where: str) -> None:
        """Load what else the model needs (a tokenizer)."""


class ClipScorer(_Scorer):
    """CLIP image embeddings and the sketch-to-video consistency."""

    model_class = "CLIPModel"

    def embed(self, images: np.ndarray):
        """(K, D) unit embeddings of (K, H, W, 3) uint8 images."""
        import torch

        pixels = self.processor(list(images), return_tensors="pt")["pixel_values"].to(self.device)
        with torch.no_grad():
            return _unit(_pooled(self.model.get_image_features(pixel_values=pixels)).float())

    def consistency(self, frames: np.ndarray, sketch: np.ndarray) -> float:
        """Mean cosine between every frame (F, H, W, 3) and the still sketch image (H, W, 3)."""
        embeddings = self.embed(np.concatenate([sketch[None], frames]))
        return float((embeddings[1:] @ embeddings[0]).mean())


class XClipScorer(_Scorer):
    """X-CLIP video and text embeddings and the text-to-video alignment."""

    model_class = "XCLIPModel"

    def setup(self, spec: ModelSpec, where: str) -> None:
        from transformers import AutoTokenizer

        self.tokenizer = _load(spec, lambda: AutoTokenizer.from_pretrained(where))
        self.num_frames = int(getattr(self.model.config.vision_config, "num_frames", XCLIP_FRAMES))

    def pixel_values(self, frames: np.ndarray):
        """(1, T, 3, 224, 224): T frames sampled uniformly from (F, H, W, 3), preprocessed as one video."""
        picked = frames[uniform_indices(len(frames), self.num_frames)]
        return self.processor([list(picked)], return_tensors="pt")["pixel_values"].to(self.device)

    def alignment(self, frames: np.ndarray, prompt: str) -> float:
        """Cosine between the video embedding of ``frames`` and the prompt's text embedding."""
        import torch

        tokens = self.tokenizer([prompt], padding=True, truncation=True, return_tensors="pt").to(self.device)
        with torch.no_grad():
            out = self.model(
                input_ids=tokens["input_ids"],
                attention_mask=tokens["attention_mask"],
                pixel_values=self.pixel_values(frames),
            )
        return float((_unit(out.video_embeds.float())[0] * _unit(out.text_embeds.float())[0, 0]).sum())


def raster(animation: Any) -> np.ndarray:
    """(F, H, W, 3) uint8 frames of an animation, rasterised on white at :data:`RENDER_SIZE`."""
    from livesketch.export.video import raster_frames

    return raster_frames(animation, RENDER_SIZE)
