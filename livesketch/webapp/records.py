"""Runs as durable records: what a page needs to find a run again, on disk, by its id only.

A run of the page is a server-side job with an unguessable id (128 random bits, as result ids).
Its record lives in ``<results_dir>/jobs/<id>/`` and outlives the page that started it and the
server process:

- ``request.json``: what was asked (the editor's SVG, the prompt, the prior, every number), enough
  to run it again after a restart;
- ``status.json``: where it stands (:class:`RunStatus`): queued, running, done, cancelled,
  failed or interrupted, the step reached, the result id once there is one;
- ``preview.svg``: the latest preview animation.

Every file is written to a temporary name and renamed over the old one, so a reader (a reloaded
page, a restarted server) sees the old file or the new one, never half of one. Records are found
by id only: nothing lists them to a page (the browser keeps the ids of its own runs).

A ``status.json`` that is not a status this module wrote (a damaged disk, another program, a
record of another version) is set aside as ``status.json.damaged`` with one log line, and the
run counts as failed: one bad record never stops a start-up or a page.
"""

from __future__ import annotations

import json
import logging
import math
import os
import secrets
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from livesketch.files import UnreadableFile, read_capped
from livesketch.webapp.results import ID_BYTES, ID_PATTERN

log = logging.getLogger(__name__)

#: states after which a run changes no more
FINAL_STATES = frozenset({"done", "cancelled", "failed"})
STATES = FINAL_STATES | {"queued", "running", "cancelling", "interrupted"}
REQUEST, STATUS, PREVIEW = "request.json", "status.json", "preview.svg"
#: what a damaged status file is renamed to (kept for whoever looks into it)
DAMAGED = STATUS + ".damaged"
DAMAGED_MESSAGE = "This run's record on the server is damaged, so it cannot be shown or resumed; start a new run."
#: a status is a few hundred bytes; a request holds the editor's SVG (JSON-escaped, at most 6x its size)
MAX_STATUS_BYTES = 1_000_000
MAX_REQUEST_BYTES = 64_000_000


@dataclass
class RunStatus:
    """Where one run stands.

    Attributes:
        state: ``queued``, ``running``, ``cancelling`` (its last state being saved), ``done``,
            ``cancelled``, ``failed`` or ``interrupted`` (the server stopped under it; the next
            start-up resumes it).
        step, total: steps done and planned; ``eta_s`` the optimiser's estimate of the time left.
        position: runs ahead of it while queued.
        message: one line for the page (the last status line, or why it failed).
        note: a line kept beside the progress for the whole run (runs.NOTE, e.g. the prompt's
            words the text encoder does not read).
        result: the published result's id (a cancelled run's is its last state, ``partial``).
        resumed_from: the step a restarted run continued from.
        preview: the step of the latest ``preview.svg`` (0: none yet).
        resumes: how often a start-up resumed it (bounded: a run that kills the server is not
            resumed for ever).
        advanced: when (the server's clock, seconds) the run last showed a sign of life: its
            start, a status line, a step; how long it has been silent is read from it (phases.py).
    """

    state: str = "queued"
    step: int = 0
    total: int = 0
    eta_s: float | None = None
    position: int = 0
    message: str = ""
    note: str = ""
    result: str | None = None
    partial: bool = False
    resumed_from: int | None = None
    preview: int = 0
    resumes: int = 0
    advanced: float = 0.0
    updated: float = 0.0

    @property
    def final(self) -> bool:
        return self.state in FINAL_STATES


#: the JSON types each RunStatus field may hold (bool is not taken for a number)
_TYPES = {
    "state": (str,),
    "step": (int,),
    "total": (int,),
    "eta_s": (int, float, type(None)),
    "position": (int,),
    "message": (str,),
    "note": (str,),
    "result": (str, type(None)),
    "partial": (bool,),
    "resumed_from": (int, type(None)),
    "preview": (int,),
    "resumes": (int,),
    "advanced": (int, float),
    "updated": (int, float),
}


def _fits(name: str, value: object) -> bool:
    """Whether ``value`` may stand in the field ``name`` (finite numbers only)."""
    if isinstance(value, bool) and name != "partial":
        return False
    if isinstance(value, float) and not math.isfinite(value):
        return False
    return isinstance(value, _TYPES[name])


def parse_status(data: object) -> RunStatus | None:
    """The RunStatus a status file's JSON holds, or None when it is not one (fields it lacks keep
    their defaults, as a record of an older version has them; unknown fields are ignored)."""
    if not isinstance(data, dict):
        return None
    values = {f.name: data[f.name] for f in fields(RunStatus) if f.name in data}
    if not all(_fits(name, value) for name, value in values.items()):
        return None
    status = RunStatus(**values)
    return status if status.state in STATES else None


def _read_json(path: Path, max_bytes: int) -> object:
    """The JSON in ``path``: UnreadableFile when it is missing, not a regular file or over
    ``max_bytes``; ValueError when it is not JSON (nesting too deep for the parser included)."""
    data = read_capped(path, max_bytes)
    try:
        return json.loads(data)
    except RecursionError:
        raise ValueError("nested too deeply") from None


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


class RunRecords:
    """The records of every run under one results folder."""

    def __init__(self, results_dir: Path) -> None:
        self.root = Path(results_dir) / "jobs"
        self.root.mkdir(parents=True, exist_ok=True)

    def folder(self, run_id: str) -> Path | None:
        """The record folder of ``run_id``; None for a malformed or unknown id."""
        if not isinstance(run_id, str) or not ID_PATTERN.fullmatch(run_id):
            return None
        folder = self.root / run_id
        return folder if (folder / STATUS).is_file() else None

    @staticmethod
    def new_id() -> str:
        """A fresh run id: ``ID_BYTES`` bytes from the OS's CSPRNG, base64url (as result ids)."""
        return secrets.token_urlsafe(ID_BYTES)

    def create(self, run_id: str, request: dict) -> None:
        """The record (queued) of the new run ``run_id`` asking for ``request`` (JSON data)."""
        folder = self.root / run_id
        folder.mkdir()
        _write_atomic(folder / REQUEST, json.dumps(request))
        self.write(run_id, RunStatus())

    def request(self, run_id: str) -> dict | None:
        """What ``run_id`` asked for, or None."""
        folder = self.folder(run_id)
        try:
            data = _read_json(folder / REQUEST, MAX_REQUEST_BYTES) if folder else None
        except (UnreadableFile, ValueError):
            return None
        return data if isinstance(data, dict) else None

    def status(self, run_id: str) -> RunStatus | None:
        """Where ``run_id`` stands, or None for an unknown id."""
        folder = self.folder(run_id)
        if folder is None:
            return None
        try:
            data = _read_json(folder / STATUS, MAX_STATUS_BYTES)
        except (UnreadableFile, ValueError):  # over the cap, not a file, not JSON: damaged as well
            data = None
        return parse_status(data) or self._set_aside(run_id)

    def _set_aside(self, run_id: str) -> RunStatus:
        """Keep a damaged status file as DAMAGED and mark the run failed (one log line, and the
        failed status written in its place, so the next reader finds a record it can use)."""
        folder = self.root / run_id
        log.warning("the record of run %s is damaged: set aside as %s, the run marked failed", run_id, DAMAGED)
        status = RunStatus(state="failed", message=DAMAGED_MESSAGE)
        try:
            os.replace(folder / STATUS, folder / DAMAGED)
            self.write(run_id, status)
        except OSError as exc:
            log.warning("could not set aside the record of run %s (%s)", run_id, exc.strerror or type(exc).__name__)
        return status

    def write(self, run_id: str, status: RunStatus) -> None:
        """Replace the status of ``run_id``."""
        status.updated = time.time()
        _write_atomic(self.root / run_id / STATUS, json.dumps(asdict(status)))

    def update(self, run_id: str, **changes) -> RunStatus:
        """Change some fields of the status (only the run's follower writes, so no lock is needed)."""
        status = self.status(run_id) or RunStatus()
        for name, value in changes.items():
            setattr(status, name, value)
        self.write(run_id, status)
        return status

    def write_preview(self, run_id: str, svg: str, step: int) -> None:
        """Store the latest preview (the project's own animated SVG) and note its step."""
        _write_atomic(self.root / run_id / PREVIEW, svg)
        self.update(run_id, preview=step)

    def preview(self, run_id: str) -> str | None:
        """The latest preview SVG of ``run_id``, or None."""
        folder = self.folder(run_id)
        try:
            return (folder / PREVIEW).read_text(encoding="utf-8") if folder else None
        except OSError:
            return None

    def unfinished(self) -> list[str]:
        """Ids of the runs a stopped or killed server left unfinished, oldest first."""
        found = []
        for folder in self.root.iterdir():
            status = self.status(folder.name)
            if status is not None and not status.final:
                found.append((status.updated, folder.name))
        return [run_id for _, run_id in sorted(found)]
