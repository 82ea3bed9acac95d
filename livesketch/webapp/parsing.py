"""The parse gate: how many SVG parses run at once, and each visitor's share of them.

Reading an SVG is pure-Python work that holds a core, up to the parse budget (AppConfig's
``parse_budget_s``; the loader refuses a file past it). The gate has ``slots`` places shared by
everyone, and a visitor (a client address) holds at most one of them: a visitor's next parse waits
for its previous one in the visitor's own line, not in a shared place, and a visitor has at most
VISITOR_LINE parses running or waiting (more are refused at once). One visitor's heavy files then
cost the others at most their share of the CPU, never a wait for a place.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

from livesketch.errors import LiveSketchError

#: parses of one visitor that may be running or waiting at once
VISITOR_LINE = 2


class BusyError(LiveSketchError):
    """No place to read a sketch now (one line for the page)."""


class _Line:
    """One visitor's parses: the lock the running one holds, and how many are running or waiting."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.count = 0


class ParseGate:
    """``slots`` parses at once, one per visitor; a wait for a place lasts at most ``wait_s`` (a
    parse ahead ends within the parse budget) before BusyError."""

    def __init__(self, slots: int, wait_s: float) -> None:
        self.wait_s = wait_s
        self._shared = threading.BoundedSemaphore(slots)
        self._lines: dict[str, _Line] = {}
        self._lines_lock = threading.Lock()

    @contextmanager
    def slot(self, visitor: str | None = None) -> Iterator[None]:
        """A place to parse one sketch for ``visitor`` (None: a caller with no client, e.g. a test
        or the start-up, which waits for a shared place only)."""
        line = self._join(visitor)
        try:
            if line is not None and not line.lock.acquire(timeout=self.wait_s):
                raise BusyError("Your previous sketch is still being read: wait a few seconds and try again.")
            try:
                if not self._shared.acquire(timeout=self.wait_s):
                    raise BusyError("The server is busy reading other sketches: try again in a minute.")
                try:
                    yield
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
