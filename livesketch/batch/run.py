"""``run_batch``: every job of a jobs file, sequentially in this process or as Ray tasks.

Jobs whose finished folder already carries their fingerprint are skipped before anything starts
(a rerun of a finished batch does not even start Ray). The rest run one after another here, or all
at once on the cluster; each record is reported as it arrives and ``summary.jsonl`` and
``index.html`` are brought up to date after every job.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from livesketch.batch.execute import finished, run_job
from livesketch.batch.jobs import BatchJob
from livesketch.batch.report import write_reports
from livesketch.errors import AnimationError


def run_batch(
    jobs: list[BatchJob],
    out: str | Path,
    *,
    ray: str | None = None,
    gpus_per_job: float = 1.0,
    on_record: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Run ``jobs`` into ``out`` (job i in ``out/i``) and return their records in job order.

    Args:
        jobs: from :func:`livesketch.batch.load_jobs`.
        out: the output folder (made if needed).
        ray: None runs the jobs here, one after another; ``"auto"`` (a running cluster, else a
            local one) or a Ray address runs one Ray task per job.
        gpus_per_job: GPUs each task asks for on a cluster with GPUs.
        on_record: hears every job's record as soon as it is known (a progress bar).
    """
    out = output_folder(out)
    records: list[dict] = []

    def report(r: dict) -> None:
        records.append(r)
        write_reports(out, jobs, records)
        if on_record is not None:
            on_record(r)

    todo = []
    for job in jobs:
        skipped = finished(job, out)
        if skipped is None:
            todo.append(job)
        else:
            report(skipped)
    if ray is None:
        for job in todo:
            report(run_job(job, out))
    elif todo:
        from livesketch.batch.cluster import connect
        from livesketch.batch.ray_tasks import run_on_ray

        connect(ray)
        for r in run_on_ray(todo, out, gpus_per_job=gpus_per_job):
            report(r)
    return sorted(records, key=lambda r: r["job"])


def output_folder(out: str | Path) -> Path:
    """``out`` resolved and made if needed, or one line saying why it cannot be (a file there, no access)."""
    out = Path(out).resolve()
    if out.exists() and not out.is_dir():
        raise AnimationError(f"the output folder {out} is a file, not a folder; give a folder path with -o")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        why = os.strerror(exc.errno) if exc.errno else type(exc).__name__
        raise AnimationError(
            f"cannot make the output folder {out} ({why}); give a folder you can write with -o"
        ) from None
    return out
