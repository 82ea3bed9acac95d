"""The jobs file: one JSON object per line, read and checked before anything runs.

A line names a ``sketch`` (an SVG path), a ``prompt``, optionally a ``prior`` (hub id or folder;
default ``$LIVESKETCH_PRIOR`` or ModelScope) and optionally a ``reference`` video, which makes the
job a fit instead of an animation. Every other key is a field of AnimateConfig (or FitConfig for a
fit) by its name: ``steps``, ``frames``, ``size``, ``seed``, ``motion``, ``loop``... Relative paths
are taken from the jobs file's folder. Job ``i`` is line ``i + 1`` (counted from 0, no blank lines
in between).

Every problem is reported as one line naming the line, before any job starts. A sketch that
exists but cannot be parsed is not such a problem: that job fails at run time and the others go on.

A job's *fingerprint* hashes everything that decides its result: the sketch's bytes, the prompt,
the prior, the reference's bytes and every setting. A rerun skips a job whose finished folder
carries the same fingerprint.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from livesketch.errors import LiveSketchError

#: the keys of a line that are not config fields
JOB_KEYS = ("sketch", "prompt", "prior", "reference")


class JobsFileError(LiveSketchError):
    """The jobs file cannot be used as it is (the message names the line)."""


@dataclass(frozen=True)
class BatchJob:
    """One line of the jobs file, checked.

    Attributes:
        index: the line's index from 0 (its output folder is ``OUT/<index>``).
        sketch: the SVG file.
        prompt: the text prompt (a caption only, for a fit).
        prior: the prior's hub id or folder; None for a fit.
        reference: the video to fit to; None for an animation.
        config: an AnimateConfig, or a FitConfig for a fit.
    """

    index: int
    sketch: Path
    prompt: str
    prior: str | None
    reference: Path | None
    config: Any

    @property
    def kind(self) -> str:
        """``animate`` or ``fit``."""
        return "fit" if self.reference is not None else "animate"

    def fingerprint(self) -> str:
        """A hash of the inputs' bytes and every setting: equal fingerprints give equal results."""
        facts = {
            "kind": self.kind,
            "sketch": path_digest(self.sketch),
            "prompt": self.prompt,
            "prior": self.prior,
            "reference": path_digest(self.reference) if self.reference is not None else None,
            "config": asdict(self.config),
        }
        return hashlib.sha256(json.dumps(facts, sort_keys=True, default=str).encode()).hexdigest()[:32]


def path_digest(path: Path) -> str:
    """SHA-256 of a file's bytes, or of a folder's files (names and bytes, sorted)."""
    h = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for file in files:
        h.update(str(file.relative_to(path) if path.is_dir() else "").encode())
        h.update(file.read_bytes())
    return h.hexdigest()


def load_jobs(path: str | Path) -> list[BatchJob]:
    """Read and check every line of the jobs file; raises JobsFileError naming the first bad line."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise JobsFileError(
            f"cannot read the jobs file {path} ({type(exc).__name__}); give a UTF-8 JSON-lines file"
        ) from None
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise JobsFileError(f"{path} has no jobs; write one JSON object per line")
    jobs = []
    for index, line in enumerate(lines):
        try:
            jobs.append(_job(index, line, path.parent))
        except LiveSketchError as exc:
            raise JobsFileError(f"{path} line {index + 1} (job {index}): {exc}") from None
    return jobs


def _job(index: int, line: str, base: Path) -> BatchJob:
    from livesketch.optim.config import AnimateConfig
    from livesketch.optim.fit import FitConfig
    from livesketch.prior import default_prior

    if not line.strip():
        raise JobsFileError("the line is empty; remove it (job numbers are line numbers)")
    try:
        spec = json.loads(line)
    except json.JSONDecodeError as exc:
        raise JobsFileError(f"not valid JSON ({exc.msg} at column {exc.colno})") from None
    if not isinstance(spec, dict):
        raise JobsFileError('not a JSON object; write {"sketch": ..., "prompt": ...}')
    sketch = _existing(spec, "sketch", base, required=True)
    reference = _existing(spec, "reference", base, required=False)
    prompt = spec.get("prompt", "")
    if not isinstance(prompt, str) or (reference is None and not prompt.strip()):
        raise JobsFileError('"prompt" must be a non-empty string describing the motion')
    cls = FitConfig if reference is not None else AnimateConfig
    # fit's frames default to None (the reference's own count): typed like animate's whole number
    known, defaults = [f.name for f in fields(cls)], replace(cls(), frames=AnimateConfig().frames)
    settings = {}
    for key, value in spec.items():
        if key in JOB_KEYS:
            continue
        if key not in known:
            raise JobsFileError(
                f"unknown field {key!r}; use sketch, prompt, prior, reference or a field of {cls.__name__} "
                f"({', '.join(known)})"
            )
        settings[key] = _setting(key, value, getattr(defaults, key))
    prior = None
    if reference is None:
        prior = spec.get("prior") or default_prior()
        if not isinstance(prior, str):
            raise JobsFileError('"prior" must be a hub id or a folder path')
        local = base / prior
        prior = str(local.resolve()) if not Path(prior).is_absolute() and local.exists() else prior
        config = AnimateConfig.for_prior(
            prior, **settings
        )  # the prior's own settings (the toy prior's) under the job's
    else:
        config = cls(**settings).for_reference(reference)
    config.validate()
    return BatchJob(index=index, sketch=sketch, prompt=prompt, prior=prior, reference=reference, config=config)


def _existing(spec: dict, key: str, base: Path, *, required: bool) -> Path | None:
    value = spec.get(key)
    if value is None and not required:
        return None
    if not isinstance(value, str) or not value:
        raise JobsFileError(f'"{key}" must be a file path' + ("" if required else " when given"))
    path = Path(value).expanduser()
    path = path if path.is_absolute() else base / path
    if not path.exists():
        raise JobsFileError(f"the {key} {value!r} does not exist (relative paths start at the jobs file's folder)")
    return path.resolve()


def _setting(key: str, value: Any, default: Any) -> Any:
    """``value`` converted to the type of the field's default, or JobsFileError."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        raise JobsFileError(f"{key} must be true or false, not {json.dumps(value)}")
    if isinstance(default, int):
        if number and float(value).is_integer():
            return int(value)
        raise JobsFileError(f"{key} must be a whole number, not {json.dumps(value)}")
    if isinstance(default, float) or default is None:
        if number and math.isfinite(value):
            return float(value)
        raise JobsFileError(f"{key} must be a number, not {json.dumps(value)}")
    if isinstance(default, str):
        if isinstance(value, str):
            return value
        raise JobsFileError(f"{key} must be a string, not {json.dumps(value)}")
    if isinstance(default, tuple):
        if (
            isinstance(value, list)
            and len(value) == len(default)
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        ):
            return tuple(float(v) for v in value)
        raise JobsFileError(f"{key} must be a list of {len(default)} numbers, not {json.dumps(value)}")
    raise JobsFileError(f"{key} cannot be set from a jobs file")
