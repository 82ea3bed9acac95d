"""The files a run leaves in its output folder, written from one animation.

``animation.svg`` (SMIL) always; then, as asked, ``animation.json`` (Lottie), ``animation.lottie``
(dotLottie), ``animation_css.svg`` (CSS keyframes), ``frames/frame_NNN.svg``, ``animation.gif`` and
``animation.mp4`` (the last two share one rasterisation of the frames).
"""

from __future__ import annotations

from pathlib import Path

from livesketch.export import css, dotlottie, frames, lottie, smil, video
from livesketch.export.animated import Animated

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
    out = {"svg": smil.write(animation, out_dir / NAMES["svg"])}
    for name, module in (("lottie", lottie), ("dotlottie", dotlottie), ("css", css)):
        if name in formats:
            out[name] = module.write(animation, out_dir / NAMES[name])
    if "frames" in formats:
        frames.write(animation, out_dir / NAMES["frames"])
        out["frames"] = out_dir / NAMES["frames"]
    if {"gif", "mp4"} & set(formats):
        rasters = video.raster_frames(animation, size)
        if "gif" in formats:
            out["gif"] = video.write_gif(animation, out_dir / NAMES["gif"], size, rasters)
        if "mp4" in formats:
            out["mp4"] = video.write_mp4(animation, out_dir / NAMES["mp4"], size, rasters)
    return out
