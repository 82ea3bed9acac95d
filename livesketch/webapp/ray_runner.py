"""Hosted workers: the page's runs go to a pool of Ray actors instead of this process's one worker.

:class:`RayJobRunner` has the job runner's small interface (``submit``, ``cancel``, ``busy``,
``shutdown``) and hands back the same :class:`~livesketch.webapp.jobs.Job` objects, so the page
streams their events exactly as it does locally.

The pool. One :class:`PoolWorker` actor per GPU of the cluster (each holding one GPU), or on a
cluster without GPUs one per two CPUs. Each worker is the local job layer inside a Ray process: its
own :class:`~livesketch.webapp.jobs.JobRunner` and :class:`~livesketch.webapp.priors.PriorProvider`,
so the prior is loaded once per worker (at start, the warm-up) and kept. Ray restarts a worker
process that dies; the run it had fails with a one-line message and the next run goes to the new
process.

The data flow of one run: the page's RunRequest (the sketch as numbers, the settings, the bytes of
a reference video) is sent to a free worker; the worker's ``run`` is a Ray streaming generator that
yields the run's JobEvents (status lines, progress with the current animation, the final event) as
they happen, and this process puts them into the page's Job. Cancel calls the worker's ``cancel``
(workers are threaded actors, so it is served while the run goes on), which sets the run's cancel
flag in that process: the optimiser stops at its next step. Runs wait here, in order, until a
worker is free; the queue position a page sees counts every run of the pool ahead of it.

Results. The worker stores the finished animation itself, under the results folder, and the
``done`` event carries the stored Result; share links then serve it from that folder. Every node
must therefore mount the one results folder at the same path (a shared volume: NFS, a cloud
filestore...), which is also where the tiny prior and other caches live.
"""

from __future__ import annotations

import logging
import secrets
import tempfile
import threading
from dataclasses import replace
from pathlib import Path

from livesketch.errors import LiveSketchError, one_line
from livesketch.webapp.config import AppConfig
from livesketch.webapp.jobs import FINAL_KINDS, Job, JobEvent, JobRunner, Task
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.results import ResultStore
from livesketch.webapp.runs import RunRequest, RunTask

log = logging.getLogger(__name__)

#: times Ray restarts a worker process that died
MAX_RESTARTS = 3


class PoolWorker:
    """One worker of the pool (a Ray actor): runs one request at a time, streams its events."""

    def __init__(self, app: AppConfig) -> None:
        self.app = app
        self.priors = PriorProvider(app.results_dir / "cache", device=app.device)
        self.store = ResultStore(app.results_dir)
        self.runner = JobRunner(max_waiting=1)

    def warm_up(self, prior: str, frames: int) -> str | None:
        """Load ``prior`` for ``frames`` frames now; the reason (one line) when it cannot be loaded."""
        try:
            self.priors.get(prior, frames)
        except LiveSketchError as exc:
            return str(exc)
        return None

    def run(self, run_id: str, request: RunRequest, reference: tuple[bytes, str] | None):
        """Run ``request`` here, yielding its JobEvents; ``reference`` is the fit video's (bytes, suffix)."""
        with tempfile.TemporaryDirectory() as tmp:
            if reference is not None:
                path = Path(tmp) / f"reference{reference[1]}"
                path.write_bytes(reference[0])
                request = replace(request, reference=path)
            job = self.runner.submit(RunTask(request, self.priors, self.store, self.app), owner=run_id)
            yield from job.stream()  # the task publishes its result; ``done`` carries it

    def cancel(self, run_id: str) -> bool:
        """Stop the run ``run_id`` at its next step."""
        return self.runner.cancel(run_id)


class RayJobRunner(JobRunner):
    """The job runner over a pool of :class:`PoolWorker` actors on a Ray cluster.

    It keeps JobRunner's waiting line (submit, the queue limit, cancelling waiting jobs, shutdown);
    its worker thread dispatches to the pool instead of running tasks itself.
    """

    def __init__(self, app: AppConfig, priors: PriorProvider) -> None:
        self.app = app
        self.priors = priors  # this process's: the page's banner reads the workers' failures from it
        self._active: dict[Job, object] = {}  # the running jobs and their workers
        self._free: list[object] = []
        self._workers: list[object] = []
        self._warming = True
        self._failure: str | None = None
        try:  # here, not in the thread: Ray's first serialisation imports modules (not thread-safe beside the server's)
            self._create_pool()
        except Exception as exc:  # no pool: every run fails with the reason instead of waiting forever
            log.exception("the Ray worker pool did not start")
            self._failure = f"The workers could not be started ({one_line(str(exc), 160)})."
            priors.remember_failure(app.prior, self._failure)
        super().__init__(app.queue_size, per_visitor=app.runs_per_visitor)  # starts the thread running _work

    def submit(self, task: Task, owner: str | None = None, visitor: str | None = None) -> Job:
        """Queue a page run (a RunTask); raises QueueFullError when the queue or the visitor's share is full."""
        if not isinstance(task, RunTask):
            raise TypeError("the Ray pool runs the page's RunTasks only")
        return super().submit(task, owner, visitor)

    def cancel(self, owner: str) -> bool:
        """Cancel the waiting or running runs of ``owner`` (a running one stops on its worker)."""
        with self._lock:
            running = [j for j in self._active if j.owner == owner]
            for job in running:
                job.cancel.set()  # the job's relay forwards it to the worker
        return super().cancel(owner) or bool(running)

    def busy(self) -> int:
        """Runs waiting or running (the warm-up counts as one)."""
        with self._lock:
            return len(self._pending) + len(self._active) + self._warming

    def shutdown(self) -> None:
        """Cancel every run, stop dispatching and end the workers."""
        import ray

        with self._lock:
            running = list(self._active)
        for job in running:
            job.cancel.set()
        super().shutdown()
        for job in running:
            job.finished.wait(timeout=30)
        for worker in self._workers:
            ray.kill(worker)

    # -- inside ----------------------------------------------------------------------------

    def _create_pool(self) -> None:
        """Connect and start one worker per GPU (or per two CPUs)."""
        from livesketch.batch.cluster import connect, cpu_count, gpu_count, import_ray

        ray = import_ray()  # one line naming the ray extra when it is not installed
        connect(self.app.ray)
        gpus = gpu_count()
        count, resources = (gpus, {"num_gpus": 1}) if gpus else (max(1, cpu_count() // 2), {"num_cpus": 1})
        actor = ray.remote(max_concurrency=4, max_restarts=MAX_RESTARTS, **resources)(PoolWorker)
        self._workers = [actor.remote(self.app) for _ in range(count)]

    def _warm_pool(self) -> None:
        """Load the prior in every worker; then they take runs."""
        import ray

        self.priors.loading = self.app.prior
        try:
            failures = ray.get([w.warm_up.remote(self.app.prior, self.app.frames) for w in self._workers])
        finally:
            self.priors.loading = None
        failure = next((f for f in failures if f), None)
        self.priors.remember_failure(self.app.prior, failure)
        if failure:
            log.warning("prior %s not loaded on the Ray workers: %s", self.app.prior, failure)
        with self._lock:
            self._free = list(self._workers)
            self._lock.notify_all()

    def _work(self) -> None:
        failure = self._failure
        if failure is None:
            try:
                self._warm_pool()
            except Exception as exc:
                log.exception("the Ray workers did not warm up")
                failure = f"The workers could not be started ({one_line(str(exc), 160)})."
                self.priors.remember_failure(self.app.prior, failure)
        with self._lock:
            self._warming = False
        while True:
            with self._lock:
                while not self._stop and not (self._pending and (self._free or failure)):
                    self._lock.wait()
                if self._stop:
                    return
                job = self._pending.popleft()
                if failure:
                    job.events.put(JobEvent("failed", message=failure))
                    job.finished.set()
                    self._renumber()
                    continue
                worker = self._free.pop()
                job.position = 0
                self._active[job] = worker
                self._renumber()
            threading.Thread(target=self._relay, args=(job, worker), name="livesketch-ray-run", daemon=True).start()

    def _relay(self, job: Job, worker: object) -> None:
        """Send ``job`` to ``worker`` and put the events it streams back into the job."""
        import ray

        run_id = secrets.token_hex(8)
        done = threading.Event()

        def forward_cancel() -> None:
            while not done.is_set():
                if job.cancel.wait(0.2):
                    worker.cancel.remote(run_id)
                    return

        threading.Thread(target=forward_cancel, daemon=True).start()
        request = job.task.request
        reference = None
        try:
            if request.reference is not None:
                reference = (Path(request.reference).read_bytes(), Path(request.reference).suffix)
                request = replace(request, reference=None)
            final = False
            for ref in worker.run.remote(run_id, request, reference):
                event = ray.get(ref)
                job.events.put(event)
                final = event.kind in FINAL_KINDS
            if not final:
                job.events.put(JobEvent("failed", message="The run stopped unexpectedly; try again."))
        except ray.exceptions.RayActorError:
            log.exception("a Ray worker died during a run")
            job.events.put(
                JobEvent("failed", message="The worker stopped during the run (it is being restarted); try again.")
            )
        except Exception as exc:
            log.exception("a run on the Ray pool failed")
            job.events.put(
                JobEvent(
                    "failed",
                    message=(
                        f"The run failed unexpectedly ({type(exc).__name__}); "
                        "the server log has the details. Try again."
                    ),
                )
            )
        finally:
            done.set()
            with self._lock:
                del self._active[job]
                self._free.append(worker)
                self._renumber()
                self._lock.notify_all()
            job.finished.set()

    def _renumber(self) -> None:
        ahead = len(self._active)  # every run of the pool is ahead of the waiting ones
        for i, job in enumerate(self._pending):
            job.position = ahead + i
