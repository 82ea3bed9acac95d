"""Batch jobs as Ray tasks: one task per job, on whatever cluster ``--ray`` points at.

Resources: on a cluster with GPUs each task asks for ``gpus_per_job`` GPUs, otherwise for one CPU
(Ray then sets ``OMP_NUM_THREADS=1`` in the worker, so jobs do not fight over cores).

Worker reuse: the task function is registered with ``max_calls=0``, so a worker process runs task
after task (Ray's default for GPU tasks is one task per process, which would reload the prior for
every job), and the job loads its prior through :func:`livesketch.prior.cache.cached_prior`: once
per worker process. (Ray sets ``CUDA_VISIBLE_DEVICES`` for each task, but a process keeps the GPU
it first initialised CUDA on; with whole GPUs per job on a multi-GPU node a reused worker can
therefore land on a GPU another job uses. Not yet measured: no GPU cluster was at hand.)

Failures: a job's own failure (a broken SVG, a diverged run) comes back as a ``failed`` record and
is never retried. A worker that *dies* (killed, out of memory, a lost node) has its task retried
by Ray up to ``max_retries`` times; the retry resumes from the job's checkpoint in
``OUT/.partial/<i>/``. When the retries are spent the job is recorded as failed and the rest go on.

Every node must see ``OUT`` (and the sketches, references and local priors) at the same path: a
shared volume in a multi-node set-up.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from livesketch.batch.execute import PARTIAL, record, run_job
from livesketch.batch.jobs import BatchJob
from livesketch.errors import one_line

#: how many times Ray reruns a job whose worker died
MAX_RETRIES = 2


def task_resources(gpus_per_job: float) -> dict:
    """Ray resources of one job: ``gpus_per_job`` GPUs on a cluster that has GPUs, else one CPU."""
    from livesketch.batch.cluster import gpu_count

    if gpu_count() > 0:
        return {"num_gpus": gpus_per_job, "num_cpus": 1}
    return {"num_cpus": 1}


def run_on_ray(jobs: list[BatchJob], out: Path, *, gpus_per_job: float = 1.0) -> Iterator[dict]:
    """Submit every job as a task and yield their records as they finish (in finishing order)."""
    import ray

    remote = ray.remote(max_calls=0, max_retries=MAX_RETRIES, retry_exceptions=False)(run_job)
    options = task_resources(gpus_per_job)
    pending = {remote.options(**options).remote(job, str(out)): job for job in jobs}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        job = pending.pop(ready[0])
        yield _collect(ready[0], job, out)


def _collect(ref, job: BatchJob, out: Path) -> dict:
    import ray

    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as exc:  # an unexpected exception escaped the job
        return record(job, "failed", error=one_line(f"{type(exc.cause).__name__}: {exc.cause}"))
    except ray.exceptions.RayError as exc:  # the worker died on every try
        return record(
            job,
            "failed",
            error=f"its worker died {MAX_RETRIES + 1} times ({type(exc).__name__}); rerun the batch to resume from "
            f"{out / PARTIAL / str(job.index)}",
        )
