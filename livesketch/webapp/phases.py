"""What a run's record reads as now: one phase, made in one place for the progress line and "Your runs".

A phase is the record's state (records.RunStatus) refined by the queue and the clock. A queued run
is ``waiting``, with the runs ahead of it; a running one is ``starting`` (no step yet), ``running``,
or ``stalled`` when it has shown no sign of life (a step, a status line) for ``stall_s`` seconds:
a busy server (a loaded CPU, another process on the GPU) looks like this, and the run goes on. The
progress line and the list of runs both show :func:`phase`'s key and words, so they cannot disagree.
"""

from __future__ import annotations

from dataclasses import dataclass

from livesketch.webapp.records import RunStatus

#: what each phase is called in "Your runs" (waiting and stalled add their detail)
WORDS = {
    "waiting": "waiting",
    "starting": "starting",
    "running": "running",
    "stalled": "stalled: the server is busy",
    "interrupted": "interrupted (resumes when the server is back)",
    "cancelling": "cancelling",
    "done": "done",
    "partial": "cancelled (partial result)",
    "cancelled": "cancelled",
    "failed": "failed",
}


@dataclass(frozen=True)
class Phase:
    """``key``: the phase (the ``data-state`` of the progress line and of the run's row);
    ``words``: its row's words; ``line``: the progress line's sentence ("" when the bar says it all)."""

    key: str
    words: str
    line: str


def _runs(count: int) -> str:
    return "1 run" if count == 1 else f"{count} runs"


def phase(status: RunStatus, now: float, stall_s: float) -> Phase:
    """The phase of a run whose record says ``status``, at the time ``now`` (the clock that wrote
    ``status.advanced``), a run silent for ``stall_s`` seconds counting as stalled."""
    if status.state == "queued":
        if status.position > 0:
            ahead = _runs(status.position)
            return Phase("waiting", f"waiting, {ahead} ahead", f"Waiting: {ahead} ahead.")
        return Phase("waiting", WORDS["waiting"], status.message or "Queued.")
    if status.state == "running":
        silent = now - status.advanced
        if status.advanced and silent >= stall_s:
            line = f"No step for {int(silent)} s: the server is busy; the run goes on."
            return Phase("stalled", WORDS["stalled"], line)
        key = "running" if status.step else "starting"
        return Phase(key, WORDS[key], status.message or ("" if status.step else "Starting."))
    key = "partial" if status.partial else status.state
    return Phase(key, WORDS.get(key, key), status.message)
