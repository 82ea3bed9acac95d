"""One animation's evaluation row, the still baseline beside it, and a summary in words.

The row names the motion (``motion``: :func:`livesketch.metrics.motion_classes.classify`, one of
its fifteen classes or ``unclear``). Its similarity keys describe the transform from the first frame to the last
(``translation_px``, ``rotation_deg``, ``scale``, ``residual_px``); because a looping animation
ends where it starts, the row also carries the largest excursion over all frames
(``translation_max_px``, ``rotation_max_deg``, ``scale_range``, ``residual_mean_px``), and the
summary in words is made from those.

A grouped sketch's row also has ``groups``: per group (:meth:`livesketch.Sketch.groups`) its id,
stroke count, named motion and summary in words, each measured on the group's own points alone, so
a cat running left beside a still mouse reads as "left" and "still", not as one blurred motion.

The still baseline is the same measurement of the unmoving sketch repeated for as many frames.
Its motion figures are 0 by construction; its CLIP consistency is the metric's ceiling (a frame
identical to the sketch) and its X-CLIP alignment is what the prompt scores with no motion at all.
Less motion raises consistency (the paper's "no local path" ablation scores higher than the full
method), so a consistency figure is only readable beside the still's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from livesketch.metrics.geometry import relative_drift, stroke_areas, stroke_lengths
from livesketch.metrics.motion import displacement, jitter, loop_error, similarity_to_first, step_size
from livesketch.metrics.motion_classes import PHRASES, classify

#: jitter_px2 bounds of the words "low" / "moderate" (above: "high"): rms second differences of
#: 0.7 px and 2 px per frame, i.e. white noise of sigma 0.2 px and 0.6 px (jitter = 12 sigma^2)
JITTER_WORDS = ((0.5, "low"), (4.0, "moderate"))
#: keys of a row that are numbers to average over many animations (lists are averaged per entry)
NUMERIC_KEYS = (
    "translation_px",
    "rotation_deg",
    "scale",
    "residual_px",
    "translation_max_px",
    "rotation_max_deg",
    "residual_mean_px",
    "displacement_mean_px",
    "displacement_max_px",
    "jitter_px2",
    "loop_error_px",
    "step_px",
    "length_drift",
    "area_drift",
    "clip_consistency",
    "xclip_alignment",
)


def _r(value: float | None, places: int = 6) -> float | None:
    return None if value is None else round(float(value), places) + 0.0


def motion_row(sketch, frames: np.ndarray) -> dict[str, Any]:
    """The weight-free metrics of (F, N, 2) ``frames`` of ``sketch`` (see the package docstring)."""
    frames = np.asarray(frames, dtype=np.float64)
    sim = similarity_to_first(frames)
    moved = np.linalg.norm(sim.translation, axis=-1)
    turn = int(np.argmax(np.abs(sim.rotation_deg)))
    dist = displacement(frames)
    filled = sketch.filled
    area = relative_drift(stroke_areas(sketch, frames)[:, filled]) if filled.any() else None
    return {
        "frames": int(len(frames)),
        "canvas": int(sketch.canvas),
        "motion": classify(frames, float(sketch.canvas)),
        "translation_px": [_r(v) for v in sim.translation[-1]],
        "rotation_deg": _r(sim.rotation_deg[-1]),
        "scale": _r(sim.scale[-1]),
        "residual_px": _r(sim.residual_px[-1]),
        "translation_max_px": _r(moved.max()),
        "translation_max_at_px": [_r(v) for v in sim.translation[int(np.argmax(moved))]],
        "rotation_max_deg": _r(sim.rotation_deg[turn]),
        "scale_range": [_r(sim.scale.min()), _r(sim.scale.max())],
        "residual_mean_px": _r(sim.residual_px.mean()),
        "displacement_mean_px": _r(dist.mean()),
        "displacement_max_px": _r(dist.max()),
        "jitter_px2": _r(jitter(frames)),
        "loop_error_px": _r(loop_error(frames)),
        "step_px": _r(step_size(frames)),
        "length_drift": _r(relative_drift(stroke_lengths(sketch, frames))),
        "area_drift": _r(area),
    }


def _direction(dx: float, dy: float) -> str:
    """One of 8 compass words for a canvas vector (y down)."""
    names = (
        "to the right",
        "down and to the right",
        "down",
        "down and to the left",
        "to the left",
        "up and to the left",
        "up",
        "up and to the right",
    )
    return names[int(round(math.degrees(math.atan2(dy, dx)) / 45.0)) % 8]


def jitter_word(jitter_px2: float) -> str:
    """``low``, ``moderate`` or ``high`` (bounds in :data:`JITTER_WORDS`)."""
    return next((word for bound, word in JITTER_WORDS if jitter_px2 < bound), "high")


def summary(row: dict[str, Any]) -> str:
    """The motion in words: "moves 18% of the canvas to the left, turns 4 degrees clockwise, jitter low"."""
    parts = []
    share = 100.0 * row["translation_max_px"] / row["canvas"]
    if share >= 1.0:
        parts.append(f"moves {share:.0f}% of the canvas {_direction(*row['translation_max_at_px'])}")
    else:
        parts.append("stays in place")
    turn = row["rotation_max_deg"]
    if abs(turn) >= 1.0:
        parts.append(f"turns {abs(turn):.0f} degrees {'clockwise' if turn > 0 else 'counter-clockwise'}")
    low, high = row["scale_range"]
    change = high - 1.0 if high - 1.0 >= 1.0 - low else low - 1.0
    if abs(change) >= 0.02:
        parts.append(f"{'grows' if change > 0 else 'shrinks'} by {abs(change) * 100:.0f}%")
    local = 100.0 * row["residual_mean_px"] / row["canvas"]
    if local >= 0.5:
        parts.append(f"local motion {local:.1f}% of the canvas")
    parts.append(f"jitter {jitter_word(row['jitter_px2'])}")
    return ", ".join(parts)


def named(row: dict[str, Any]) -> str:
    """The phrase of a row's named motion ("swaying from side to side", "no clear motion")."""
    return PHRASES[row["motion"]]


def group_rows(sketch, frames: np.ndarray) -> list[dict[str, Any]]:
    """Per group of ``sketch``: id, strokes, named motion and summary of its own points' motion."""
    frames = np.asarray(frames, dtype=np.float64)
    rows = []
    for name, strokes in sketch.groups():
        own = sketch.subsketch(strokes)
        row = motion_row(own, frames[:, sketch.point_index(strokes)])
        rows.append({"id": name, "strokes": len(strokes), "motion": row["motion"], "summary": summary(row)})
    return rows


def describe_motion(animation) -> str:
    """The summary in words of an :class:`~livesketch.animation.Animation`'s motion (and, for a
    grouped sketch, each group's after it: "...; cat: moves 20% of the canvas to the left, ...")."""
    text = summary(motion_row(animation.sketch, animation.frames))
    per_group = [f"{r['id']}: {r['summary']}" for r in group_rows(animation.sketch, animation.frames)]
    return "; ".join([text, *per_group])


def name_motion(animation) -> str:
    """The phrase of an :class:`~livesketch.animation.Animation`'s named motion (:func:`named`)."""
    return PHRASES[classify(animation.frames, float(animation.sketch.canvas))]


def evaluate(animation, prompt: str | None = None, *, reference=None, clip=None, xclip=None) -> dict[str, Any]:
    """The full row of one :class:`~livesketch.animation.Animation` and its still baseline.

    ``reference`` is the input sketch (default: the animation's own still sketch); ``clip`` and
    ``xclip`` are :mod:`livesketch.metrics.semantic` scorers or None (their keys are then null;
    X-CLIP also needs a prompt).
    """
    from livesketch.animation import static_animation

    reference = reference if reference is not None else animation.sketch
    still = static_animation(reference, animation.num_frames)
    row = motion_row(animation.sketch, animation.frames)
    row["summary"] = summary(row)
    row["prompt"] = prompt
    if animation.sketch.grouped:
        row["groups"] = group_rows(animation.sketch, animation.frames)
    still_row = motion_row(reference, still.frames)
    row.update(clip_consistency=None, xclip_alignment=None)
    still_row.update(clip_consistency=None, xclip_alignment=None)
    if clip is not None or (xclip is not None and prompt):
        from livesketch.metrics.semantic import raster

        drawing = raster(static_animation(reference, 1))[0]
        for target, images in (
            (row, raster(animation)),
            (still_row, np.repeat(drawing[None], len(still.frames), axis=0)),
        ):
            if clip is not None:
                target["clip_consistency"] = _r(clip.consistency(images, drawing))
            if xclip is not None and prompt:
                target["xclip_alignment"] = _r(xclip.alignment(images, prompt))
    row["still"] = still_row
    return row


def mean_and_stderr(rows: list[dict[str, Any]]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Per-key mean and standard error of the mean (sample sd / sqrt(n)) over rows; nulls skipped."""
    mean, stderr = {}, {}
    for key in NUMERIC_KEYS:
        values = [r[key] for r in rows if r.get(key) is not None]
        if not values:
            mean[key] = stderr[key] = None
            continue
        arr = np.asarray(values, dtype=np.float64)
        mean[key] = np.round(arr.mean(axis=0), 6).tolist()
        sd = arr.std(axis=0, ddof=1) / math.sqrt(len(arr)) if len(arr) > 1 else np.zeros_like(arr[0])
        stderr[key] = np.round(sd, 6).tolist()
    return mean, stderr
