"""``livesketch bench flops``: what an animation costs, counted with the real architecture, no GPU.

One pass of a recipe is run the way ``animate`` runs it, under :class:`~livesketch.bench.cost.CostMode`:

- ``render``: the displacement field and the rasterizer (and the augmentation), on the CPU with
  real tensors (binning depends on the points), for a paper-like sketch of 16 cubic strokes;
- ``encode``: the VAE (or TAESD) encoder, on ``meta`` tensors at the run dtype and the recipe's
  chunking, with gradients for the recipe's ``encoder_grad_frames`` (or ``--encoder-grad-frames``)
  frames and without for the others;
- ``unet``: noise, the UNet (for ``--arch wan``: the transformer, with flow-matching SDS) on
  [unconditional, conditional] without gradients, guidance and the SDS surrogate, on ``meta``
  tensors;
- ``backward``: through the encoder for the frames with gradients (recomputing it when
  checkpointed) and the rasterizer and field; ``backward_parts`` splits it;
- ``optimizer``: Adam, counted by hand at :data:`ADAM_FLOPS_PER_PARAM` per parameter stepped.

A step is the recipe's passes; the animation is ``steps`` steps (the prompt's text encoding,
once per run, is left out: 0.05 TFLOP). ``peak_gb`` is the peak of live tensor bytes over a pass
(weights, field, Adam state, activations; see cost.py for how it is tracked).
``h100_bound_s`` is the animation's FLOPs at an H100's 989 TFLOPS dense fp16/bf16 peak: no run
can be faster; real ones reach a fraction of it.

For the Wan family (``--arch wan``, Wan 2.1 T2V 1.3B; ``wan-tiny`` for tests) the defaults are the
family's recommended settings (``configs/wan/livesketch.json``: the ``fast`` recipe, 17 frames,
480 x 480) in bfloat16; ``--resolution`` scores at another size. Its causal VAE encodes the clip
in one call (frame 0, then four at a time), so ``chunk`` is null and every frame has encoder
gradients; the prompt's umT5 encoding, once per run, is left out as ModelScope's is.
"""

from __future__ import annotations

import argparse
import json

from livesketch.optim.recipes import RECIPES

ARCHES = ("modelscope", "tiny", "wan", "wan-tiny")

#: dense fp16/bf16 tensor-core peak of an H100 SXM, FLOP/s
H100_FLOPS = 989e12
#: Adam per parameter: m = b1 m + (1 - b1) g (3), v = b2 v + (1 - b2) g^2 (4), the bias-corrected
#: step lr * m_hat / (sqrt(v_hat) + eps) and its subtraction (5)
ADAM_FLOPS_PER_PARAM = 12
PARTS = ("render", "encode", "unet", "backward", "optimizer")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench flops``."""
    p = subparsers.add_parser("flops", help="count the FLOPs and peak memory of an animation (meta device, no GPU)")
    p.add_argument("--arch", choices=ARCHES, default="modelscope")
    p.add_argument("--frames", type=int, default=None, help="default 24, Wan's recommended 17")
    p.add_argument("--size", type=int, default=256, help="render size in px (default 256)")
    p.add_argument(
        "--resolution",
        type=_resolution,
        default=None,
        metavar="HxW",
        help="size the prior scores at, e.g. 256x256 (default: the architecture's, Wan's recommended 480x480)",
    )
    p.add_argument("--recipe", choices=tuple(RECIPES), default=None, help="default paper, Wan's recommended fast")
    p.add_argument("--encoder", choices=("vae", "taesd"), default="vae")
    p.add_argument(
        "--dtype", choices=("float16", "bfloat16", "float32"), default=None, help="default float16, bfloat16 for Wan"
    )
    p.add_argument(
        "--checkpointing",
        choices=("on", "off"),
        default="off",
        help="recompute the encoder in the backward pass (default off: what auto picks on a big GPU)",
    )
    p.add_argument(
        "--encoder-grad-frames",
        type=int,
        default=None,
        metavar="K",
        help="encoder gradients for K of the frames (default: the recipe's; the frame count: all)",
    )
    p.set_defaults(func=run)


def _resolution(text: str) -> tuple[int, int]:
    """``HxW`` -> (H, W)."""
    height, sep, width = text.lower().partition("x")
    if not (sep and height.isdigit() and width.isdigit() and 8 <= int(height) <= 4096 and 8 <= int(width) <= 4096):
        raise argparse.ArgumentTypeError(
            f"resolution must be HxW with sides 8 to 4096, e.g. 256x256, not {text[:40]!r}"
        )
    return (int(height), int(width))


def family_defaults(arch: str) -> dict:
    """frames, recipe and dtype ``count`` uses when not told: the paper's for ModelScope, the
    family's recommended ones for Wan."""
    from livesketch.prior.architecture import ARCH_FAMILY

    if ARCH_FAMILY[arch] != "wan":
        return {"frames": 24, "recipe": "paper", "dtype": "float16"}
    from livesketch.prior.recommended import family_settings

    animate = family_settings("wan")["animate"]
    return {"frames": animate["frames"], "recipe": animate["recipe"], "dtype": "bfloat16"}


def count(
    arch: str = "modelscope",
    *,
    frames: int | None = None,
    size: int = 256,
    recipe: str | None = None,
    encoder: str = "vae",
    dtype: str | None = None,
    checkpointing: str = "off",
    encoder_grad_frames: int | None = None,
    resolution: tuple[int, int] | None = None,
) -> dict:
    """Count one pass of ``recipe`` and scale it to a step and an animation; the JSON-ready dict
    (``encoder_grad_frames`` None: the recipe's; frames, recipe, dtype None: :func:`family_defaults`)."""
    import torch

    from livesketch.bench.cost import CostMode, ToMeta, fused_attention, storage_bytes
    from livesketch.bench.random_prior import random_prior
    from livesketch.bench.sds import bench_sketch
    from livesketch.errors import LiveSketchError
    from livesketch.optim.augment import augment as augment_frames
    from livesketch.optim.config import AnimateConfig
    from livesketch.optim.passes import build_field, field_groups
    from livesketch.prior.architecture import ARCH_FAMILY
    from livesketch.prior.base import PromptEmbedding
    from livesketch.prior.flow_sds import flow_score_distillation
    from livesketch.prior.sds import score_distillation
    from livesketch.raster import Rasterizer

    defaults = family_defaults(arch)
    frames = frames if frames is not None else defaults["frames"]
    recipe = recipe if recipe is not None else defaults["recipe"]
    dtype = dtype if dtype is not None else defaults["dtype"]
    wan = ARCH_FAMILY[arch] == "wan"
    if wan and (encoder != "vae" or encoder_grad_frames is not None):
        raise LiveSketchError("a Wan prior encodes with its own causal VAE, every frame with gradients")
    plan = RECIPES[recipe]
    grad_frames = encoder_grad_frames if encoder_grad_frames is not None else plan.encoder_grad_frames
    torch_dtype = getattr(torch, dtype)
    prior = random_prior(
        arch,
        device="meta",
        dtype=torch_dtype,
        frames=frames,
        encoder=encoder,
        chunk_size=plan.encoder_chunk,
        checkpointing=checkpointing,
        resolution=resolution,
    )
    if wan:
        denoiser, tokens, width = prior.transformer, prior.text_tokens, prior.transformer.config.text_dim
        grad_frames = None
    else:
        denoiser, tokens, width = prior.unet, 77, prior.unet.config.cross_attention_dim
        prior.grad_frames = grad_frames
    sketch = bench_sketch()
    config = AnimateConfig(recipe=recipe, frames=frames, size=size, device="cpu")
    field_ = build_field(sketch, config)
    groups = field_groups(field_, config.local_lr(), config.lr_global)
    stepped = [sum(p.numel() for ps, _ in groups[pp.name] for p in ps) for pp in plan.passes]
    field_params = sum(p.numel() for p in field_.parameters())
    shape = (1, tokens, width)
    embedding = PromptEmbedding(
        torch.empty(shape, device="meta", dtype=torch_dtype), torch.empty(shape, device="meta", dtype=torch_dtype)
    )
    rasterizer = Rasterizer(sketch, size=size)

    def score(latents):
        if wan:
            return flow_score_distillation(latents, prior.predict_velocity, embedding, 30.0, prior.sds).loss
        return score_distillation(latents, prior.predict_noise, embedding, 30.0, prior.scheduler, prior.sds).loss

    resident = [*denoiser.parameters(), *prior.vae.parameters(), *field_.parameters()]
    weights = storage_bytes(resident)
    # the field's gradient (fp32) and Adam's two moments per parameter and optimiser it is in
    mode = CostMode(resident, extra_bytes=4 * field_params + 4 * 2 * sum(stepped))
    generator = torch.Generator().manual_seed(0)
    with mode, fused_attention():
        mode.phase = "render"
        rendered = rasterizer(field_())
        rendered = augment_frames(rendered, generator) if config.augment else rendered
        images = ToMeta.apply(rendered)
        mode.phase = "encode"
        latents = prior.encode_frames(images)
        mode.phase = "unet"
        loss = score(latents)
        mode.phase = "backward"
        loss.backward()
    del loss, latents, images, rendered

    tflop = {
        "render": mode.total("render"),
        "encode": mode.total("encode"),
        "unet": mode.total("unet"),
        "backward": mode.total("backward"),
    }
    passes = len(plan.passes)
    per_step = {k: v * passes / 1e12 for k, v in tflop.items()}
    per_step["optimizer"] = ADAM_FLOPS_PER_PARAM * sum(stepped) / 1e12
    step_tflop = sum(per_step.values())
    animation_flop = step_tflop * 1e12 * plan.steps
    return {
        "bench": "flops",
        "arch": arch,
        "recipe": recipe,
        "encoder": encoder,
        "frames": frames,
        "render_size": size,
        "resolution": list(prior.resolution),
        "dtype": dtype,
        "chunk": None if wan else plan.encoder_chunk,
        "checkpointed": checkpointing == "on",
        "encoder_grad_frames": min(grad_frames or frames, frames),
        "steps": plan.steps,
        "passes_per_step": passes,
        "per_step_tflop": {k: _sig(per_step[k]) for k in PARTS},
        "backward_parts_tflop": {
            "encode": _sig(mode.total("backward", "meta") * passes / 1e12),
            "render": _sig(mode.total("backward", "cpu") * passes / 1e12),
        },
        "step_tflop": round(step_tflop, 3),
        "animation_pflop": round(animation_flop / 1e15, 3),
        "peak_gb": round(mode.peak / 1e9, 3),
        "peak_phase": mode.peak_phase,
        "weights_gb": round(weights / 1e9, 3),
        "peak_method": (
            "live tensor storages tracked per aten op (meta networks + CPU render), weights and Adam state included"
        ),
        "parameters": {
            "unet": sum(p.numel() for p in denoiser.parameters()),
            "encoder": sum(p.numel() for p in prior.vae.parameters()),
            "field": field_params,
        },
        "h100_bound_s": round(animation_flop / H100_FLOPS, 1),
    }


def _sig(x: float) -> float:
    """``x`` to 5 significant digits (TFLOP figures span 1e-7 to 1e2)."""
    return float(f"{x:.5g}")


def run(args: argparse.Namespace) -> int:
    """Print :func:`count`'s result as one JSON line."""
    keys = ("frames", "size", "recipe", "encoder", "dtype", "checkpointing", "encoder_grad_frames", "resolution")
    print(json.dumps(count(args.arch, **{k: getattr(args, k) for k in keys})))
    return 0
