"""Finished animations on disk, each under a random unguessable id, never seen half-written.

Layout: a run works in ``<results_dir>/runs/<token>/`` (its checkpoint, then its outputs). Once
complete it is *published*: the dotLottie written, frames zipped, the run's own files dropped, and
the folder renamed to ``<results_dir>/a/<id>/`` holding animation.svg (SMIL), animation_css.svg
(CSS keyframes), animation.json (Lottie), animation.lottie (dotLottie), animation.mp4, animation.gif
(both at the size :func:`export_side` picks: the sketch's own unless the user chose another),
frames/, frames.zip and the pictures motion.svg and onion.svg. A rename within one file system is
atomic, so ``a/`` only ever holds complete results: a server killed mid-write leaves its debris in
``runs/``, which the next start-up clears (folders with a checkpoint, from a server stopped mid-run,
are kept). Nothing is kept in memory, so share links survive a restart.
"""

from __future__ import annotations

import logging
import os
import re
import secrets
import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path

from livesketch import Animation
from livesketch.export import dotlottie, outputs
from livesketch.limits import EXPORT_LIMITS
from livesketch.metrics.pictures import MOTION_SVG, ONION_SVG, write_pictures
from livesketch.optim.checkpoint import CHECKPOINT, RUN_JSON
from livesketch.webapp.config import SetupError

log = logging.getLogger(__name__)

#: secrets.token_urlsafe(16) gives 22 characters of [A-Za-z0-9_-]: 128 random bits
ID_BYTES = 16
ID_PATTERN = re.compile(r"[A-Za-z0-9_-]{22}")
#: what a result offers for download, with its media type (nothing else is ever served)
DOWNLOADS = {
    "animation.svg": "image/svg+xml",
    "animation_css.svg": "image/svg+xml",
    "animation.json": "application/json",
    "animation.lottie": "application/zip",
    "animation.mp4": "video/mp4",
    "animation.gif": "image/gif",
    "frames.zip": "application/zip",
}
#: downloads added after results were first stored: a result published before them lacks them and
#: is kept (its page lists the downloads it has)
LATER_DOWNLOADS = frozenset({"animation_css.svg"})
#: the longer sides of a GIF and MP4 the page offers beside the sketch's own; the largest also caps
#: the sketch's own (a 3000 px document gets 1024 px videos)
EXPORT_SIDES = (512, 1024)


def export_side(animation: Animation, side: int | None = None) -> int:
    """The longer side in pixels of a result's GIF and MP4: ``side``, or by default the sketch's own
    (its document's longer side, the size its SVG, its Lottie and the embed code have), rounded and
    kept within ``EXPORT_LIMITS.min_side`` and ``max(EXPORT_SIDES)``."""
    if side is not None:
        return side
    vb = animation.sketch.viewbox
    own = round(max(float(vb.doc_width), float(vb.doc_height)))
    return min(max(own, EXPORT_LIMITS.min_side), max(EXPORT_SIDES))


def new_id() -> str:
    """A fresh result id: ``ID_BYTES`` bytes from the OS's CSPRNG, base64url without padding."""
    return secrets.token_urlsafe(ID_BYTES)


@dataclass(frozen=True)
class Result:
    """One stored animation and its files."""

    id: str
    directory: Path

    @property
    def svg(self) -> Path:
        return self.directory / "animation.svg"

    @property
    def motion(self) -> Path:
        """The motion chart (translation, rotation, scale and loss over the run)."""
        return self.directory / MOTION_SVG

    @property
    def onion(self) -> Path:
        """The onion skin: every frame overlaid."""
        return self.directory / ONION_SVG

    def downloads(self) -> list[Path]:
        """The files offered for download, in the order the page lists them (a result published
        before one of LATER_DOWNLOADS existed lacks it)."""
        return [self.directory / name for name in DOWNLOADS if (self.directory / name).is_file()]


class ResultStore:
    """Creates, publishes and finds results under one folder."""

    def __init__(self, results_dir: Path) -> None:
        self.root = Path(results_dir) / "a"
        self.runs = Path(results_dir) / "runs"
        try:
            for folder in (self.root, self.runs):
                folder.mkdir(parents=True, exist_ok=True)
                probe = folder / f".probe-{secrets.token_hex(4)}"
                probe.write_bytes(b"")
                probe.unlink()
        except OSError as exc:
            raise SetupError(
                f"the results folder {results_dir} cannot be used ({exc.strerror or type(exc).__name__}): "
                "pass --results-dir with a writable folder"
            ) from None
        self._clear_incomplete()

    def _clear_incomplete(self) -> None:
        """Remove what a killed server left: run folders without a checkpoint, results missing a file."""
        for run in self.runs.iterdir():
            if not (run / CHECKPOINT).is_file():
                _remove(run)
        kept = sum(1 for _ in self.runs.iterdir())
        if kept:
            log.info("%d interrupted run(s) kept with their checkpoint in %s", kept, self.runs)
        for entry in self.root.iterdir():
            required = (name for name in DOWNLOADS if name not in LATER_DOWNLOADS)
            if ID_PATTERN.fullmatch(entry.name) and not all((entry / name).is_file() for name in required):
                _remove(entry)

    def new_run(self, run_id: str | None = None) -> Path:
        """The work folder of one run (its checkpoint and outputs go there): the run ``run_id``'s,
        kept when a stopped server left it there, or a fresh one."""
        if run_id is None:
            folder = self.runs / secrets.token_urlsafe(ID_BYTES)
            folder.mkdir()
            return folder
        if not ID_PATTERN.fullmatch(run_id):
            raise ValueError("not a run id")
        folder = self.runs / run_id
        folder.mkdir(exist_ok=True)
        return folder

    def get(self, result_id: str) -> Result | None:
        """The complete result ``result_id``, or None for a malformed or unknown id."""
        if not isinstance(result_id, str) or self.file(result_id) is None:
            return None
        return Result(result_id, self.root / result_id)

    def publish(self, run: Path, animation: Animation, export_size: int | None = None) -> Result:
        """Turn the finished run folder ``run`` of ``animation`` into a result.

        The run wrote animation.svg, animation.json, frames/ and the pictures (motion.svg,
        onion.svg: animate and fit write them beside their outputs); the dotLottie, the CSS SVG and
        frames.zip are added here, and the GIF and MP4 written (again: a run writes them at the
        library's 512 px) ``export_side(animation, export_size)`` pixels wide, from one pass over
        the frames (the SMIL SVG is rewritten on the way, the same text).
        """
        try:
            dotlottie.write(animation, run / "animation.lottie")
            outputs.save(animation, run, {"css", "gif", "mp4"}, export_side(animation, export_size))
            with zipfile.ZipFile(run / "frames.zip", "w", compression=zipfile.ZIP_DEFLATED) as zf:
                for frame in sorted((run / "frames").glob("*.svg")):
                    zf.write(frame, arcname=f"frames/{frame.name}")
            for name in (CHECKPOINT, CHECKPOINT + ".tmp", RUN_JSON):
                (run / name).unlink(missing_ok=True)
            missing = [name for name in (*DOWNLOADS, MOTION_SVG, ONION_SVG) if not (run / name).is_file()]
            if missing:
                raise FileNotFoundError(f"the run did not write {', '.join(missing)}")
            result_id = new_id()
            os.rename(run, self.root / result_id)  # the moment the result exists, complete
        except BaseException:
            _remove(run)
            raise
        return Result(result_id, self.root / result_id)

    def save(self, animation: Animation, *, export_size: int | None = None) -> Result:
        """Write every output of ``animation`` (as a run does at its end) and publish it, the GIF
        and MP4 ``export_side(animation, export_size)`` pixels wide."""
        run = self.new_run()
        try:
            animation.save(run, gif=False, mp4=False)
            write_pictures(animation, run)
        except BaseException:
            _remove(run)
            raise
        return self.publish(run, animation, export_size)

    def file(self, result_id: str, name: str = "animation.svg") -> Path | None:
        """The download ``name`` of ``result_id``, or None for a malformed or unknown id or name."""
        if not ID_PATTERN.fullmatch(result_id) or name not in DOWNLOADS:
            return None
        path = self.root / result_id / name
        return path if path.is_file() else None


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)
