"""Run one batch job in this process, so that nothing finished is ever lost or rewritten.

The same function is the unit of work in both modes: called in a loop by the sequential mode, and
shipped as a Ray task (one per job) by :mod:`livesketch.batch.cluster`.

Folders. A job works in ``OUT/.partial/<i>/`` (its checkpoint, then the usual outputs of
``livesketch animate`` / ``fit``, written there by the library's own ``out_dir``); only when
everything is written does it add ``job.json`` (its record and fingerprint) and *rename* the folder
to ``OUT/<i>/``. A rename is atomic, so ``OUT/<i>/`` is either absent or complete. A finished
folder is never touched again: a rerun whose fingerprint matches skips the job, one whose
fingerprint differs fails that job and says so. A job that stopped half-way (a crash, a killed
worker, Ctrl-C) left its checkpoint in the partial folder and resumes from it, as long as the
fingerprint there still matches; a stale partial folder is discarded.

Links. Nothing outside OUT is read, written or deleted through a symbolic link inside it: a link at
``.partial`` or at a partial folder (or anywhere in one) is removed, never followed, and a link at
``OUT/<i>/`` fails that job, whatever it points at (:mod:`livesketch.files`).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from livesketch.batch.jobs import BatchJob
from livesketch.errors import LiveSketchError, one_line
from livesketch.files import read_inside, real_folder, remove, write_replacing

PARTIAL = ".partial"
JOB_JSON = "job.json"
FINGERPRINT = "fingerprint"
#: the largest job.json read back (a record and a fingerprint: a few hundred bytes)
MAX_JOB_JSON_BYTES = 1_000_000


def record(
    job: BatchJob, status: str, *, seconds: float = 0.0, error: str | None = None, outputs: list[str] | None = None
) -> dict:
    """One line of summary.jsonl."""
    return {
        "job": job.index,
        "status": status,
        "error": error,
        "seconds": round(seconds, 3),
        "prior": job.prior,
        "outputs": outputs or [],
    }


def finished(job: BatchJob, out: Path) -> dict | None:
    """The job's record marked ``skipped`` when ``OUT/<i>/`` holds its results, else None."""
    data = read_inside(out, out / str(job.index) / JOB_JSON, MAX_JOB_JSON_BYTES)
    try:
        saved = json.loads(data) if data is not None else None
    except (ValueError, RecursionError):
        return None
    if not isinstance(saved, dict) or saved.get("fingerprint") != job.fingerprint():
        return None
    outputs = saved.get("outputs", [])
    if not (isinstance(outputs, list) and all(isinstance(o, str) for o in outputs)):
        return None
    return record(job, "skipped", outputs=outputs)


def run_job(job: BatchJob, out: str | Path) -> dict:
    """Run ``job`` to completion (or resume it) and return its record; job failures are recorded, not raised."""
    out = Path(out)
    final = out / str(job.index)
    skipped = finished(job, out)
    if skipped is not None:
        return skipped
    if final.is_symlink():
        return record(
            job, "failed", error=f"{final} is a symbolic link, not a job folder; remove it or write to another folder"
        )
    if final.exists():
        return record(
            job,
            "failed",
            error=f"{final} holds results of other inputs or settings; move it away or write to another folder",
        )
    start = time.perf_counter()
    try:
        partial = _partial_folder(job, out)
        _optimise(job, partial)
        outputs = sorted(f"{job.index}/{p.name}" for p in partial.iterdir() if p.name != FINGERPRINT)
        done = record(job, "done", seconds=time.perf_counter() - start, outputs=outputs)
        write_replacing(partial / JOB_JSON, json.dumps({**done, "fingerprint": job.fingerprint()}, indent=1) + "\n")
        (partial / FINGERPRINT).unlink()
        os.rename(partial, final)
        return done
    except LiveSketchError as exc:
        return record(job, "failed", seconds=time.perf_counter() - start, error=one_line(str(exc)))
    except Exception as exc:  # a full disk, CUDA out of memory...: this job fails, the others go on
        return record(
            job, "failed", seconds=time.perf_counter() - start, error=one_line(f"{type(exc).__name__}: {exc}")
        )


def _partial_folder(job: BatchJob, out: Path) -> Path:
    """``OUT/.partial/<i>/`` for this fingerprint (a stale one, of other inputs, is removed first).

    A link at ``.partial`` or at the job's folder is removed (its target is kept); a folder with a
    link anywhere inside is stale, whatever its fingerprint says.
    """
    partial = real_folder(out / PARTIAL) / str(job.index)
    fingerprint = job.fingerprint()
    if not _resumable(out, partial, fingerprint):
        remove(partial)
    partial.mkdir(exist_ok=True)
    write_replacing(partial / FINGERPRINT, fingerprint)
    return partial


def _resumable(out: Path, partial: Path, fingerprint: str) -> bool:
    """Whether ``partial`` is a real folder of this fingerprint's job with no link anywhere in it."""
    mark = read_inside(out, partial / FINGERPRINT, len(fingerprint))
    if mark is None or mark.decode("utf-8", "replace") != fingerprint:
        return False
    for folder, dirs, names in os.walk(partial):
        if any(os.path.islink(os.path.join(folder, name)) for name in dirs + names):
            return False
    return True


def _optimise(job: BatchJob, folder: Path) -> None:
    """``animate`` or ``fit`` into ``folder``, resuming from its checkpoint when there is one."""
    if job.kind == "fit":
        from livesketch.optim.fit import fit

        fit(job.sketch, job.reference, config=job.config, out_dir=folder, resume=True)
        return
    from livesketch.optim.animate import animate
    from livesketch.prior.cache import cached_prior

    prior = cached_prior(job.prior, str(job.config.resolved_device()), job.config.frames)
    animate(
        job.sketch,
        job.prompt or None,
        groups=job.groups or None,
        prior=prior,
        config=job.config,
        out_dir=folder,
        resume=True,
    )
