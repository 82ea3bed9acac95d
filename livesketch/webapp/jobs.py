"""The job layer: one optimisation at a time on the device, a bounded queue, streamed progress.

A run is a *task*, a function of a :class:`JobContext` that returns an Animation. The runner's
single worker thread takes tasks in order, so the GPU never holds two runs' activations at once.
The page reads :class:`JobEvent` values from the job as they come (its position while it waits,
status lines, progress with the current animation, then exactly one final event).
"""

from __future__ import annotations

import collections
import logging
import queue
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from livesketch.errors import LiveSketchError
from livesketch.webapp.priors import free_memory

log = logging.getLogger(__name__)

#: event kinds after which a job emits nothing more
FINAL_KINDS = frozenset({"done", "cancelled", "failed"})


class QueueFullError(LiveSketchError):
    """Too many runs are waiting for the device (or for this visitor)."""


@dataclass
class JobEvent:
    """Something a job has to tell the page.

    kind is one of ``queued`` (``position`` = jobs ahead), ``status`` (``message``), ``progress``
    (``progress`` = a livesketch.Progress), ``done`` (``animation``, the final one; ``result``,
    what the task stored, or what a Ray worker stored), ``cancelled`` (sent as soon as the job is
    cancelled, so no animation), ``failed`` (``message``).
    """

    kind: str
    message: str = ""
    position: int = 0
    progress: object | None = None
    animation: object | None = None
    result: object | None = None


class JobContext:
    """What a task sees: a way to report, and the cancel flag to pass to the optimiser."""

    def __init__(self, job: Job, runner: JobRunner) -> None:
        self._job = job
        self._runner = runner
        self.cancel: threading.Event = job.cancel
        #: what the task stored for the page (e.g. a published result); sent with the final event
        self.result: object | None = None

    @property
    def stopping(self) -> bool:
        """True when the cancel comes from the server shutting down (keep what a restart needs)."""
        return self._runner.stopping

    def status(self, message: str) -> None:
        """Tell the page what is happening (one line)."""
        self._job.events.put(JobEvent("status", message=message))

    def progress(self, progress: object) -> None:
        """Forward a livesketch.Progress (the optimiser's callback)."""
        self._job.events.put(JobEvent("progress", progress=progress))


Task = Callable[[JobContext], object]


class Job:
    """One submitted run."""

    def __init__(self, task: Task, owner: str | None, visitor: str | None) -> None:
        self.task = task
        self.owner = owner
        self.visitor = visitor
        self.cancel = threading.Event()
        self.events: queue.Queue[JobEvent] = queue.Queue()
        self.finished = threading.Event()
        self.position = 0
        #: what the task stored (ctx.result), set once it has returned, even when cancelled
        self.result: object | None = None
        self._ended = False
        self._end_lock = threading.Lock()

    def end(self, event: JobEvent) -> None:
        """Put the final event, once: a cancelled running job is told at once, before its task returns."""
        with self._end_lock:
            if not self._ended:
                self._ended = True
                self.events.put(event)

    def stream(self, poll_s: float = 0.25) -> Iterator[JobEvent]:
        """Every event of this job until its final one (a ``queued`` one whenever the position changes)."""
        last_position = -1
        while True:
            try:
                event = self.events.get(timeout=poll_s)
            except queue.Empty:
                if self.finished.is_set() and self.events.empty():
                    # The final event is put before finished is set, so the worker ended without one.
                    yield JobEvent(
                        "failed", message="The run stopped unexpectedly; the server log has the details. Try again."
                    )
                    return
                if not self.finished.is_set() and self.position != last_position and self.position > 0:
                    last_position = self.position
                    yield JobEvent("queued", position=self.position)
                continue
            yield event
            if event.kind in FINAL_KINDS:
                return


class JobRunner:
    """Runs tasks one at a time on one device, with at most ``max_waiting`` waiting.

    ``per_visitor`` bounds the jobs (running or waiting) of one visitor, so that one client
    cannot take every place in the queue; ``owner`` (the page's run id) is what Cancel cancels.
    """

    def __init__(self, max_waiting: int, per_visitor: int | None = None) -> None:
        self.max_waiting = max_waiting
        self.per_visitor = per_visitor
        self._pending: collections.deque[Job] = collections.deque()
        self._running: Job | None = None
        self._lock = threading.Condition()
        self._stop = False
        #: set by stop(): the server is going down
        self.stopping = False
        self._thread = threading.Thread(target=self._work, name="livesketch-jobs", daemon=True)
        self._thread.start()

    def submit(self, task: Task, owner: str | None = None, visitor: str | None = None) -> Job:
        """Queue ``task``; raises QueueFullError when the queue, or this visitor's share of it, is full."""
        job = Job(task, owner, visitor)
        with self._lock:
            self._refuse_if_full(visitor)
            self._pending.append(job)
            self._renumber()
            self._lock.notify_all()
        return job

    def check_room(self, visitor: str | None = None) -> None:
        """QueueFullError now when a run of ``visitor`` would be refused: the page asks before it
        parses the sketch, so a visitor whose share is full costs no parse (submit checks again)."""
        with self._lock:
            self._refuse_if_full(visitor)

    def _refuse_if_full(self, visitor: str | None) -> None:
        """QueueFullError when the server stops, the visitor's share or the queue is full (lock held)."""
        self._drop_cancelled()  # a cancelled waiting job (its page went away) must not hold a place
        if self.stopping:
            raise QueueFullError("The server is restarting; try again in a minute.")
        if self.per_visitor is not None and visitor is not None:
            mine = sum(1 for j in [self._running, *self._pending] if j is not None and j.visitor == visitor)
            if mine >= self.per_visitor:
                raise QueueFullError(
                    f"You already have {mine} run(s) running or waiting; wait for one to finish or cancel it."
                )
        if len(self._pending) >= self.max_waiting:
            raise QueueFullError(
                f"The queue is full ({len(self._pending)} runs are waiting for the GPU); try again in a minute."
            )

    def cancel(self, owner: str) -> bool:
        """Cancel the waiting or running jobs of ``owner``; True when there was one."""
        with self._lock:
            jobs = [j for j in [self._running, *self._pending] if j is not None and j.owner == owner]
            self._cancel(jobs)
        return bool(jobs)

    def _cancel(self, jobs: list[Job]) -> None:
        """Cancel ``jobs`` (lock held): their pages hear it now; the running one finishes its step in the background."""
        for job in jobs:
            job.cancel.set()
        if self._running is not None and self._running in jobs:
            self._running.end(JobEvent("cancelled", message="Cancelled."))
        self._drop_cancelled()  # waiting ones end now, not when the running job is done

    def busy(self) -> int:
        """How many jobs are running or waiting."""
        with self._lock:
            return len(self._pending) + (self._running is not None)

    def stop(self) -> None:
        """The server is going down: cancel every job now (the running one checkpoints and ends).

        Returns at once; every job's stream then ends with its final event, so open pages close.
        """
        with self._lock:
            self.stopping = True
            self._cancel([j for j in [self._running, *self._pending] if j is not None])

    def shutdown(self, timeout_s: float = 30) -> None:
        """Stop the worker after the running job (waiting jobs are cancelled)."""
        with self._lock:
            self._stop = True
            for job in self._pending:
                job.cancel.set()
            self._drop_cancelled()
            self._lock.notify_all()
        self._thread.join(timeout=timeout_s)

    def _renumber(self) -> None:
        ahead = 1 if self._running is not None else 0
        for i, job in enumerate(self._pending):
            job.position = ahead + i

    def _drop_cancelled(self) -> None:
        """Take cancelled jobs out of the queue (call with the lock held): each gets its final event now."""
        kept = collections.deque(j for j in self._pending if not j.cancel.is_set())
        if len(kept) == len(self._pending):
            return
        for job in self._pending:
            if job.cancel.is_set():
                job.end(JobEvent("cancelled", message="Cancelled before it started."))
                job.finished.set()
        self._pending = kept
        self._renumber()

    def _work(self) -> None:
        while True:
            with self._lock:
                while not self._pending and not self._stop:
                    self._lock.wait()
                if self._stop and not self._pending:
                    return
                job = self._pending.popleft()
                self._running = job
                job.position = 0
                self._renumber()
            try:
                self._run(job)
            finally:
                with self._lock:
                    self._running = None
                    self._renumber()
                job.finished.set()

    def _run(self, job: Job) -> None:
        if job.cancel.is_set():
            job.end(JobEvent("cancelled", message="Cancelled before it started."))
            return
        final: JobEvent
        ctx = JobContext(job, self)
        try:
            animation = job.task(ctx)
            job.result = ctx.result
            cancelled = bool(getattr(animation, "info", {}).get("cancelled"))
            final = JobEvent("cancelled" if cancelled else "done", animation=animation, result=ctx.result)
        except LiveSketchError as exc:
            final = JobEvent("failed", message=str(exc))
        except Exception as exc:  # the slot must be freed whatever broke; the log has the traceback
            log.exception("run failed")
            final = JobEvent("failed", message=_unexpected(exc))
        try:
            free_memory()
        except Exception:  # e.g. empty_cache on a broken CUDA context: the page must still hear the end
            log.exception("freeing memory after a run failed")
        job.end(final)


def _unexpected(exc: Exception) -> str:
    if "out of memory" in str(exc).lower():
        return "The GPU ran out of memory: use fewer frames, or the tiny prior, and run again."
    return f"The run failed unexpectedly ({type(exc).__name__}); the server log has the details. Try again."
