"""``livesketch bench sds``: one full SDS step with a real architecture at random weights.

A step is what the optimiser pays per iteration: render the frames from points that need
gradients, fit them to the backbone's resolution, VAE-encode with gradients (chunked,
checkpointed), run the UNet on [unconditional, conditional] without gradients, backward to the
points. Random weights cost the same as trained ones, so no download is needed. Prints one JSON
line: median ms per step after a warm-up, and peak memory (CUDA: ``max_memory_allocated``; CPU: the
process's peak RSS, model weights included).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import time

import numpy as np
import torch


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench sds``."""
    p = subparsers.add_parser("sds", help="time one SDS step (render, encode, UNet, backward) at random weights")
    p.add_argument("--arch", choices=("modelscope", "tiny"), default="modelscope")
    p.add_argument("--device", choices=("cpu", "cuda"), default="cuda" if torch.cuda.is_available() else "cpu")
    p.add_argument("--dtype", choices=("auto", "float16", "bfloat16", "float32"), default="auto")
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--size", type=int, default=256, help="render size in px (then fitted to the backbone's resolution)")
    p.add_argument("--chunk", type=int, default=4, help="frames per VAE-encoder chunk")
    p.add_argument("--repeat", type=int, default=3, help="timed steps after one warm-up; the median is reported")
    p.set_defaults(func=run)


def bench_sketch(strokes: int = 16, seed: int = 0):
    """A paper-like sketch: ``strokes`` single-cubic strokes of width 3 on a 256 canvas (seeded)."""
    from livesketch.sketch import Sketch

    rng = np.random.default_rng(seed)
    starts = rng.uniform(40, 216, size=(strokes, 1, 2))
    return Sketch.from_strokes(list(starts + rng.normal(0, 25, size=(strokes, 4, 2)).cumsum(axis=1)), width=3.0)


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def run(args: argparse.Namespace) -> int:
    """Build the prior at random weights, time ``repeat`` steps after a warm-up, print one JSON line."""
    from livesketch.prior.architecture import build_component
    from livesketch.prior.base import PromptEmbedding
    from livesketch.prior.diffusers_prior import DiffusersPrior
    from livesketch.prior.loading import native_resolution, resolve_device, resolve_dtype
    from livesketch.raster import Rasterizer

    device = resolve_device(args.device)
    dtype = resolve_dtype(args.dtype, device)
    unet = build_component(args.arch, "unet", device=device, dtype=dtype)
    vae = build_component(args.arch, "vae", device=device, dtype=dtype)
    prior = DiffusersPrior(
        name=f"{args.arch} (random weights)",
        unet=unet,
        vae=vae,
        scheduler=build_component(args.arch, "scheduler"),
        text_encoder=None,
        resolution=native_resolution(args.arch, unet, vae),
        num_frames=args.frames,
        chunk_size=args.chunk,
    )
    # The text encoder runs once per prompt, not per step: random embeddings of its shape suffice.
    shape = (1, 77, unet.config.cross_attention_dim)
    embedding = PromptEmbedding(cond=torch.randn(shape, device=device), uncond=torch.randn(shape, device=device))
    sketch = bench_sketch()
    rasterizer = Rasterizer(sketch, size=args.size)
    base = torch.as_tensor(sketch.points, dtype=torch.float32, device=device).expand(args.frames, -1, -1)
    generator = torch.Generator(device="cpu").manual_seed(0)

    def step() -> tuple[float, float, float]:
        """(wall ms of the whole step, wall ms of its forward render, process CPU ms of the step)."""
        points = base.clone().requires_grad_(True)
        _sync(device)
        cpu_start = time.process_time()
        start = time.perf_counter()
        frames = rasterizer(points)
        _sync(device)
        rendered = time.perf_counter()
        prior.sds_loss(frames, embedding, 30.0, generator).backward()
        _sync(device)
        if points.grad is None or not torch.isfinite(points.grad).all():
            raise RuntimeError("SDS step produced no finite gradient on the points")
        wall = time.perf_counter() - start
        return wall * 1000.0, (rendered - start) * 1000.0, (time.process_time() - cpu_start) * 1000.0

    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
    step()
    times, render_times, cpu_times = zip(*(step() for _ in range(max(1, args.repeat))))
    result = {
        "bench": "sds",
        "arch": args.arch,
        "device": str(device),
        "device_name": torch.cuda.get_device_name(device) if device.type == "cuda" else "cpu",
        "dtype": str(dtype).removeprefix("torch."),
        "frames": args.frames,
        "render_size": args.size,
        "resolution": list(prior.resolution),
        "chunk": args.chunk,
        "threads": torch.get_num_threads(),
        "ms_per_step": round(statistics.median(times), 1),
        "ms_all": [round(t, 1) for t in times],
        "render_forward_ms": round(statistics.median(render_times), 1),
        # CPU time of this process: on a shared machine wall time also counts waiting for a core
        "cpu_ms_per_step": round(statistics.median(cpu_times), 1),
    }
    if device.type == "cuda":
        result["peak_gpu_mb"] = round(torch.cuda.max_memory_allocated(device) / 2**20, 1)
    else:
        result["peak_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    print(json.dumps(result))
    return 0
