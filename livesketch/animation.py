"""An animated sketch: a :class:`~livesketch.sketch.Sketch` plus per-frame control points.

Its writer methods are shortcuts to :mod:`livesketch.export` (animated SVG, Lottie, dotLottie,
CSS SVG, per-frame SVGs, GIF, MP4). It reads an animated SVG back (:func:`load_animation`) and
resamples in time with a periodic Catmull-Rom spline so slow motion and higher frame rates stay
smooth and vector-native.
"""

from __future__ import annotations

import re
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from livesketch import checks
from livesketch.errors import AnimationError, SketchError, one_line
from livesketch.export import css, lottie, outputs, smil, svg, video
from livesketch.export import frames as frame_files
from livesketch.limits import EXPORT_LIMITS, LIMITS
from livesketch.sketch import DEFAULT_CANVAS, Sketch
from livesketch.svg.keyframes import keyframes_as_smil
from livesketch.svg.load import check_load_arguments, parse_document, read_strokes, sketch_from_strokes


@dataclass
class Animation:
    """A sketch moving through ``frames``.

    Attributes:
        sketch: the still sketch (stroke structure, style, viewBox mapping).
        frames: (F, N, 2) control points of every frame in canvas pixels.
        fps: playback rate; the loop lasts ``F / fps`` seconds.
        info: free-form facts about how the animation was made (prompt, steps, cancelled...).
    """

    sketch: Sketch
    frames: np.ndarray
    fps: float = 8.0
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.sketch, Sketch):
            raise AnimationError(f"sketch must be a livesketch.Sketch, not {checks.shown(self.sketch)}")
        frames = self.frames
        if hasattr(frames, "detach"):  # a torch tensor straight from the optimiser
            frames = frames.detach().cpu().numpy()
        try:
            frames = np.asarray(frames, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):  # text, None in a list, ragged lists
            raise AnimationError(
                f"frames must be an array of numbers of shape (F, {self.sketch.num_points}, 2) for this sketch"
            ) from None
        if frames.ndim != 3 or frames.shape[0] < 1 or frames.shape[1:] != self.sketch.points.shape:
            raise AnimationError(
                f"frames must have shape (F, {self.sketch.num_points}, 2) for this sketch; got {frames.shape}"
            )
        if not np.all(np.isfinite(frames)):
            raise AnimationError(
                "frames contain NaN or infinite coordinates; the optimisation diverged, lower the learning rate"
            )
        fps = checks.positive(self.fps, "fps", error=AnimationError)
        if not isinstance(self.info, dict):
            raise AnimationError(f"info must be a dict, not {checks.shown(self.info)}")
        self.frames = frames
        self.fps = fps

    @property
    def num_frames(self) -> int:
        """Number of frames F."""
        return int(self.frames.shape[0])

    @property
    def duration(self) -> float:
        """Length of one loop in seconds."""
        return self.num_frames / self.fps

    def resample(self, num_frames: int) -> Animation:
        """The same loop with ``num_frames`` frames over the same duration (fps scales).

        Control points are interpolated in time with a uniform Catmull-Rom spline that is periodic
        (the loop's last frame leads back to its first), so the motion stays smooth and passes
        through every original frame that falls on the new time grid.
        """
        num_frames = frame_count(num_frames, self.sketch)
        f = self.num_frames
        t = np.arange(num_frames) * (f / num_frames)
        k = np.floor(t).astype(np.int64)
        u = (t - k)[:, None, None]
        p0, p1, p2, p3 = (self.frames[(k + d) % f] for d in (-1, 0, 1, 2))
        frames = 0.5 * (
            2 * p1 + (p2 - p0) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u**2 + (3 * p1 - p0 - 3 * p2 + p3) * u**3
        )
        return replace(self, frames=frames, fps=self.fps * num_frames / f, info=dict(self.info))

    def frame_sketch(self, i: int) -> Sketch:
        """Frame ``i`` as a still :class:`Sketch`."""
        return self.sketch.with_points(self.frames[self._index(i)])

    def _index(self, i: object) -> int:
        """``i`` when it is the index of a frame (negative ones count from the end)."""
        if not (checks.is_whole(i) and -self.num_frames <= i < self.num_frames):
            raise AnimationError(f"frame {checks.shown(i)} does not exist; the animation has {self.num_frames} frames")
        return int(i)

    def to_svg(self, precision: int = 2, calc_mode: str = "linear") -> str:
        """The animated SVG text, SMIL (see :func:`livesketch.export.smil.animated_svg`)."""
        return smil.animated_svg(self, precision, calc_mode)

    def to_css_svg(self, precision: int = 2, calc_mode: str = "linear") -> str:
        """The SVG text animated by CSS keyframes (see :mod:`livesketch.export.css`)."""
        return css.css_svg(self, precision, calc_mode)

    def to_lottie(self, precision: int = 2, calc_mode: str = "linear") -> dict:
        """The Lottie animation as a JSON-ready dict (see :mod:`livesketch.export.lottie`)."""
        return lottie.lottie(self, precision, calc_mode)

    def frame_svg(self, i: int, precision: int = 2) -> str:
        """Static SVG text of frame ``i``."""
        return svg.frame_svg(self.sketch, self.frames[self._index(i)], precision)

    def write_svg(self, path: str | Path, precision: int = 2, calc_mode: str = "linear") -> Path:
        """Write the animated SVG to ``path``."""
        with writes(path, "path") as target:
            return smil.write(self, target, precision, calc_mode)

    def write_frames(self, directory: str | Path, precision: int = 2) -> list[Path]:
        """Write ``directory/frame_000.svg`` ... one static SVG per frame."""
        with writes(directory, "directory") as target:
            return frame_files.write(self, target, precision)

    def write_gif(self, path: str | Path, size: int = 512) -> Path:
        """Write a looping GIF, frames rasterised at ``size`` px on white."""
        with writes(path, "path") as target:
            return video.write_gif(self, target, size)

    def write_mp4(self, path: str | Path, size: int = 512) -> Path:
        """Write an H.264 MP4, frames rasterised at ``size`` px on white."""
        with writes(path, "path") as target:
            return video.write_mp4(self, target, size)

    def save(
        self,
        out_dir: str | Path,
        *,
        frames: bool = True,
        gif: bool = True,
        mp4: bool = True,
        lottie: bool = True,
        dotlottie: bool = False,
        css: bool = False,
        size: int = 512,
    ) -> dict[str, Path]:
        """Write ``animation.svg`` (always) and, as asked, ``animation.json`` (Lottie),
        ``animation.lottie``, ``animation_css.svg``, ``frames/``, ``animation.gif``, ``animation.mp4``.

        Returns the written paths keyed ``svg``, ``lottie``, ``dotlottie``, ``css``, ``frames``
        (the folder), ``gif``, ``mp4`` (see :mod:`livesketch.export.outputs`).
        """
        asked = {"frames": frames, "gif": gif, "mp4": mp4, "lottie": lottie, "dotlottie": dotlottie, "css": css}
        for name, wanted in asked.items():
            checks.flag(wanted, name, error=AnimationError)
        video.frame_size(self, size)  # the size refused before any file is written, asked for videos or not
        with writes(out_dir, "out_dir") as target:
            return outputs.save(self, target, {name for name, wanted in asked.items() if wanted}, size)


@contextmanager
def writes(path: object, name: str):
    """``path`` checked to be one (a str or os.PathLike), and a failed write under it as one line
    naming only the file (a full disk, a folder where the file goes, no permission)."""
    target = checks.path(path, name, error=AnimationError)
    try:
        yield target
    except OSError as exc:
        why = one_line(exc.strerror or str(exc) or type(exc).__name__, 160)
        raise AnimationError(
            f"cannot write {target.name or target} ({why}); choose another path or free some space"
        ) from None


def frame_count(num_frames: object, sketch: Sketch) -> int:
    """``num_frames`` for an animation made here of ``sketch``, once it is a whole number that an
    export writes (:data:`EXPORT_LIMITS`) and whose points fit :data:`LIMITS` (never a MemoryError)."""
    count = checks.whole(num_frames, "num_frames", 1, EXPORT_LIMITS.frames, error=AnimationError)
    if count * max(sketch.num_points, 1) > LIMITS.frame_points:
        raise AnimationError(
            f"{count} frames of {sketch.num_points} points are over the {LIMITS.frame_points} points an animation "
            "is made with; ask for fewer frames"
        )
    return count


def static_animation(sketch: Sketch, num_frames: int = 24) -> Animation:
    """An animation whose ``num_frames`` frames all equal the sketch (8 fps)."""
    if not isinstance(sketch, Sketch):
        raise AnimationError(f"sketch must be a livesketch.Sketch, not {checks.shown(sketch)}")
    num_frames = frame_count(num_frames, sketch)
    return Animation(sketch, np.repeat(sketch.points[None], num_frames, axis=0))


_CLOCK = re.compile(r"(?:(\d+):)?(\d+):(\d+(?:\.\d+)?)")
_TIMECOUNT = re.compile(r"(\d+(?:\.\d+)?)\s*(h|min|s|ms)?")


def parse_clock(text: str | None) -> float | None:
    """A SMIL clock value (``3s``, ``2500ms``, ``0:03``, ``00:00:03.5``) in seconds, or None."""
    if not text:
        return None
    text = text.strip()
    if match := _CLOCK.fullmatch(text):
        hours = float(match.group(1) or 0)
        return hours * 3600 + float(match.group(2)) * 60 + float(match.group(3))
    if match := _TIMECOUNT.fullmatch(text):
        scale = {"h": 3600.0, "min": 60.0, "s": 1.0, "ms": 0.001, None: 1.0}[match.group(2)]
        return float(match.group(1)) * scale
    return None


def load_animation(
    source: str | Path | bytes,
    *,
    canvas: int = DEFAULT_CANVAS,
    max_bytes: int = 5_000_000,
    max_elements: int = 20_000,
) -> Animation:
    """Read an animated SVG (SMIL ``<animate attributeName="d" values=...>`` per path, or the CSS
    keyframes livesketch writes, see :mod:`livesketch.svg.keyframes`) back.

    The stroke structure and style come from each path's ``d``; a linear loop's closing repeat of
    the first frame is dropped; paths without keyframes stay still. fps is derived from ``dur``
    (8 when absent). Raises :class:`SketchError` when keyframes disagree with each other.
    """
    check_load_arguments(source, canvas, max_bytes, max_elements)
    root = parse_document(source, max_bytes=max_bytes, max_elements=max_elements)
    keyframes_as_smil(root)
    strokes, viewbox, warnings, timings, names = read_strokes(root, canvas, animated=True)
    sketch = sketch_from_strokes(strokes, viewbox, warnings, canvas, names)
    animated = [s for s in strokes if s.keyframes is not None]
    if not animated:
        return static_animation(sketch, 1)
    counts = {len(s.keyframes) for s in animated}
    if len(counts) != 1:
        raise SketchError("the animated paths have different numbers of keyframes; export them with one frame count")
    count = counts.pop()
    timing = timings[0]
    first = np.concatenate([s.keyframes[0] for s in animated])
    last = np.concatenate([s.keyframes[-1] for s in animated])
    loops = timing.calc_mode == "linear" and count > 1 and np.allclose(first, last, atol=1e-9)
    num_frames = count - 1 if loops else count
    intervals = count - 1 if timing.calc_mode == "linear" else count
    dur = parse_clock(timing.dur)
    fps = intervals / dur if dur and dur > 0 and intervals > 0 else 8.0
    frames = np.stack(
        [
            np.concatenate([s.keyframes[k] if s.keyframes is not None else s.points for s in strokes])
            for k in range(num_frames)
        ]
    )
    return Animation(sketch, frames, fps=fps, info={"calc_mode": timing.calc_mode})
