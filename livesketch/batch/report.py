"""What a batch leaves beside the job folders: ``summary.jsonl`` and the ``index.html`` gallery.

Both are rewritten (atomically) after every finished job, so they are current while a long batch
runs. The gallery shows every done or skipped job's ``animation.svg`` in an ``<img>`` (SMIL plays
inside an image, scripts never run there) by a relative path, so it opens from disk and moves with
the folder. Every string put into the page is escaped.
"""

from __future__ import annotations

import html
import json
import os
from pathlib import Path

from livesketch.batch.jobs import BatchJob
from livesketch.errors import AnimationError
from livesketch.files import write_replacing

SUMMARY = "summary.jsonl"
INDEX = "index.html"


def write_reports(out: Path, jobs: list[BatchJob], records: list[dict]) -> None:
    """Write ``OUT/summary.jsonl`` (records in job order) and ``OUT/index.html``, replacing links there.

    A failed write (a full disk, a read-only folder) is one line: the batch cannot report, so it stops.
    """
    records = sorted(records, key=lambda r: r["job"])
    try:
        write_replacing(out / SUMMARY, "".join(json.dumps(r) + "\n" for r in records))
        write_replacing(out / INDEX, gallery(jobs, records))
    except OSError as exc:
        why = os.strerror(exc.errno) if exc.errno else type(exc).__name__
        raise AnimationError(
            f"cannot write the batch's summary into {out} ({why}); free some space or use another folder"
        ) from None


def gallery(jobs: list[BatchJob], records: list[dict]) -> str:
    """The gallery page: one figure per job that has results, then the failures with their reasons."""
    by_index = {job.index: job for job in jobs}
    figures, failures = [], []
    for r in records:
        job = by_index[r["job"]]
        title = html.escape(f"job {job.index}: {job.prompt or job.sketch.name}")
        if r["status"] == "failed":
            failures.append(f"<li>{title} &mdash; {html.escape(r['error'] or '')}</li>")
            continue
        src = html.escape(f"{job.index}/animation.svg")
        figures.append(
            f'<figure><a href="{src}"><img src="{src}" alt="{title}" width="192" height="192"></a>'
            f"<figcaption>{title} <small>({html.escape(r['status'])})</small></figcaption></figure>"
        )
    counts = {s: sum(r["status"] == s for r in records) for s in ("done", "skipped", "failed")}
    head = ", ".join(f"{n} {s}" for s, n in counts.items())
    failed = f"<h2>Failed</h2><ul>{''.join(failures)}</ul>" if failures else ""
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>livesketch batch</title>'
        "<style>body{font-family:sans-serif;margin:2em}figure{display:inline-block;margin:.5em;width:200px;"
        "vertical-align:top}img{border:1px solid #ccc;background:#fff}figcaption{font-size:.85em}</style></head>"
        f"<body><h1>livesketch batch</h1><p>{len(records)} of {len(jobs)} jobs: {head}.</p>"
        f"{''.join(figures)}{failed}</body></html>\n"
    )
