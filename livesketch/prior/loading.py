"""``load_prior``: find a checkpoint and load it as the prior of its family.

The checkpoint is located first (folder, Hugging Face cache, Hub; see ``checkpoint.py``), before
diffusers and transformers are even imported, so a missing model fails in a fraction of a second;
its folder says its family (``family.py``): a TextToVideoSD folder becomes a
:class:`DiffusersPrior` (epsilon SDS), a Wan folder a :class:`~livesketch.prior.wan_prior.WanPrior`
(flow-matching SDS). Each component is then loaded with ``from_pretrained`` from the local folder:
on CUDA fp16 weights and dtype for TextToVideoSD, bfloat16 for Wan (its published precision); fp32
on CPU; PyTorch SDPA attention.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import torch
from safetensors import SafetensorError

from livesketch import checks, devices
from livesketch.errors import PriorError
from livesketch.limits import LIMITS
from livesketch.prior.base import FlowSDSConfig, SDSConfig
from livesketch.prior.checkpoint import Checkpoint, _first_line, default_prior, materialised, resolve_checkpoint
from livesketch.prior.flow_sds import FLOW_WEIGHTINGS, MAX_SHIFT
from livesketch.prior.flow_sds import TIMESTEPS as FLOW_TIMESTEPS
from livesketch.prior.memory import POLICIES
from livesketch.prior.recommended import recommended
from livesketch.prior.sds import WEIGHTINGS

if TYPE_CHECKING:
    from diffusers import AutoencoderKL, UNet3DConditionModel

    from livesketch.prior.diffusers_prior import DiffusersPrior
    from livesketch.prior.wan_prior import WanPrior

#: diffusion timesteps of the schedulers TextToVideoSD checkpoints ship (``sds.t_max`` at most this)
TIMESTEPS = 1000
#: the longest side, in pixels, frames are scored at (ZeroScope XL's 1024 x 576 is the largest known)
MAX_RESOLUTION = 4096
#: native (height, width) of checkpoints whose configs do not say it (ZeroScope keeps ModelScope's)
KNOWN_RESOLUTIONS = {"zeroscope_v2_576w": (320, 576), "zeroscope_v2_xl": (576, 1024)}
DTYPES = {"float16": torch.float16, "bfloat16": torch.bfloat16, "float32": torch.float32}
#: (height, width) a Wan prior scores at when neither the caller nor its settings say
#: (``configs/wan/livesketch.json`` says the same: square at the 480p training height, since a
#: square sketch letterboxed on 832 x 480 would spend 42 % of the tokens on white bars)
WAN_RESOLUTION = (480, 480)


def resolve_device(device: str | torch.device) -> torch.device:
    """``"auto"``: CUDA when available, else CPU; a requested CUDA device must exist (PriorError)."""
    return devices.resolve_device(device, PriorError)


def resolve_dtype(dtype: str, device: torch.device, family: str = "modelscope") -> torch.dtype:
    """``"auto"``: on CUDA float16 (the paper's) for TextToVideoSD, bfloat16 for Wan (float32 on a
    GPU without it); float32 elsewhere; or a name from ``DTYPES``."""
    if dtype == "auto":
        if device.type != "cuda":
            return torch.float32
        if family == "wan":
            return torch.bfloat16 if torch.cuda.is_bf16_supported() else torch.float32
        return torch.float16
    if not isinstance(dtype, str) or dtype not in DTYPES:  # a list would not even hash
        raise PriorError(f"unknown prior dtype {checks.shown(dtype)}; choose auto, {', '.join(DTYPES)}")
    if DTYPES[dtype] == torch.bfloat16 and device.type == "cuda" and not torch.cuda.is_bf16_supported():
        raise PriorError(f"GPU {torch.cuda.get_device_name(device)} has no bfloat16; use --dtype float16")
    return DTYPES[dtype]


def native_resolution(name: str, unet: UNet3DConditionModel, vae: AutoencoderKL) -> tuple[int, int]:
    """The (height, width) a checkpoint generates at: known table, else UNet sample size x VAE factor."""
    known = KNOWN_RESOLUTIONS.get(Path(name.rstrip("/")).name.lower())
    if known is not None:
        return known
    side = unet.config.sample_size * 2 ** (len(vae.config.block_out_channels) - 1)
    return (side, side)


def recommended_resolution(folder: Path) -> tuple[int, int] | None:
    """The (height, width) a checkpoint's settings (``livesketch.json``'s ``prior.resolution``, its
    own or its family's) say to score at; None when they say nothing."""
    value = recommended(folder)["prior"].get("resolution")
    if value is None:
        return None
    whole = isinstance(value, list) and len(value) == 2
    if not (whole and all(isinstance(v, int) and not isinstance(v, bool) and 8 <= v <= MAX_RESOLUTION for v in value)):
        raise PriorError(
            f"the settings of {folder} give prior.resolution {checks.shown(value)}; "
            f"it must be [height, width], each 8 to {MAX_RESOLUTION}: fix its livesketch.json"
        )
    return (value[0], value[1])


def _load(checkpoint: Checkpoint, what: str, load: Callable[[], object]):
    try:
        return load()
    except (OSError, ValueError, RuntimeError, KeyError, NotImplementedError, SafetensorError) as exc:
        raise PriorError(
            f"cannot load the {what} of prior {checkpoint.name} from {checkpoint.folder} ({_first_line(exc, 200)}); "
            "its files look damaged: download or save the checkpoint again"
        ) from None


def check_arguments(
    name_or_path: object,
    num_frames: object,
    sds: object,
    resolution: object,
    chunk_size: object,
    encoder: object,
    checkpointing: object,
) -> None:
    """Refuse load_prior's arguments of the wrong type or out of range in one line, before the
    checkpoint is looked for (a None encoder would go to the Hub, a float frame count would fail
    only at the first SDS step)."""
    if name_or_path is not None and not isinstance(name_or_path, Path):
        checks.text(name_or_path, "the prior's name or folder", error=PriorError)
    checks.whole(num_frames, "num_frames", 1, LIMITS.frames, error=PriorError)
    if isinstance(sds, SDSConfig):
        checks.whole(sds.t_min, "sds.t_min", 0, TIMESTEPS - 1, error=PriorError)
        checks.whole(sds.t_max, "sds.t_max", sds.t_min + 1, TIMESTEPS, error=PriorError)
        checks.choice(sds.weighting, "sds.weighting", WEIGHTINGS, error=PriorError)
    elif isinstance(sds, FlowSDSConfig):
        checks.number(sds.s_min, "sds.s_min", 0.0, 1.0, error=PriorError)
        checks.number(sds.s_max, "sds.s_max", 0.0, 1.0, error=PriorError)
        if not sds.s_min < sds.s_max:
            raise PriorError(f"sds.s_min must be below sds.s_max, not {sds.s_min} >= {sds.s_max}")
        checks.number(sds.shift, "sds.shift", 1e-3, MAX_SHIFT, error=PriorError)
        checks.choice(sds.weighting, "sds.weighting", FLOW_WEIGHTINGS, error=PriorError)
    elif sds is not None:
        raise PriorError(f"sds must be an SDSConfig, a FlowSDSConfig or None, not {checks.shown(sds)}")
    if resolution is not None:
        if not (isinstance(resolution, (tuple, list)) and len(resolution) == 2):
            raise PriorError(f"resolution must be (height, width) or None, not {checks.shown(resolution)}")
        for side in resolution:
            checks.whole(side, "each side of resolution", 8, MAX_RESOLUTION, error=PriorError)
    checks.whole(chunk_size, "chunk_size", 1, LIMITS.frames, error=PriorError)
    checks.text(encoder, "encoder", error=PriorError)
    checks.choice(checkpointing, "checkpointing", POLICIES, error=PriorError)


def load_prior(
    name_or_path: str | Path | None = None,
    *,
    device: str | torch.device = "auto",
    num_frames: int = 24,
    sds: SDSConfig | None = None,
    dtype: str = "auto",
    resolution: tuple[int, int] | None = None,
    chunk_size: int = 4,
    encoder: str = "vae",
    checkpointing: str = "auto",
) -> DiffusersPrior | WanPrior:
    """Load a TextToVideoSD or Wan checkpoint as a :class:`DiffusersPrior` or ``WanPrior``.

    Args:
        name_or_path: Hub id (``ali-vilab/text-to-video-ms-1.7b``, ``cerspense/zeroscope_v2_576w``,
            ``Wan-AI/Wan2.1-T2V-1.3B-Diffusers``) or a local diffusers folder (TextToVideoSDPipeline
            or WanPipeline layout) or ``"toy"`` (the shipped toy prior); None: ``$LIVESKETCH_PRIOR``
            or the ModelScope model.
        device: ``"auto"`` (CUDA if available), ``"cpu"``, ``"cuda"``, ``"cuda:1"``...
        num_frames: frames per SDS call (the animation's frame count).
        sds: an :class:`SDSConfig` (TextToVideoSD: timestep range and weighting) or a
            :class:`FlowSDSConfig` (Wan: level range, shift, weighting); None: what the checkpoint
            recommends (its ``livesketch.json``, or its family's, see ``recommended.py``), else the
            defaults.
        dtype: ``"auto"`` (on CUDA float16, bfloat16 for Wan; float32 on CPU), ``"float16"``,
            ``"bfloat16"``, ``"float32"``.
        resolution: (height, width) frames are scored at; None: what its settings say
            (``livesketch.json``'s ``prior.resolution``, the Wan family's 480 x 480), else the
            checkpoint's native one.
        chunk_size: frames per VAE-encoder chunk (memory vs speed; results are the same); Wan's
            causal VAE always encodes frame 0 and then four frames at a time.
        encoder: ``"vae"`` (the checkpoint's own), ``"taesd"`` (``madebyollin/taesd``, a tiny
            distilled encoder into the same latent space) or the Hub id / folder of another
            diffusers ``AutoencoderTiny`` (TextToVideoSD only).
        checkpointing: ``"auto"``, ``"on"`` or ``"off"``: recompute the encoder's activations in the
            backward pass (see :class:`DiffusersPrior`).

    Raises:
        PriorError: (one line) the weights cannot be found or downloaded, or cannot be loaded, or
            an argument does not apply to the checkpoint's family.
    """
    check_arguments(name_or_path, num_frames, sds, resolution, chunk_size, encoder, checkpointing)
    device = resolve_device(device)
    torch_dtype = resolve_dtype(dtype, device)
    name = str(name_or_path) if name_or_path is not None else default_prior()
    checkpoint = resolve_checkpoint(name, prefer_fp16=torch_dtype != torch.float32)
    if checkpoint.family == "wan":
        if sds is None:
            sds = FlowSDSConfig(**recommended(checkpoint.folder)["sds"])
        if not isinstance(sds, FlowSDSConfig):
            raise PriorError(f"prior {checkpoint.name} is a flow-matching (Wan) model; pass sds=FlowSDSConfig(...)")
        if encoder != "vae":
            raise PriorError(f"prior {checkpoint.name} is a Wan model: its own causal VAE encodes; use encoder vae")
        return _load_wan(
            checkpoint, device, resolve_dtype(dtype, device, "wan"), num_frames, sds, resolution, checkpointing
        )
    folder = checkpoint.folder
    if sds is None:
        sds = SDSConfig(**recommended(folder)["sds"])
    if not isinstance(sds, SDSConfig):
        raise PriorError(f"prior {checkpoint.name} is an epsilon-prediction model; pass sds=SDSConfig(...)")

    from diffusers import AutoencoderKL, DDIMScheduler, UNet3DConditionModel
    from transformers import CLIPTextModel, CLIPTokenizer

    from livesketch.prior.diffusers_prior import DiffusersPrior
    from livesketch.prior.logs import quiet_libraries

    quiet_libraries()

    unet = _component(checkpoint, UNet3DConditionModel, "unet", device, torch_dtype)
    if encoder == "vae":
        vae = _component(checkpoint, AutoencoderKL, "vae", device, torch_dtype)
    else:
        from livesketch.prior.encoders import load_tiny_encoder

        vae = load_tiny_encoder(encoder, device=device, dtype=torch_dtype)
    scheduler = _load(checkpoint, "scheduler", lambda: DDIMScheduler.from_pretrained(folder, subfolder="scheduler"))

    return DiffusersPrior(
        name=checkpoint.name,
        unet=unet,
        vae=vae,
        scheduler=scheduler,
        text_encoder=_text_encoder_loader(
            checkpoint, CLIPTokenizer, CLIPTextModel, torch_dtype, attn_implementation="sdpa"
        ),
        resolution=resolution or recommended_resolution(folder) or native_resolution(checkpoint.name, unet, vae),
        num_frames=num_frames,
        sds=sds,
        chunk_size=chunk_size,
        checkpointing=checkpointing,
    )


def _component(checkpoint: Checkpoint, cls, sub: str, device: torch.device, dtype: torch.dtype):
    """One diffusers model of ``checkpoint`` from its local folder, every weight present, on ``device``."""

    def load():
        model = cls.from_pretrained(
            checkpoint.folder,
            subfolder=sub,
            torch_dtype=dtype,
            variant=checkpoint.variants[sub],
            use_safetensors=checkpoint.formats[sub] == "safetensors",
            local_files_only=True,
        )
        return materialised(model, f"{checkpoint.name}/{sub}").to(device)

    return _load(checkpoint, sub, load)


def _text_encoder_loader(checkpoint: Checkpoint, tokenizer_class, encoder_class, dtype: torch.dtype, **options):
    """A function that loads (tokenizer, text encoder in eval mode) of ``checkpoint`` from its local
    folder when called: the prior calls it only to embed prompts. ``options`` go to the encoder's
    ``from_pretrained``; ``materialised`` refuses an encoder whose files lack weights its config needs."""
    folder = checkpoint.folder

    def load():
        tokenizer = _load(
            checkpoint,
            "tokenizer",
            lambda: tokenizer_class.from_pretrained(folder, subfolder="tokenizer", local_files_only=True),
        )
        encoder = _load(
            checkpoint,
            "text_encoder",
            lambda: encoder_class.from_pretrained(
                folder,
                subfolder="text_encoder",
                dtype=dtype,  # transformers 5 name (torch_dtype is deprecated there)
                variant=checkpoint.variants["text_encoder"],
                use_safetensors=checkpoint.formats["text_encoder"] == "safetensors",
                local_files_only=True,
                **options,
            ),
        )
        return tokenizer, materialised(encoder, f"{checkpoint.name}/text_encoder").eval()

    return load


def _load_wan(
    checkpoint: Checkpoint,
    device: torch.device,
    dtype: torch.dtype,
    num_frames: int,
    sds: FlowSDSConfig,
    resolution: tuple[int, int] | None,
    checkpointing: str,
) -> WanPrior:
    """A :class:`WanPrior` from a WanPipeline folder; the umT5 encoder is only loaded to embed prompts."""
    import json

    from diffusers import AutoencoderKLWan, WanTransformer3DModel
    from transformers import AutoTokenizer, UMT5EncoderModel

    from livesketch.prior.logs import quiet_libraries
    from livesketch.prior.wan_prior import WanPrior

    quiet_libraries()
    folder = checkpoint.folder
    scheduler = json.loads((folder / "scheduler" / "scheduler_config.json").read_text(encoding="utf-8"))
    if scheduler.get("num_train_timesteps", FLOW_TIMESTEPS) != FLOW_TIMESTEPS:
        raise PriorError(
            f"prior {checkpoint.name}'s scheduler has {scheduler['num_train_timesteps']!s:.20} timesteps; "
            f"livesketch's flow SDS passes the transformer 1000 s (a {FLOW_TIMESTEPS}-step schedule)"
        )
    transformer = _component(checkpoint, WanTransformer3DModel, "transformer", device, dtype)
    vae = _component(checkpoint, AutoencoderKLWan, "vae", device, dtype)

    return WanPrior(
        name=checkpoint.name,
        transformer=transformer,
        vae=vae,
        text_encoder=_text_encoder_loader(checkpoint, AutoTokenizer, UMT5EncoderModel, dtype),
        resolution=resolution or recommended_resolution(folder) or WAN_RESOLUTION,
        num_frames=num_frames,
        sds=sds,
        checkpointing=checkpointing,
    )
