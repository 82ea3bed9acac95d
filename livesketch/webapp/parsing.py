"""The parse gate: how many SVG parses run at once, each visitor's share of them, and the worker
processes that do them.

Reading an SVG is pure-Python work that holds a core, up to the parse budget (AppConfig's
``parse_budget_s``; the loader refuses a file past it). In the server's own process it would also
hold the interpreter's lock, and every page event, preview and run start would wait its turn
behind it. So parses run in worker processes (:class:`ParseWorkers`), one per place at the gate:
the request only waits on a pipe, and a worker that overruns its budget is stopped and replaced,
so no file can hold one longer than the budget and a grace. A worker's memory is capped too
(WORKER_MEMORY_BYTES beyond what it holds once started): a file that needs more is refused in one
line, and the server never pays for it.

The gate has ``slots`` places shared by everyone, and a visitor (a client address) holds at most
one of them: a visitor's next parse waits for its previous one in the visitor's own line, not in a
shared place, and a visitor has at most VISITOR_LINE parses running or waiting (more are refused at
once). One visitor's heavy files then cost the others at most their share of the CPU, never a wait
for a place.
"""

from __future__ import annotations

import logging
import os
import queue
import socket
import subprocess
import sys
import threading
import weakref
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from multiprocessing.connection import Connection

from livesketch.errors import LiveSketchError, SketchError
from livesketch.svg.budget import over_budget

log = logging.getLogger(__name__)

#: parses of one visitor that may be running or waiting at once
VISITOR_LINE = 2
#: seconds a worker may take past a file's budget (sending the sketch back) before it is stopped
GRACE_S = 5.0
#: seconds a fresh worker may take to start (import the loader) before its first file
START_S = 60.0
#: bytes of memory a worker may take for one file, beyond what it holds once started
WORKER_MEMORY_BYTES = 1 << 30
MEMORY_REFUSAL = (
    "the SVG needs more memory to read than this server gives one file; "
    "simplify the drawing (fewer or smaller shapes, fewer points) and try again"
)
STOPPING = "The server is stopping: try again in a minute."
#: a loader with load_svg's arguments: load(source, max_bytes=..., time_budget_s=...)
Load = Callable[..., object]


class BusyError(LiveSketchError):
    """No place to read a sketch now (one line for the page)."""


class _Line:
    """One visitor's parses: the lock the running one holds, and how many are running or waiting."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.count = 0


class ParseGate:
    """``slots`` parses at once, one per visitor, each in one of ``slots`` worker processes; a wait
    for a place lasts at most ``wait_s`` (a parse ahead ends within the parse budget) before BusyError."""

    def __init__(self, slots: int, wait_s: float) -> None:
        self.wait_s = wait_s
        self.workers = ParseWorkers(slots)
        self._shared = threading.BoundedSemaphore(slots)
        self._lines: dict[str, _Line] = {}
        self._lines_lock = threading.Lock()

    def close(self) -> None:
        """Stop the worker processes (the server is stopping)."""
        self.workers.close()

    @contextmanager
    def slot(self, visitor: str | None = None) -> Iterator[Load]:
        """A place to parse one sketch for ``visitor`` (None: a caller with no client, e.g. a test
        or the start-up, which waits for a shared place only); it yields the loader to parse with,
        load_svg in a worker process."""
        line = self._join(visitor)
        try:
            if line is not None and not line.lock.acquire(timeout=self.wait_s):
                raise BusyError("Your previous sketch is still being read: wait a few seconds and try again.")
            try:
                if not self._shared.acquire(timeout=self.wait_s):
                    raise BusyError("The server is busy reading other sketches: try again in a minute.")
                try:
                    yield self.workers.load
                finally:
                    self._shared.release()
            finally:
                if line is not None:
                    line.lock.release()
        finally:
            self._leave(visitor, line)

    def _join(self, visitor: str | None) -> _Line | None:
        """The visitor's line, counting this parse in it; BusyError when it is full."""
        if visitor is None:
            return None
        with self._lines_lock:
            line = self._lines.setdefault(visitor, _Line())
            if line.count >= VISITOR_LINE:
                raise BusyError("You are sending sketches faster than they can be read: wait a few seconds.")
            line.count += 1
            return line

    def _leave(self, visitor: str | None, line: _Line | None) -> None:
        """Count this parse out of its line; an empty line is forgotten (visitors come and go)."""
        if line is None:
            return
        with self._lines_lock:
            line.count -= 1
            if line.count == 0:
                del self._lines[visitor]


class ParseWorkers:
    """``count`` worker processes that read SVGs with the hardened loader (each started when first
    needed, or by :meth:`warm`); :meth:`load` takes an idle one, the most recently used first (it is
    started already), waiting for one when all are busy."""

    def __init__(self, count: int) -> None:
        workers = [_Worker() for _ in range(count)]
        self._idle: queue.LifoQueue[_Worker] = queue.LifoQueue()
        for worker in workers:
            self._idle.put(worker)
        self._workers = workers
        self._closed = False
        # a pool dropped without close() (a test's services) still ends its processes
        self._finalizer = weakref.finalize(self, _stop_all, workers)

    def load(self, source: str | bytes, *, max_bytes: int, time_budget_s: float | None = None) -> object:
        """``load_svg(source, max_bytes=..., time_budget_s=...)`` in a worker: the Sketch, or
        SketchError in one line (the loader's own, or the budget's when the worker overran it and
        was stopped, or MEMORY_REFUSAL when it ran out of its memory)."""
        if self._closed:
            raise BusyError(STOPPING)
        worker = self._idle.get()
        try:
            return worker.load(source, max_bytes, time_budget_s)
        except SketchError:
            if self._closed:  # its worker was stopped by close(), not by the file
                raise BusyError(STOPPING) from None
            raise
        finally:
            self._idle.put(worker)

    def warm(self) -> None:
        """Start every worker now (a server's start-up), so no visitor waits for one to start."""
        taken = [self._idle.get() for _ in self._workers]
        try:
            for worker in taken:
                try:
                    worker.start()
                except LiveSketchError:  # logged; the first parse tries again
                    pass
        finally:
            for worker in taken:
                self._idle.put(worker)

    def close(self) -> None:
        """Stop every worker process; later loads are refused."""
        self._closed = True
        self._finalizer()


def _stop_all(workers: list[_Worker]) -> None:
    for worker in workers:
        worker.kill()


class _Worker:
    """One worker process and its end of the socket; restarted after it was stopped or died.

    The process is a fresh interpreter (``python -c``, never a fork of the threaded server, and
    unlike multiprocessing's spawn it does not re-import the program that started the server) that
    speaks multiprocessing's Connection protocol over one end of a socket pair.
    """

    def __init__(self) -> None:
        self._process: subprocess.Popen | None = None
        self._conn: Connection | None = None

    def load(self, source: str | bytes, max_bytes: int, budget_s: float | None) -> object:
        self.start()
        try:
            self._conn.send((source, max_bytes, budget_s))
            # the loader refuses a file past its budget itself; the wait past it only stops a
            # worker that cannot (a single huge element, a machine too loaded to run it)
            if budget_s is not None and not self._conn.poll(budget_s + GRACE_S):
                log.warning("an SVG parse overran its %g s budget; its worker was stopped", budget_s)
                self.stop()
                raise over_budget(budget_s)
            kind, value = self._conn.recv()
        except (EOFError, OSError):  # the worker died: its memory cap, or killed from outside
            self.stop()
            raise SketchError(MEMORY_REFUSAL) from None
        if kind == "error":
            raise SketchError(value)
        return value

    def start(self) -> None:
        """Start the process unless it runs; BusyError when it does not start."""
        if self._process is not None and self._process.poll() is None:
            return
        self.stop()
        ours, theirs = socket.socketpair()
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if isinstance(p, str)))
        code = f"from livesketch.webapp.parsing import serve; serve({theirs.fileno()}, {int(WORKER_MEMORY_BYTES)})"
        try:
            self._process = subprocess.Popen(
                [sys.executable, "-c", code], pass_fds=[theirs.fileno()], env=env, stdin=subprocess.DEVNULL
            )
        finally:
            theirs.close()
        self._conn = Connection(ours.detach())
        try:
            ready = self._conn.poll(START_S) and self._conn.recv() == "ready"
        except (EOFError, OSError):
            ready = False
        if not ready:
            log.error("an SVG reader process did not start")
            self.stop()
            raise BusyError("The server is busy reading other sketches: try again in a minute.")

    def kill(self) -> None:
        """End the process, from any thread: a load in progress meets the closed socket and cleans up."""
        process = self._process  # the owner may be clearing it
        if process is not None:
            process.kill()

    def stop(self) -> None:
        """End the process and close the socket (the thread using this worker only)."""
        if self._process is not None:
            self._process.kill()
            self._process.wait(timeout=10)
        if self._conn is not None:
            self._conn.close()
        self._process = self._conn = None


def serve(fd: int, memory_bytes: int) -> None:
    """A worker process's program: load each SVG sent over the socket ``fd`` and send back the
    Sketch or the refusal, until the server closes its end; it may take ``memory_bytes`` more
    memory than it holds once it has imported the loader."""
    import livesketch
    import livesketch.svg.load  # noqa: F401  (imported before the cap: the loader's own libraries)

    conn = Connection(fd)
    _cap_memory(memory_bytes)
    conn.send("ready")
    while True:
        try:
            source, max_bytes, budget_s = conn.recv()
        except EOFError:
            return
        try:
            reply = ("ok", livesketch.load_svg(source, max_bytes=max_bytes, time_budget_s=budget_s))
        except SketchError as exc:
            reply = ("error", str(exc))
        except MemoryError:
            reply = ("error", MEMORY_REFUSAL)
        except Exception:  # a loader bug: logged here, one line for the page
            log.exception("an SVG could not be read")
            reply = ("error", "the SVG could not be read; check that it is a valid SVG file and try again")
        conn.send(reply)


def _cap_memory(memory_bytes: int) -> None:
    """Limit this process's address space to what it holds now plus ``memory_bytes`` (Linux)."""
    try:
        import resource

        with open("/proc/self/statm") as statm:
            held = int(statm.read().split()[0]) * resource.getpagesize()
    except (ImportError, OSError, ValueError):
        return
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    limit = held + memory_bytes
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
