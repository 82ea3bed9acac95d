"""``livesketch bench fit``: time ``fit`` following a cairo-rendered reference of known motion.

The reference is the sketch under a per-frame translation and rotation about its centre, drawn by
cairosvg (not the project's rasterizer), so the benchmark also reports how close the fit came: the
mean control-point error in canvas pixels. The goal it is held to is 300 steps of 8 frames at
256 px within 60 s of CPU time on one core.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench fit``."""
    p = subparsers.add_parser("fit", help="time fit() following a reference video of known motion")
    p.add_argument("--sketch", type=Path, default=None, help="SVG to fit (default: as bench raster)")
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--frames", type=int, default=8)
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    p.set_defaults(func=run)


def known_motion(points: np.ndarray, centre: np.ndarray, frames: int) -> np.ndarray:
    """(F, N, 2): a swing of up to 0.1 rad about ``centre`` and a drift of up to 8 px."""
    out = []
    for f in range(frames):
        phase = 2 * np.pi * f / frames
        theta = 0.1 * np.sin(phase)
        rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        out.append((points - centre) @ rot.T + centre + [8 * np.sin(phase), 4 * np.cos(phase) - 4])
    return np.stack(out)


def run(args: argparse.Namespace) -> int:
    """Fit once and print one JSON line: wall and CPU seconds, ms per step, the error reached."""
    import torch

    import livesketch
    from livesketch.bench.raster import default_sketch
    from livesketch.optim.fit import FitConfig, fit
    from livesketch.raster.reference import cairo_render, sketch_svg

    if min(args.steps, args.frames, args.threads) < 1 or args.size < 8:
        raise livesketch.LiveSketchError("--steps, --frames and --threads must be at least 1 and --size at least 8")
    torch.set_num_threads(args.threads)
    path = args.sketch or default_sketch()
    sketch = livesketch.load_svg(path)
    truth = known_motion(sketch.points, sketch.centre(), args.frames)
    reference = np.stack([cairo_render(sketch_svg(sketch, p), args.size) for p in truth])
    config = FitConfig(steps=args.steps, frames=args.frames, size=args.size, device="cpu")
    wall, cpu = time.perf_counter(), time.process_time()
    animation = fit(sketch, (reference * 255).round().astype(np.uint8), config=config)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    error = np.linalg.norm(animation.frames - truth, axis=-1).mean()
    print(
        json.dumps(
            {
                "benchmark": "fit",
                "sketch": Path(path).name,
                "strokes": sketch.num_strokes,
                "steps": args.steps,
                "frames": args.frames,
                "size": args.size,
                "threads": torch.get_num_threads(),
                "wall_s": round(wall, 2),
                "cpu_s": round(cpu, 2),
                "ms_per_step": round(1000 * wall / args.steps, 1),
                "mean_error_px": round(float(error), 3),
                "goal_cpu_s": 60.0,
                "load_average_1min": round(os.getloadavg()[0], 2),
            }
        )
    )
    return 0
