"""``livesketch bench gpu``: every GPU check in one command and one JSON line (a few minutes).

1. ``raster_agreement``: the rasterizer on the CPU and on CUDA, same points: largest pixel
   difference and the relative difference of the point gradients.
2. ``raster``: ``bench raster --device cuda`` (24 frames, 256 px; goal < 3 ms forward+backward).
3. ``sds``: ``bench sds --arch modelscope`` per recipe (and ``fast`` with TAESD): ms per step and
   ``torch.cuda.max_memory_allocated``, encoder checkpointing left to ``auto``.
4. ``animate``: ``--steps`` steps of :func:`livesketch.animate` per recipe on a full-size
   ModelScope at random weights built on the GPU (text encoder included), the whole optimiser
   loop as users run it; ms per step extrapolated to the recipe's steps.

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
    result["wall_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(result))
    return 0
