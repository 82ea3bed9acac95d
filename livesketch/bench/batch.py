"""``livesketch bench batch``: jobs per minute of one batch run sequentially and as Ray tasks.

The jobs are small animations of the bundled examples with the tiny prior (made in a temporary
folder), so the figure measures the batch machinery and the per-job work (prior scoring, render,
export), not a real model. Sequential runs in this process with torch's default threads; Ray runs
one task per job on a local cluster of ``--cpus`` CPUs (one CPU and one torch thread per task).
Ray's start-up is timed apart from the batch; worker processes starting and loading the prior are
part of the batch's time, as they are in real use.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from livesketch.errors import LiveSketchError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``batch`` benchmark."""
    parser = subparsers.add_parser("batch", help="jobs per minute: a small batch sequentially vs as Ray tasks")
    parser.add_argument("--jobs", type=int, default=8, help="jobs in the batch (default 8)")
    parser.add_argument("--steps", type=int, default=10, help="steps per job (default 10)")
    parser.add_argument("--frames", type=int, default=4, help="frames per job (default 4)")
    parser.add_argument("--size", type=int, default=64, help="render size per job (default 64)")
    parser.add_argument(
        "--cpus", type=int, default=os.cpu_count() or 1, help="CPUs of the local Ray cluster (default: all)"
    )
    parser.set_defaults(func=run)


def _jobs_file(folder: Path, prior: Path, args: argparse.Namespace) -> Path:
    sketches = sorted(EXAMPLES.glob("*.svg"))
    settings = {"steps": args.steps, "frames": args.frames, "size": args.size, "device": "cpu"}
    lines = [
        {"sketch": str(sketches[i % len(sketches)]), "prompt": "It moves.", "prior": str(prior), "seed": i, **settings}
        for i in range(args.jobs)
    ]
    path = folder / "jobs.jsonl"
    path.write_text("".join(json.dumps(line) + "\n" for line in lines), encoding="utf-8")
    return path


def run(args: argparse.Namespace) -> int:
    """Print one JSON line: wall seconds and jobs per minute of both modes."""
    if min(args.jobs, args.steps, args.frames, args.cpus) < 1 or args.size < 8:
        raise LiveSketchError("--jobs, --steps, --frames and --cpus must be at least 1 and --size at least 8")
    import ray

    from livesketch.batch import load_jobs, run_batch
    from livesketch.prior import make_tiny

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        jobs = load_jobs(_jobs_file(folder, make_tiny(folder / "tiny"), args))
        t0 = time.perf_counter()
        sequential = run_batch(jobs, folder / "sequential")
        seq_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        ray.init(num_cpus=args.cpus, include_dashboard=False, logging_level="WARNING", log_to_driver=False)
        start_s = time.perf_counter() - t0
        try:
            t0 = time.perf_counter()
            on_ray = run_batch(jobs, folder / "ray", ray="auto")
            ray_s = time.perf_counter() - t0
        finally:
            ray.shutdown()
    failed = sum(r["status"] != "done" for r in sequential + on_ray)
    print(
        json.dumps(
            {
                "benchmark": "batch",
                "jobs": args.jobs,
                "steps": args.steps,
                "frames": args.frames,
                "size": args.size,
                "ray_cpus": args.cpus,
                "sequential_s": round(seq_s, 2),
                "ray_s": round(ray_s, 2),
                "ray_start_s": round(start_s, 2),
                "sequential_jobs_per_min": round(60 * args.jobs / seq_s, 2),
                "ray_jobs_per_min": round(60 * args.jobs / ray_s, 2),
                "speedup": round(seq_s / ray_s, 2),
                "failed": failed,
            }
        )
    )
    return 0
