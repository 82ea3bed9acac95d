"""What every writer reads from an animation, and the two ways to play it between frames.

The writers take any object with a ``sketch``, ``frames`` and ``fps`` (a
:class:`livesketch.animation.Animation`); naming only these three keeps the export package free of
the Animation class, so ``animation -> export`` is the one direction of the import graph.

Playback modes, the same in every animated format:

- ``linear``: keyframe ``k`` shows at ``k / fps`` seconds and the strokes move linearly to the
  next; the loop closes by moving from the last frame back to the first (F intervals, F + 1
  keyframes, the first repeated at the end).
- ``discrete``: a frame-exact flipbook, frame ``k`` held from ``k / fps`` to ``(k + 1) / fps``.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from livesketch.errors import AnimationError
from livesketch.limits import EXPORT_LIMITS
from livesketch.sketch import Sketch

CALC_MODES = ("linear", "discrete")


class Animated(Protocol):
    """The part of an Animation the writers use."""

    sketch: Sketch
    frames: np.ndarray  # (F, N, 2) canvas pixels
    fps: float


def check_playback(animation: Animated, calc_mode: str) -> None:
    """Raise AnimationError unless ``calc_mode`` is known and the fps is a positive number."""
    if calc_mode not in CALC_MODES:
        raise AnimationError(f"calc_mode must be one of {', '.join(CALC_MODES)}")
    if not (math.isfinite(animation.fps) and animation.fps > 0):
        raise AnimationError("fps must be a positive number")


def check_frame_count(animation: Animated) -> int:
    """The frame count, once it is within what a frame-by-frame export writes (each frame is drawn
    or written in turn, so the time grows with the count an animated SVG's keyframes can claim)."""
    count = len(animation.frames)
    if count > EXPORT_LIMITS.frames:
        raise AnimationError(
            f"the animation has {count} frames, over the {EXPORT_LIMITS.frames} a GIF, MP4 or frames export "
            "writes; resample it to fewer frames"
        )
    return count


def keyframe_indices(num_frames: int, calc_mode: str) -> list[int]:
    """The frame shown at each keyframe: ``0..F-1``, and frame 0 again to close a linear loop."""
    frames = list(range(num_frames))
    return frames + [0] if calc_mode == "linear" else frames
