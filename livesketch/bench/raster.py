"""``livesketch bench raster``: our rasterizer's forward and forward+backward against cairosvg.

Prints one JSON line. ``peak_mb`` is the memory one forward+backward of all frames needs on top
of what was allocated before it, measured on the first (cold) call: on CUDA from
``torch.cuda.max_memory_allocated``; on CPU (where tracemalloc cannot see torch's allocator) from
the resident set size sampled every 0.5 ms in a thread. ``process_peak_rss_mb`` is the whole
process's lifetime peak RSS from ``getrusage`` (Python, torch and cairosvg included). By default
torch gets one thread, as cairosvg renders on one core (``--threads`` changes it). Timings are
medians over ``--repeat`` runs after a warm-up; cairosvg's forward is ``svg2png`` (parse, render
and PNG encoding) of frame SVGs with the same moving points, in the same process.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SHARED_SKETCH = ROOT.parent / "shared" / "sketches" / "livesketch" / "butterfly_3_scaled1.svg"
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench raster``."""
    p = subparsers.add_parser("raster", help="time the differentiable rasterizer against cairosvg")
    p.add_argument("--device", choices=("cpu", "cuda"), default="cpu")
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--size", type=int, default=256)
    p.add_argument(
        "--sketch",
        type=Path,
        default=None,
        help="SVG to render (default: a shared paper sketch, else a project example)",
    )
    p.add_argument("--repeat", type=int, default=5, help="timed repetitions; the median is reported")
    p.add_argument(
        "--threads", type=int, default=1, help="torch CPU threads (default 1: cairosvg renders on one core too)"
    )
    p.set_defaults(func=run)


def default_sketch() -> Path:
    """A shared paper sketch when ../shared is present, else the first project example."""
    if SHARED_SKETCH.is_file():
        return SHARED_SKETCH
    examples = sorted(EXAMPLES.glob("*.svg"))
    if not examples:
        from livesketch.errors import LiveSketchError

        raise LiveSketchError("no sketch to benchmark; pass --sketch PATH to an SVG")
    return examples[0]


def moving_frames(points: np.ndarray, frames: int) -> np.ndarray:
    """(F, N, 2) the sketch's points drifting a few px, differently per point, frame to frame."""
    phase = np.arange(len(points))[:, None] * np.array([0.7, 1.3])
    t = np.arange(frames)[:, None, None] * (2 * np.pi / max(frames, 1))
    return points[None] + 2.0 * np.sin(t + phase[None])


def _rss() -> int:
    """Current resident set size in bytes (Linux /proc; 0 elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:
        return 0


class _PeakRSS:
    """Samples the RSS in a thread (torch kernels release the GIL, so sampling keeps running)."""

    def __enter__(self) -> _PeakRSS:
        self.base = _rss()
        self.peak = self.base
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()
        return self

    def _sample(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, _rss())
            time.sleep(0.0005)

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, _rss())


def run(args: argparse.Namespace) -> int:
    """Measure and print one JSON line."""
    import torch

    import livesketch
    from livesketch.raster import Rasterizer
    from livesketch.raster.reference import sketch_svg

    if args.threads < 1:
        raise livesketch.LiveSketchError("--threads must be at least 1")
    torch.set_num_threads(args.threads)
    if args.frames < 1 or args.size < 1 or args.repeat < 1:
        raise livesketch.LiveSketchError("--frames, --size and --repeat must be at least 1")
    if args.device == "cuda" and not torch.cuda.is_available():
        raise livesketch.LiveSketchError("CUDA is not available here; run with --device cpu")
    path = args.sketch or default_sketch()
    sketch = livesketch.load_svg(path)
    frames_np = moving_frames(sketch.points, args.frames)
    device = torch.device(args.device)
    sync = torch.cuda.synchronize if device.type == "cuda" else (lambda: None)
    points = torch.tensor(frames_np, dtype=torch.float32, device=device)
    weight = torch.rand((args.frames, 3, args.size, args.size), generator=torch.Generator().manual_seed(0)).to(device)
    raster = Rasterizer(sketch, args.size)

    def forward() -> None:
        with torch.no_grad():
            raster(points)
        sync()

    def forward_backward() -> None:
        p = points.clone().requires_grad_(True)
        (raster(p) * weight).sum().backward()
        sync()

    def timed(fn) -> float:
        fn()  # warm-up
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        return 1000 * statistics.median(times)

    # Memory first, on a cold process: afterwards the C allocator keeps freed pages mapped.
    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats()
        forward_backward()
        peak_mb = (torch.cuda.max_memory_allocated() - torch.cuda.memory_allocated()) / 2**20
    else:
        with _PeakRSS() as mem:
            forward_backward()
        peak_mb = (mem.peak - mem.base) / 2**20
    fwd_ms = timed(forward)
    fwd_bwd_ms = timed(forward_backward)
    process_peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    import cairosvg

    # cairo's forward: parse + render + PNG encode (svg2png has no raw-pixel output).
    svgs = [sketch_svg(sketch, f).encode() for f in frames_np]

    def cairo() -> None:
        for svg in svgs:
            cairosvg.svg2png(bytestring=svg, output_width=args.size, output_height=args.size)

    cairo_ms = timed(cairo)
    print(
        json.dumps(
            {
                "benchmark": "raster",
                "device": args.device,
                "frames": args.frames,
                "size": args.size,
                "strokes": sketch.num_strokes,
                "sketch": Path(path).name,
                "threads": torch.get_num_threads(),
                "forward_ms": round(fwd_ms, 2),
                "forward_backward_ms": round(fwd_bwd_ms, 2),
                "peak_mb": round(peak_mb, 1),
                "process_peak_rss_mb": round(process_peak_mb, 1),
                "cairosvg_forward_ms": round(cairo_ms, 2),
                "ratio_fwd_bwd_to_cairo": round(fwd_bwd_ms / cairo_ms, 3),
                "load_average_1min": round(os.getloadavg()[0], 2),
            }
        )
    )
    return 0
