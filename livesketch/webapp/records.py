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
"""

from __future__ import annotations

import json
import os
import secrets
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from livesketch.webapp.results import ID_BYTES, ID_PATTERN

#: states after which a run changes no more
FINAL_STATES = frozenset({"done", "cancelled", "failed"})
REQUEST, STATUS, PREVIEW = "request.json", "status.json", "preview.svg"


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
    updated: float = 0.0

    @property
    def final(self) -> bool:
        return self.state in FINAL_STATES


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
            return json.loads((folder / REQUEST).read_text(encoding="utf-8")) if folder else None
        except (OSError, ValueError):
            return None

    def status(self, run_id: str) -> RunStatus | None:
        """Where ``run_id`` stands, or None for an unknown id."""
        folder = self.folder(run_id)
        if folder is None:
            return None
        try:
            data = json.loads((folder / STATUS).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        known = {f.name for f in fields(RunStatus)}
        return RunStatus(**{k: v for k, v in data.items() if k in known})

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
