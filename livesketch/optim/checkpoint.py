"""The output folder and the checkpoint: what a run writes while it runs, and how.

``checkpoint.pt`` (field, optimisers, random generators, losses, timings) is written atomically every
``checkpoint_every`` steps, at the end and on cancel; a resume continues from it and gives exactly
the uninterrupted result. It is read with ``weights_only`` (no code runs), must hold exactly what
livesketch writes, and must match the run's settings (its fingerprint), or the resume is refused
in one line. A failed write (disk full, read-only, a file where a folder should be) is one line
too, and never replaces the last good checkpoint.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import torch

from livesketch.errors import AnimationError
from livesketch.limits import LIMITS

CHECKPOINT = "checkpoint.pt"
RUN_JSON = "run.json"
CHECKPOINT_VERSION = 1


@contextlib.contextmanager
def writing(folder: Path):
    """Turn a failed write into one line (disk full, read-only, a file where a folder should be)."""
    try:
        yield
    except OSError as exc:
        why = os.strerror(exc.errno) if exc.errno else type(exc).__name__
        raise AnimationError(
            f"cannot write into {folder} ({why}); free some space or choose another output folder"
        ) from None


def prepare_out_dir(out: Path) -> None:
    """Create the output folder (and its parents), or say in one line why it cannot be."""
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)


def save_checkpoint(path: Path, state: dict) -> None:
    # Atomic: a crash mid-write must never replace the last good checkpoint with a broken one,
    # and a failed write (a full disk) leaves no partial file behind.
    tmp = path.with_name(path.name + ".tmp")
    with writing(path.parent):
        try:
            torch.save(state, tmp)
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)


#: what a checkpoint holds; anything else was not written by livesketch
_CHECKPOINT_KEYS = frozenset(
    ("version", "fingerprint", "steps_done", "field", "optimizers", "generators", "losses", "timings")
)


def not_a_checkpoint(path: Path) -> AnimationError:
    return AnimationError(f"{path.name} is not a livesketch checkpoint; delete it or drop --resume")


def load_checkpoint(path: Path, fingerprint: dict) -> dict:
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # any unreadable file is the same problem for the user
        raise AnimationError(
            f"cannot read {path} ({type(exc).__name__}); delete it or rerun without --resume"
        ) from None
    if not isinstance(state, dict) or not _CHECKPOINT_KEYS <= set(state):
        raise not_a_checkpoint(path)
    steps = state["steps_done"]
    if (
        not isinstance(steps, int)
        or isinstance(steps, bool)
        or not 0 <= steps <= LIMITS.steps
        or not isinstance(state["fingerprint"], dict)
    ):
        raise not_a_checkpoint(path)
    if state.get("version") != CHECKPOINT_VERSION:
        raise AnimationError(f"{path} is from another livesketch version; rerun without --resume")
    saved = state.get("fingerprint", {})
    differ = sorted(k for k in set(saved) | set(fingerprint) if saved.get(k) != fingerprint.get(k))
    if differ:
        raise AnimationError(
            f"{path} was made with different settings ({', '.join(differ)}); "
            "rerun with the same settings or without --resume"
        )
    return state
