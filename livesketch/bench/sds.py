"""``livesketch bench sds``: one optimisation step of a recipe with a real architecture at random weights.

A step is what the optimiser pays per iteration: for each of the recipe's passes, render the
frames from points that need gradients, fit them to the backbone's resolution, encode with
gradients (chunked, checkpointed when asked or when memory is short), run the UNet on
[unconditional, conditional] without gradients, backward to the points. Random weights cost the
same as trained ones, so no download is needed; the model is built directly in its run dtype on
the device. Prints one JSON line: median ms per step after a warm-up, and peak memory (CUDA:
``max_memory_allocated``; CPU: the process's peak RSS, model weights included).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import time

import numpy as np

from livesketch.optim.recipes import RECIPES


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench sds``."""
    p = subparsers.add_parser("sds", help="time one SDS step (render, encode, UNet, backward) at random weights")
    p.add_argument("--arch", choices=("modelscope", "tiny"), default="modelscope")
    p.add_argument("--device", default="auto", help="auto, cpu, cuda or cuda:N (default auto)")
    p.add_argument("--dtype", choices=("auto", "float16", "bfloat16", "float32"), default="auto")
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--size", type=int, default=256, help="render size in px (then fitted to the backbone's resolution)")
    p.add_argument("--recipe", choices=tuple(RECIPES), default="paper", help="passes per step and encoder chunking")
    p.add_argument("--encoder", choices=("vae", "taesd"), default="vae")
    p.add_argument("--checkpointing", choices=("auto", "on", "off"), default="auto")
    p.add_argument("--chunk", type=int, default=None, help="frames per encoder chunk (default: the recipe's)")
    p.add_argument("--repeat", type=int, default=3, help="timed steps after one warm-up; the median is reported")
    p.set_defaults(func=run)


def bench_sketch(strokes: int = 16, seed: int = 0):
    """A paper-like sketch: ``strokes`` single-cubic strokes of width 3 on a 256 canvas (seeded)."""
    from livesketch.sketch import Sketch

    rng = np.random.default_rng(seed)
    starts = rng.uniform(40, 216, size=(strokes, 1, 2))
    return Sketch.from_strokes(list(starts + rng.normal(0, 25, size=(strokes, 4, 2)).cumsum(axis=1)), width=3.0)


def _sync(device) -> None:
    import torch

    if device.type == "cuda":
        torch.cuda.synchronize(device)


def measure(
    arch: str,
    *,
    device: str = "auto",
    dtype: str = "auto",
    frames: int = 24,
    size: int = 256,
    recipe: str = "paper",
    encoder: str = "vae",
    checkpointing: str = "auto",
    chunk: int | None = None,
    repeat: int = 3,
) -> dict:
    """Build the random prior, time ``repeat`` steps of ``recipe`` after a warm-up; the result dict."""
    import torch

    from livesketch.bench.random_prior import random_prior
    from livesketch.prior.base import PromptEmbedding
    from livesketch.prior.loading import resolve_device, resolve_dtype
    from livesketch.raster import Rasterizer

    plan = RECIPES[recipe]
    device = resolve_device(device)
    torch_dtype = resolve_dtype(dtype, device)
    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
    prior = random_prior(
        arch,
        device=device,
        dtype=torch_dtype,
        frames=frames,
        encoder=encoder,
        chunk_size=chunk or plan.encoder_chunk,
        checkpointing=checkpointing,
    )
    unet = prior.unet
    # The text encoder runs once per prompt, not per step: random embeddings of its shape suffice.
    shape = (1, 77, unet.config.cross_attention_dim)
    embedding = PromptEmbedding(
        cond=torch.randn(shape, device=device, dtype=torch_dtype),
        uncond=torch.randn(shape, device=device, dtype=torch_dtype),
    )
    sketch = bench_sketch()
    rasterizer = Rasterizer(sketch, size=size)
    base = torch.as_tensor(sketch.points, dtype=torch.float32, device=device).expand(frames, -1, -1)
    generator = torch.Generator(device=device).manual_seed(0)

    def step() -> tuple[float, float, float]:
        """(wall ms of the whole step, wall ms of its forward renders, process CPU ms of the step)."""
        _sync(device)
        cpu_start = time.process_time()
        start = time.perf_counter()
        render = 0.0
        for _ in plan.passes:
            points = base.clone().requires_grad_(True)
            t0 = time.perf_counter()
            frames_ = rasterizer(points)
            _sync(device)
            render += time.perf_counter() - t0
            prior.sds_loss(frames_, embedding, 30.0, generator).backward()
            if points.grad is None or not torch.isfinite(points.grad).all():
                raise RuntimeError("SDS step produced no finite gradient on the points")
        _sync(device)
        wall = time.perf_counter() - start
        return wall * 1000.0, render * 1000.0, (time.process_time() - cpu_start) * 1000.0

    step()
    times, render_times, cpu_times = zip(*(step() for _ in range(max(1, repeat))))
    result = {
        "bench": "sds",
        "arch": arch,
        "recipe": recipe,
        "passes": len(plan.passes),
        "encoder": encoder,
        "checkpointed": prior.checkpointed,
        "device": str(device),
        "device_name": torch.cuda.get_device_name(device) if device.type == "cuda" else "cpu",
        "dtype": str(torch_dtype).removeprefix("torch."),
        "frames": frames,
        "render_size": size,
        "resolution": list(prior.resolution),
        "chunk": prior.chunk_size,
        "threads": torch.get_num_threads(),
        "ms_per_step": round(statistics.median(times), 1),
        "ms_all": [round(t, 1) for t in times],
        "render_forward_ms": round(statistics.median(render_times), 1),
        # CPU time of this process: on a shared machine wall time also counts waiting for a core
        "cpu_ms_per_step": round(statistics.median(cpu_times), 1),
        "animation_s": round(statistics.median(times) * plan.steps / 1000.0, 1),
    }
    if device.type == "cuda":
        result["peak_gpu_mb"] = round(torch.cuda.max_memory_allocated(device) / 2**20, 1)
    else:
        result["peak_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    return result


def run(args: argparse.Namespace) -> int:
    """Print :func:`measure`'s result as one JSON line."""
    keys = ("device", "dtype", "frames", "size", "recipe", "encoder", "checkpointing", "chunk", "repeat")
    print(json.dumps(measure(args.arch, **{k: getattr(args, k) for k in keys})))
    return 0
