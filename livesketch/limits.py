"""Upper bounds of a run, as data in one place: :meth:`livesketch.optim.config.RunSettings.validate`
refuses anything beyond them in one line, and the CLI's help and the web app's controls show the
same numbers. This module imports nothing heavy, so both can read it at start-up.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    """The largest accepted values (the smallest are 1 step, 1 frame, 8 px, seed 0 and a 1 px canvas).

    A run's fps lies within :class:`ExportLimits`' ``min_fps .. max_fps``, what its GIF and MP4 play.

    Attributes:
        steps: optimisation steps (the paper's runs take 1000).
        frames: frames of the animation (the paper's 24; every frame is rendered every step).
        size: render size in pixels the loss sees (the priors work at 256).
        seed: the largest seed; torch's generators take 64 bits and a run derives two more seeds.
        weight: each weight of the global transform (translation, rotation, scale, shear; the
            defaults are 1 or less, the page offers up to 10).
        learning_rate: ``lr_local`` and ``lr_global`` (Adam's step in parameter units; the defaults
            are about 1e-3).
        guidance: classifier-free guidance of the SDS passes (the paper's 30 and 40).
        canvas: side of the working canvas a sketch is loaded onto (``load_svg``'s, 256 by default).
        render_size: side in pixels of a picture ``render`` and ``livesketch render`` draw.
        frame_points: control points of all frames an animation is made with by ``resample`` or
            ``static_animation`` (frames x points; 2**26 are 1 GiB of coordinates).
        groups: named groups (objects) of one sketch; a file with more top-level groups loads
            ungrouped, with a warning, and a run scores one view per group each step.
        group_name: characters of a group's name after sanitising (longer ones are cut).
    """

    steps: int = 100_000
    frames: int = 120
    size: int = 1024
    seed: int = 2**63 - 1
    weight: float = 1000.0
    learning_rate: float = 1.0
    guidance: float = 1000.0
    canvas: int = 4096
    render_size: int = 8192
    frame_points: int = 1 << 26
    groups: int = 16
    group_name: int = 40


LIMITS = Limits()


@dataclass(frozen=True)
class ExportLimits:
    """What the frame-by-frame exports (GIF, MP4, per-frame SVGs) accept, refused in one line before
    the first frame is drawn; they stream one frame at a time, so these bound the time, not memory.

    Attributes:
        frames: frames of one export (a run makes at most ``Limits.frames``; a resampled or
            hand-written animated SVG can have many more).
        pixels: pixels rasterised for one GIF or MP4 (frames x width x height): 120 frames at
            4096 px pass, 20,000 at 512 px do not.
        min_fps, max_fps: the frame rates a GIF and an MP4 can both play; a GIF's delay is whole
            hundredths of a second, so 100 fps is its fastest, and a frame shown 100 s is the slowest.
        min_side, max_side: the longer side in pixels of a GIF's or MP4's frames.
    """

    frames: int = 10_000
    pixels: int = 2**32
    min_side: int = 16
    max_side: int = 4096
    min_fps: float = 0.01
    max_fps: float = 100.0


@dataclass(frozen=True)
class ReferenceLimits:
    """What a reference video for ``fit`` may hold, checked from headers before frames are decoded
    (decompression bombs); every kept frame is scaled to the run's size as soon as it is decoded.

    Attributes:
        frames: source frames of one reference (a video's frames, a folder's files).
        frame_pixels: pixels of one source frame (width x height).
        total_pixels: pixels decoded over the whole reference (a video's decoder works through
            every frame up to the last one sampled; a folder's sampled files).
    """

    frames: int = 5000
    frame_pixels: int = 4096 * 4096
    total_pixels: int = 1 << 30


EXPORT_LIMITS = ExportLimits()
REFERENCE_LIMITS = ReferenceLimits()
