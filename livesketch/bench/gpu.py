"""``livesketch bench gpu``: every GPU check in one command and one JSON line (a few minutes).

1. ``raster_agreement``: the rasterizer on the CPU and on CUDA, same points: largest pixel
   difference and the relative difference of the point gradients.
2. ``raster``: ``bench raster --device cuda`` (24 frames, 256 px; goal < 3 ms forward+backward).
3. ``sds``: ``bench sds --arch modelscope`` per recipe (and ``fast`` with TAESD): ms per step and
   ``torch.cuda.max_memory_allocated``, encoder checkpointing left to ``auto``.
4. ``animate``: ``--steps`` steps of :func:`livesketch.animate` per recipe on a full-size
   ModelScope at random weights built on the GPU (text encoder included), the whole optimiser
   loop as users run it; ms per step extrapolated to the recipe's steps.
5. ``wan``: the same for a full-size Wan 2.1 T2V 1.3B at random weights in bfloat16 (umT5-XXL
   included: the prompt is embedded first, its peak reported apart, and the encoder released), with
   the Wan family's recommended settings (fast recipe, 17 frames, flow SDS), at 256 x 256 with the
   VAE checkpointed chunk by chunk (the configuration ``bench flops`` puts under 10 PFLOP and 8 GB)
   and at the recommended 480 x 480 with checkpointing left to ``auto``.

On a machine without CUDA it exits 2 with one line.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import statistics
import time

from livesketch.errors import LiveSketchError
from livesketch.optim.recipes import RECIPES


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench gpu``."""
    p = subparsers.add_parser(
        "gpu", help="run every GPU check (rasterizer, SDS per recipe, animate) and print one JSON line"
    )
    p.add_argument("--steps", type=int, default=20, help="animate steps timed per recipe (default 20)")
    p.add_argument("--device", default="cuda", help="cuda or cuda:N (default cuda)")
    p.set_defaults(func=run)


def raster_agreement(device) -> dict:
    """CPU vs ``device`` on the benchmark sketch: max pixel difference, gradient relative difference."""
    import torch

    from livesketch.bench.sds import bench_sketch
    from livesketch.raster import Rasterizer

    sketch = bench_sketch()
    rasterizer = Rasterizer(sketch, size=256)
    gen = torch.Generator().manual_seed(0)
    points = torch.as_tensor(sketch.points, dtype=torch.float32)[None] + torch.randn(
        (24, sketch.num_points, 2), generator=gen
    )
    weight = torch.rand((24, 3, 256, 256), generator=gen)
    out = {}
    for where in ("cpu", device):
        p = points.to(where).requires_grad_(True)
        frames = rasterizer(p)
        (frames * weight.to(where)).sum().backward()
        out[str(where)] = (frames.detach().cpu(), p.grad.cpu())
    (f_cpu, g_cpu), (f_gpu, g_gpu) = out.values()
    return {
        "max_pixel_diff": float((f_cpu - f_gpu).abs().max()),
        "grad_rel_diff": float((g_cpu - g_gpu).norm() / g_cpu.norm().clamp_min(1e-12)),
    }


def _captured(fn, args: argparse.Namespace) -> dict:
    """The JSON line a ``bench`` command prints, as a dict."""
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        fn(args)
    return json.loads(buffer.getvalue().strip().splitlines()[-1])


def animate_steps(recipe: str, steps: int, device) -> dict:
    """``steps`` steps of animate on random-weight ModelScope; ms per step and the extrapolation."""
    import torch

    from livesketch.bench.random_prior import random_prior
    from livesketch.bench.sds import bench_sketch
    from livesketch.optim.animate import animate
    from livesketch.optim.config import AnimateConfig

    torch.cuda.empty_cache()
    torch.cuda.reset_peak_memory_stats(device)
    plan = RECIPES[recipe]
    t0 = time.perf_counter()
    prior = random_prior(
        "modelscope", device=device, dtype=torch.float16, frames=24, chunk_size=plan.encoder_chunk, text_encoder=True
    )
    build_s = time.perf_counter() - t0
    config = AnimateConfig(recipe=recipe, steps=steps, device=str(device), checkpoint_every=10**9)
    animation = animate(bench_sketch(), "A cat is dancing.", prior=prior, config=config)
    per_step = animation.info["timings_ms"]["per_step"][1:]  # the first step pays cuDNN's search
    ms = statistics.median(per_step)
    result = {
        "recipe": recipe,
        "steps_timed": len(per_step),
        "ms_per_step": round(ms, 1),
        "animation_s": round(ms * plan.steps / 1000.0, 1),
        "build_s": round(build_s, 1),
        "checkpointed": prior.checkpointed,
        "peak_gpu_mb": round(torch.cuda.max_memory_allocated(device) / 2**20, 1),
    }
    del prior, animation
    return result


#: (resolution, checkpointing) of the Wan runs
WAN_RUNS = (((256, 256), "on"), ((480, 480), "auto"))


def wan_animate(steps: int, device, resolution: tuple[int, int], checkpointing: str, arch: str = "wan") -> dict:
    """``steps`` steps of animate on a random-weight Wan prior at ``resolution``: ms per step, the
    extrapolated animation, and on CUDA the peak memory of the prompt's embedding and of the steps
    (``arch`` ``wan-tiny`` runs the same code on a CPU, for tests)."""
    import torch

    from livesketch.bench.random_prior import random_prior
    from livesketch.bench.sds import bench_sketch
    from livesketch.optim.animate import animate
    from livesketch.optim.config import AnimateConfig
    from livesketch.prior.recommended import family_settings

    device = torch.device(device)
    cuda = device.type == "cuda"

    def peak_mb() -> float | None:
        return round(torch.cuda.max_memory_allocated(device) / 2**20, 1) if cuda else None

    if cuda:
        torch.cuda.empty_cache()
        torch.cuda.reset_peak_memory_stats(device)
    settings = family_settings("wan")["animate"]
    t0 = time.perf_counter()
    prior = random_prior(
        arch,
        device=device,
        dtype=torch.bfloat16 if cuda else torch.float32,
        frames=settings["frames"],
        checkpointing=checkpointing,
        text_encoder=True,
        resolution=resolution,
    )
    build_s = time.perf_counter() - t0
    prompt = "A cat is dancing."
    prior.encode_prompt(prompt)  # embedded once, the text encoder released; animate reuses it
    prompt_peak = peak_mb()
    if cuda:
        torch.cuda.reset_peak_memory_stats(device)
    config = AnimateConfig(**{**settings, "steps": steps, "device": str(device), "checkpoint_every": 10**9})
    animation = animate(bench_sketch(), prompt, prior=prior, config=config)
    per_step = animation.info["timings_ms"]["per_step"][1:] or animation.info["timings_ms"]["per_step"]
    ms = statistics.median(per_step)
    result = {
        "resolution": list(resolution),
        "frames": config.frames,
        "recipe": config.recipe,
        "steps_timed": len(per_step),
        "ms_per_step": round(ms, 1),
        "animation_s": round(ms * settings["steps"] / 1000.0, 1),
        "build_s": round(build_s, 1),
        "checkpointed": prior.checkpointed,
        "peak_prompt_gpu_mb": prompt_peak,
        "peak_gpu_mb": peak_mb(),
    }
    del prior, animation
    return result


def run(args: argparse.Namespace) -> int:
    """Run the checks in order and print one JSON line."""
    import torch

    from livesketch.bench import raster, sds
    from livesketch.devices import resolve_device

    if not torch.cuda.is_available():
        raise LiveSketchError(
            "bench gpu needs a CUDA GPU and a CUDA build of torch; this machine has none "
            "(bench flops counts the costs without one)"
        )
    device = resolve_device(args.device)
    t0 = time.perf_counter()
    result = {
        "bench": "gpu",
        "device_name": torch.cuda.get_device_name(device),
        "torch": torch.__version__,
        "cuda": torch.version.cuda,
        "raster_agreement": raster_agreement(device),
    }
    raster_args = argparse.Namespace(device="cuda", frames=24, size=256, sketch=None, repeat=20, threads=1)
    result["raster"] = _captured(raster.run, raster_args)
    runs = [(r, "vae") for r in RECIPES] + [("fast", "taesd")]
    result["sds"] = []
    for recipe, encoder in runs:
        torch.cuda.empty_cache()
        result["sds"].append(sds.measure("modelscope", device=str(device), recipe=recipe, encoder=encoder, repeat=3))
    result["animate"] = [animate_steps(r, args.steps, device) for r in RECIPES]
    result["wan"] = [wan_animate(args.steps, device, side, policy) for side, policy in WAN_RUNS]
    result["wall_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(result))
    return 0
