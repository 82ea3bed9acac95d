"""A run's life on the server: started as a job under its record's id, followed into its record,
resumed when a restarted server finds it unfinished.

The data flow: the page's RunRequest -> :func:`start` (the record, the job, a follower thread) ->
the job's events -> :func:`follow` writes them into the record (records.py) -> any page that knows
the id reads the record (handlers.watch_run). The page is a reader only, so closing or reloading
it changes nothing about the run; only Cancel (by run id) stops it.

Every step reaches the record (the bar moves from step 1); a preview is written every
``AppConfig.preview_every`` steps and at the last. The time left written with each step is
capacity.remaining_s: this run's own pace blended with the one stored for its settings. Each status
line and step also stamps ``advanced`` (Services.clock), from which the page tells a stalled run.
"""

from __future__ import annotations

import logging
import threading
from pathlib import Path

from livesketch.errors import LiveSketchError
from livesketch.webapp.capacity import remaining_s
from livesketch.webapp.jobs import Job, JobEvent
from livesketch.webapp.records import RunRecords, RunStatus
from livesketch.webapp.runs import NOTE, RunRequest, make_task, preview_due, render_size
from livesketch.webapp.services import Services
from livesketch.webapp.sketches import sketch_from_editor

log = logging.getLogger(__name__)

#: start-ups that may resume one run: a run that brings the server down is not retried for ever
MAX_RESUMES = 2


def request_data(request: RunRequest, svg: str) -> dict:
    """What a record keeps of ``request`` (JSON): the editor's SVG instead of the parsed sketch."""
    data = {k: v for k, v in vars(request).items() if k != "sketch"}
    data["reference"] = str(request.reference) if request.reference is not None else None
    data["svg"] = svg
    return data


def rebuild(data: dict, max_svg_bytes: int, budget_s: float | None = None) -> RunRequest:
    """The RunRequest a record asked for (its SVG parsed again, within ``budget_s`` seconds);
    LiveSketchError when it cannot be had."""
    values = dict(data)
    sketch = sketch_from_editor(values.pop("svg", None), max_svg_bytes, budget_s)
    reference = values.pop("reference", None)
    if reference is not None and not Path(reference).is_file():
        raise LiveSketchError("The reference video of this run expired from the server; upload it again and run.")
    return RunRequest(sketch=sketch, reference=Path(reference) if reference else None, **values)


def start(services: Services, request: RunRequest, svg: str, visitor: str | None) -> str:
    """Queue ``request`` as a new run; its id. QueueFullError (one line) when there is no room."""
    run_id = RunRecords.new_id()
    task = make_task(request, services.priors, services.store, services.config, run_id=run_id)
    job = services.runner.submit(task, owner=run_id, visitor=visitor)  # no room: no record either
    services.records.create(run_id, request_data(request, svg))
    stored = _stored_step_s(services, request.prior, request.frames)
    eta = stored * request.steps if stored is not None else None
    services.records.update(run_id, total=int(request.steps), eta_s=eta)  # the bar's length before step 1
    _follow_in_background(services, run_id, job)
    return run_id


def _stored_step_s(services: Services, prior: object, frames: object) -> float | None:
    """The stored seconds per step for a run of ``prior`` with ``frames`` frames here, or None."""
    if not isinstance(prior, str) or not isinstance(frames, int):
        return None
    return services.step_times.step_s(prior, render_size(prior, services.config), frames)


def _follow_in_background(services: Services, run_id: str, job: Job) -> None:
    threading.Thread(
        target=follow, args=(services, run_id, job), name=f"livesketch-follow-{run_id[:6]}", daemon=True
    ).start()


def follow(services: Services, run_id: str, job: Job) -> None:
    """Write every event of ``job`` into the record of ``run_id`` until its end (a failed write,
    e.g. a full disk, is logged and the run goes on: this thread must live to write the final
    state, or the run's pages wait for ever)."""
    try:
        asked = services.records.request(run_id) or {}
        stored = _stored_step_s(services, asked.get("prior"), asked.get("frames"))
    except Exception:
        log.exception("reading the request of run %s failed", run_id)
        stored = None
    for event in job.stream():
        try:
            _record(services, run_id, job, event, stored)
        except Exception:
            log.exception("writing the record of run %s failed", run_id)


def _record(services: Services, run_id: str, job: Job, event: JobEvent, stored_s: float | None = None) -> None:
    records, now = services.records, services.clock()
    if event.kind == "queued":
        records.update(run_id, state="queued", position=event.position)
    elif event.kind == "status" and event.message.startswith(NOTE):
        records.update(run_id, state="running", position=0, advanced=now, note=event.message[len(NOTE) :])
    elif event.kind == "status":
        records.update(run_id, state="running", position=0, advanced=now, message=event.message)
    elif event.kind == "progress":
        p = event.progress
        if preview_due(p.step, p.total, services.config.preview_every):
            records.write_preview(run_id, p.animation.to_svg(), p.step)
        own, measured = getattr(p, "step_s", None), getattr(p, "measured", 0)
        records.update(
            run_id,
            state="running",
            position=0,
            advanced=now,
            message="",  # the bar says where the run is; the next status line (packing) comes after it
            step=p.step,
            total=p.total,
            eta_s=remaining_s(p.step, p.total, own, measured, stored_s),
        )
    elif event.kind == "done":
        info = getattr(event.animation, "info", {}) or {}
        try:  # before the record turns final, so the page's next estimate has it; never instead of it
            _measured(services, run_id, info)
        except Exception:
            log.exception("storing the step times of run %s failed", run_id)
        status = records.status(run_id) or RunStatus()
        records.update(
            run_id,
            state="done",
            step=status.total,
            eta_s=None,
            result=getattr(event.result, "id", None),
            resumed_from=info.get("resumed_from"),
            message="",
        )
    elif event.kind == "cancelled":
        _cancelled(services, run_id, job)
    else:
        records.update(run_id, state="failed", message=event.message)


def _measured(services: Services, run_id: str, info: dict) -> None:
    """Add a finished run's time per step to what the page's expected times are made of."""
    asked = services.records.request(run_id) or {}
    prior, frames = asked.get("prior"), asked.get("frames")
    step_ms = (info.get("timings_ms") or {}).get("per_step") or []
    if isinstance(prior, str) and isinstance(frames, int):
        services.step_times.record(prior, render_size(prior, services.config), frames, step_ms)


def _cancelled(services: Services, run_id: str, job: Job) -> None:
    records = services.records
    if services.runner.stopping:  # the server is going down: the next start-up resumes the run
        records.update(
            run_id,
            state="interrupted",
            message="The server restarted during this run; it continues from its last checkpoint.",
        )
        return
    records.update(run_id, state="cancelling", message="Cancelled; saving its last state.")
    job.finished.wait()  # the task publishes the run's last state before it returns
    result = getattr(job.result, "id", None)
    records.update(run_id, state="cancelled", result=result, partial=result is not None, message="")


def resume_unfinished(services: Services) -> int:
    """Queue again the runs a stopped or killed server left unfinished (each continues from its
    checkpoint, when it got one); how many were queued. The others get their reason."""
    records, resumed = services.records, 0
    for run_id in records.unfinished():
        status = records.status(run_id)
        if services.config.ray is not None:
            records.update(run_id, state="failed", message="The server restarted during this run; run it again.")
            continue
        if status.resumes >= MAX_RESUMES:
            records.update(
                run_id,
                state="failed",
                message="The server stopped twice during this run; run it again with fewer frames or steps.",
            )
            continue
        try:
            config = services.config
            request = rebuild(records.request(run_id) or {}, config.max_upload_bytes, config.parse_budget_s)
            task = make_task(request, services.priors, services.store, services.config, run_id=run_id, resume=True)
            job = services.runner.submit(task, owner=run_id)
        except (LiveSketchError, TypeError) as exc:  # TypeError: a record from another version
            message = str(exc) if isinstance(exc, LiveSketchError) else "This run cannot be resumed; run it again."
            records.update(run_id, state="failed", message=message)
            continue
        records.update(
            run_id,
            state="queued",
            resumes=status.resumes + 1,
            message="The server restarted during this run; it continues from its last checkpoint.",
        )
        _follow_in_background(services, run_id, job)
        resumed += 1
    if resumed:
        log.info("resumed %d run(s) a stopped server left unfinished", resumed)
    return resumed
