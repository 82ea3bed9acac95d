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
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

from livesketch.batch.jobs import BatchJob
from livesketch.errors import LiveSketchError, one_line

PARTIAL = ".partial"
JOB_JSON = "job.json"
FINGERPRINT = "fingerprint"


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
    done = out / str(job.index) / JOB_JSON
    try:
        saved = json.loads(done.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if saved.get("fingerprint") != job.fingerprint():
        return None
    return record(job, "skipped", outputs=saved.get("outputs", []))


def run_job(job: BatchJob, out: str | Path) -> dict:
    """Run ``job`` to completion (or resume it) and return its record; job failures are recorded, not raised."""
    out = Path(out)
    final = out / str(job.index)
    skipped = finished(job, out)
    if skipped is not None:
        return skipped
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
        write_atomic(partial / JOB_JSON, json.dumps({**done, "fingerprint": job.fingerprint()}, indent=1) + "\n")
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
    """``OUT/.partial/<i>/`` for this fingerprint (a stale one, of other inputs, is emptied first)."""
    partial = out / PARTIAL / str(job.index)
    mark = partial / FINGERPRINT
    fingerprint = job.fingerprint()
    if partial.exists() and (not mark.is_file() or mark.read_text(encoding="utf-8") != fingerprint):
        shutil.rmtree(partial)
    partial.mkdir(parents=True, exist_ok=True)
    mark.write_text(fingerprint, encoding="utf-8")
    return partial


def _optimise(job: BatchJob, folder: Path) -> None:
    """``animate`` or ``fit`` into ``folder``, resuming from its checkpoint when there is one."""
    if job.kind == "fit":
        from livesketch.optim.fit import fit

        fit(job.sketch, job.reference, config=job.config, out_dir=folder, resume=True)
        return
    from livesketch.optim.animate import animate
    from livesketch.prior.cache import cached_prior

    prior = cached_prior(job.prior, str(job.config.resolved_device()), job.config.frames)
    animate(job.sketch, job.prompt, prior=prior, config=job.config, out_dir=folder, resume=True)


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename: readers never see half of it."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
