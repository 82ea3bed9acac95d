"""``livesketch batch JOBS.jsonl -o OUT [--ray auto|ADDRESS] [--gpus-per-job N]``: many animations.

A progress bar over the jobs (with its ETA); at the end one line of counts. The exit status is 0
when every job is done or skipped, 1 when some failed (their reasons are in OUT/summary.jsonl and
OUT/index.html), 2 for a jobs file that cannot be used.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``batch``."""
    p = subparsers.add_parser(
        "batch", help="animate (or fit) every job of a JSON-lines file, resumably, optionally on Ray"
    )
    p.add_argument(
        "jobs", type=Path, help="one JSON object per line: sketch, prompt, optional prior / reference, config fields"
    )
    p.add_argument("-o", "--out", type=Path, required=True, metavar="OUT_DIR", help="job i writes OUT_DIR/i/")
    p.add_argument(
        "--ray",
        default=None,
        metavar="auto|ADDRESS",
        help="one Ray task per job: auto (running or new local cluster) or a cluster address",
    )
    p.add_argument("--gpus-per-job", type=float, default=1.0, help="GPUs per job on a cluster with GPUs (default 1)")
    p.set_defaults(func=_batch)


def _batch(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from livesketch.batch import load_jobs, run_batch
    from livesketch.batch.cluster import check_address
    from livesketch.batch.run import output_folder
    from livesketch.errors import LiveSketchError

    jobs = load_jobs(args.jobs)
    if args.gpus_per_job <= 0:
        raise LiveSketchError("--gpus-per-job must be above 0 (fractions share a GPU)")
    output_folder(args.out)  # an OUT that cannot be a folder, or a cluster that does not answer: said before the bar
    if args.ray is not None:
        check_address(args.ray)
    counts = {"done": 0, "skipped": 0, "failed": 0}
    with tqdm(total=len(jobs), desc="batch", unit="job", file=sys.stderr, dynamic_ncols=True) as bar:

        def on_record(r: dict) -> None:
            counts[r["status"]] += 1
            bar.set_postfix(counts, refresh=False)
            bar.update(1)

        run_batch(jobs, args.out, ray=args.ray, gpus_per_job=args.gpus_per_job, on_record=on_record)
    print(f"{counts['done']} done, {counts['skipped']} skipped, {counts['failed']} failed: {args.out / 'index.html'}")
    return 1 if counts["failed"] else 0
