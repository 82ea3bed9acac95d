"""What ``livesketch eval`` reads: an animated SVG, or an OUT_DIR of ``animate``/``fit`` with its run.json.

From run.json only the prompt (a string) and the loss curves (lists of numbers under the animator's
pass names) are taken; anything else in it is ignored. It is read only when it is a regular file of
at most :data:`MAX_RUN_JSON_BYTES` (the longest run's, 100,000 steps, is about 10 MB), and JSON
nested past the parser's depth or with a number too long to convert is one line, like any other
unreadable run.json.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from livesketch.animation import Animation, load_animation
from livesketch.errors import AnimationError
from livesketch.files import UnreadableFile, read_capped

ANIMATION_SVG = "animation.svg"
RUN_JSON = "run.json"
#: the largest run.json read
MAX_RUN_JSON_BYTES = 64_000_000


@dataclass
class EvalInput:
    """One animation to evaluate: where it came from, the animation, its prompt and its folder."""

    path: Path
    animation: Animation
    prompt: str | None
    folder: Path


def _losses(run: dict) -> dict[str, list[float]]:
    loss = run.get("loss")
    if not isinstance(loss, dict):
        return {}
    return {
        str(name): [float(v) for v in values]
        for name, values in loss.items()
        if isinstance(values, list) and all(_finite(v) for v in values)
    }


def _finite(value: object) -> bool:
    """Whether ``value`` is a JSON number a float holds (an integer of 400 digits is not)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _read_run(folder: Path) -> dict:
    path = folder / RUN_JSON
    if not path.exists():
        return {}
    try:
        run = json.loads(read_capped(path, MAX_RUN_JSON_BYTES).decode("utf-8"))
    except UnreadableFile as exc:
        raise AnimationError(f"{path} {exc}; delete it or rerun the animation") from None
    except (ValueError, RecursionError):  # not UTF-8, not JSON, nested too deeply, a number too long
        raise AnimationError(f"{path} is not readable JSON; delete it or rerun the animation") from None
    return run if isinstance(run, dict) else {}


def read_input(path: str | Path, prompt: str | None = None) -> EvalInput:
    """Load ``path`` (animated SVG or OUT_DIR); ``prompt`` overrides run.json's."""
    path = Path(path)
    folder = path if path.is_dir() else path.parent
    svg = path / ANIMATION_SVG if path.is_dir() else path
    if not svg.is_file():
        raise AnimationError(
            f"{path} is neither an animated SVG nor a folder with {ANIMATION_SVG}; give the file or animate's OUT_DIR"
        )
    run = _read_run(folder) if svg.name == ANIMATION_SVG else {}
    animation = load_animation(svg)
    animation.info["loss"] = _losses(run)
    found = run.get("prompt") if isinstance(run.get("prompt"), str) else None
    return EvalInput(path=path, animation=animation, prompt=prompt or found, folder=folder)
