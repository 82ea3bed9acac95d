"""The files a run leaves in its output folder, written from one animation.

``animation.svg`` (SMIL) always; then, as asked, ``animation.json`` (Lottie), ``animation.lottie``
(dotLottie), ``animation_css.svg`` (CSS keyframes), ``frames/frame_NNN.svg``, ``animation.gif`` and
``animation.mp4`` (the last two share one rasterisation, streamed: each frame is drawn once and
handed to both encoders before the next).
"""

from __future__ import annotations

from pathlib import Path

from livesketch.export import css, dotlottie, frames, lottie, smil, video
from livesketch.export.animated import Animated, check_frame_count

#: the file name of every format in an output folder (``frames`` is a folder)
NAMES = {
    "svg": "animation.svg",
    "lottie": "animation.json",
    "dotlottie": "animation.lottie",
    "css": "animation_css.svg",
    "frames": "frames",
    "gif": "animation.gif",
    "mp4": "animation.mp4",
}


def save(
    animation: Animated, out_dir: str | Path, formats: set[str] | frozenset[str], size: int = 512
) -> dict[str, Path]:
    """Write ``animation.svg`` and every format named in ``formats`` (keys of :data:`NAMES`).

    Returns the written paths keyed by format (``frames`` is the folder).
    """
    out_dir = Path(out_dir)
    unknown = set(formats) - set(NAMES)
    if unknown:
        raise ValueError(f"unknown output formats: {', '.join(sorted(unknown))}")
    _check(animation, set(formats), size)
    out = {"svg": smil.write(animation, out_dir / NAMES["svg"])}
    for name, module in (("lottie", lottie), ("dotlottie", dotlottie), ("css", css)):
        if name in formats:
            out[name] = module.write(animation, out_dir / NAMES[name])
    if "frames" in formats:
        frames.write(animation, out_dir / NAMES["frames"])
        out["frames"] = out_dir / NAMES["frames"]
    if {"gif", "mp4"} & set(formats):
        out.update(_videos(animation, out_dir, set(formats), size))
    return out


def _check(animation: Animated, formats: set[str], size: int) -> None:
    """Refuse what a frame-by-frame export would refuse before any file is written, not halfway."""
    if "frames" in formats:
        check_frame_count(animation)
    if {"gif", "mp4"} & formats:
        video.check_timing(animation)
        video.check_raster(animation, size)


def _videos(animation: Animated, out_dir: Path, formats: set[str], size: int) -> dict[str, Path]:
    """The GIF and/or MP4 asked, from one pass over the frames (one frame in memory at a time)."""
    gif, mp4 = out_dir / NAMES["gif"], out_dir / NAMES["mp4"]
    if "gif" not in formats:
        return {"mp4": video.write_mp4(animation, mp4, size)}
    if "mp4" not in formats:
        return {"gif": video.write_gif(animation, gif, size)}
    with video.Mp4Encoder(animation, mp4, size) as encoder:
        video.write_gif(animation, gif, size, encoder.passing(video.iter_frames(animation, size)))
    return {"gif": gif, "mp4": mp4}
