"""The jobs file: one JSON object per line, read and checked before anything runs.

A line names a ``sketch`` (an SVG path), a ``prompt``, optionally a ``prior`` (hub id or folder;
default ``$LIVESKETCH_PRIOR`` or ModelScope) and optionally a ``reference`` video, which makes the
job a fit instead of an animation. ``groups`` (animations only) maps group ids of the sketch to
prompts of their own, ``{"cat": "A cat moving to the left."}``; with it ``prompt`` (the scene's)
may be left out. Every other key is a field of AnimateConfig (or FitConfig for a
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
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from livesketch.errors import LiveSketchError, one_line
from livesketch.files import UnreadableFile, check_regular, hash_capped, read_capped

#: the keys of a line that are not config fields
JOB_KEYS = ("sketch", "prompt", "prior", "reference", "groups")
#: the largest jobs file read (tens of thousands of jobs; /dev/zero is refused before reading)
MAX_JOBS_BYTES = 16_000_000
#: the largest sketch: load_svg's own cap, so a job that loads is one that can run
MAX_SKETCH_BYTES = 5_000_000
#: the largest reference video file, and each frame file of a reference folder
MAX_REFERENCE_BYTES = 2_000_000_000
#: an integer setting beyond this is no setting at all (the seed, the largest, is below 2**63)
MAX_INTEGER = 2**64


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
        groups: group id -> prompt of a scene's groups (empty: none).
    """

    index: int
    sketch: Path
    prompt: str
    prior: str | None
    reference: Path | None
    config: Any
    groups: dict[str, str] = field(default_factory=dict)

    @property
    def kind(self) -> str:
        """``animate`` or ``fit``."""
        return "fit" if self.reference is not None else "animate"

    def fingerprint(self) -> str:
        """A hash of the inputs' bytes and every setting: equal fingerprints give equal results."""
        facts = {
            "kind": self.kind,
            "sketch": self.digest("sketch"),
            "prompt": self.prompt,
            "prior": self.prior,
            "reference": self.digest("reference") if self.reference is not None else None,
            "config": asdict(self.config),
            "groups": self.groups,
        }
        return hashlib.sha256(json.dumps(facts, sort_keys=True, default=str).encode()).hexdigest()[:32]

    def digest(self, key: str) -> str:
        """``path_digest`` of the sketch or the reference, or JobsFileError saying what is wrong with it."""
        path = getattr(self, key)
        try:
            return path_digest(path, MAX_SKETCH_BYTES if key == "sketch" else MAX_REFERENCE_BYTES)
        except UnreadableFile as exc:
            raise JobsFileError(f"job {self.index}: the {key} {str(path)!r} {exc}") from None


def path_digest(path: Path, max_bytes: int = MAX_REFERENCE_BYTES) -> str:
    """SHA-256 of a file's bytes, or of a reference folder's frame files (names and bytes, sorted).

    Only what the reference reader reads is hashed (the image files directly in the folder), each a
    regular file of at most ``max_bytes``, so a folder such as ``/`` is not walked and ``/dev/zero``
    is not read.
    """
    h = hashlib.sha256()
    if not path.is_dir():
        h.update(b"")
        hash_capped(h, path, max_bytes)
        return h.hexdigest()
    for file in _frame_files(path):
        h.update(str(file.relative_to(path)).encode())
        try:
            hash_capped(h, file, max_bytes)
        except UnreadableFile as exc:
            raise UnreadableFile(f"holds {one_line(repr(file.name), 80)}, which {exc}") from None
    return h.hexdigest()


def _frame_files(folder: Path) -> list[Path]:
    """The frame files of a reference folder, as the reference reader picks them (at most its cap)."""
    from livesketch.optim.reference import IMAGE_SUFFIXES, MAX_FRAMES

    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if len(files) > MAX_FRAMES:
        raise UnreadableFile(f"holds more than {MAX_FRAMES} frames; keep fewer")
    return files


def load_jobs(path: str | Path) -> list[BatchJob]:
    """Read and check every line of the jobs file; raises JobsFileError naming the first bad line."""
    path = Path(path)
    try:
        lines = read_capped(path, MAX_JOBS_BYTES).decode("utf-8").splitlines()
    except UnreadableFile as exc:
        raise JobsFileError(f"the jobs file {path} {exc}; give a UTF-8 JSON-lines file") from None
    except UnicodeDecodeError:
        raise JobsFileError(f"the jobs file {path} is not UTF-8 text; give a UTF-8 JSON-lines file") from None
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
    spec = _parse(line)
    if not isinstance(spec, dict):
        raise JobsFileError('not a JSON object; write {"sketch": ..., "prompt": ...}')
    sketch = _existing(spec, "sketch", base, required=True)
    reference = _existing(spec, "reference", base, required=False)
    groups = _groups(spec.get("groups"), reference)
    prompt = spec.get("prompt", "")
    if not isinstance(prompt, str) or (reference is None and not prompt.strip() and not groups):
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
                f"unknown field {one_line(repr(key), 80)}; use sketch, prompt, prior, reference or a field of "
                f"{cls.__name__} ({', '.join(known)})"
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
    return BatchJob(
        index=index, sketch=sketch, prompt=prompt, prior=prior, reference=reference, config=config, groups=groups
    )


def _groups(value: object, reference: Path | None) -> dict[str, str]:
    """A line's ``groups``: an object of at most ``LIMITS.groups`` ids, each with a non-empty prompt."""
    from livesketch.limits import LIMITS

    if value is None:
        return {}
    if reference is not None:
        raise JobsFileError('"groups" is for animations; a fit follows its reference video as one drawing')
    if not isinstance(value, dict) or not value or len(value) > LIMITS.groups:
        raise JobsFileError(f'"groups" must be an object of 1 to {LIMITS.groups} group ids, each with its prompt')
    if not all(isinstance(k, str) and k.strip() and isinstance(v, str) and v.strip() for k, v in value.items()):
        raise JobsFileError('"groups" must map each group id to a non-empty prompt, e.g. {"cat": "A cat jumping."}')
    return dict(value)


def _parse(line: str) -> Any:
    """The line's JSON, or JobsFileError: malformed, nested past the parser's depth, a number too long."""
    try:
        return json.loads(line)
    except json.JSONDecodeError as exc:
        raise JobsFileError(f"not valid JSON ({exc.msg} at column {exc.colno})") from None
    except RecursionError:
        raise JobsFileError("not valid JSON (nested too deeply); write a flat object") from None
    except ValueError:  # an integer of more digits than Python converts
        raise JobsFileError("not valid JSON (a number with too many digits); write plain numbers") from None


def _existing(spec: dict, key: str, base: Path, *, required: bool) -> Path | None:
    value = spec.get(key)
    if value is None and not required:
        return None
    if not isinstance(value, str) or not value:
        raise JobsFileError(f'"{key}" must be a file path' + ("" if required else " when given"))
    shown = one_line(repr(value), 120)
    try:
        path = Path(value).expanduser()
        path = (path if path.is_absolute() else base / path).resolve()
        exists = path.exists()
    except (OSError, ValueError, RuntimeError):  # a NUL, a name too long, an unknown ~user
        raise JobsFileError(f"the {key} {shown} is not a usable path; give a file path") from None
    if not exists:
        raise JobsFileError(f"the {key} {shown} does not exist (relative paths start at the jobs file's folder)")
    if key == "reference" and path.is_dir():
        return path
    try:
        check_regular(path, MAX_SKETCH_BYTES if key == "sketch" else MAX_REFERENCE_BYTES)
    except UnreadableFile as exc:
        kind = "an SVG file" if key == "sketch" else "a video file or a folder of frames"
        raise JobsFileError(f"the {key} {shown} {exc}; give {kind}") from None
    return path


def _setting(key: str, value: Any, default: Any) -> Any:
    """``value`` converted to the type of the field's default, or JobsFileError."""
    shown = one_line(json.dumps(value), 80)
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        raise JobsFileError(f"{key} must be true or false, not {shown}")
    if isinstance(default, int):
        whole = _whole(value)
        if whole is not None:
            return whole
        raise JobsFileError(f"{key} must be a whole number below 2**64, not {shown}")
    if isinstance(default, float) or default is None:
        number = _finite(value)
        if number is not None:
            return number
        raise JobsFileError(f"{key} must be a number, not {shown}")
    if isinstance(default, str):
        if isinstance(value, str):
            return value
        raise JobsFileError(f"{key} must be a string, not {shown}")
    if isinstance(default, tuple):
        numbers = [_finite(v) for v in value] if isinstance(value, list) and len(value) == len(default) else [None]
        if None not in numbers:
            return tuple(numbers)
        raise JobsFileError(f"{key} must be a list of {len(default)} numbers, not {shown}")
    raise JobsFileError(f"{key} cannot be set from a jobs file")


def _whole(value: Any) -> int | None:
    """``value`` as an int when it is a whole JSON number of a size any setting could take, else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if isinstance(value, float) and not value.is_integer():
        return None
    return int(value) if abs(value) < MAX_INTEGER else None


def _finite(value: Any) -> float | None:
    """``value`` as a finite float, else None (an integer too large for a float is not one)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None
