"""Per-frame SVGs: ``frame_000.svg``, ``frame_001.svg``... one static, self-contained SVG per frame."""

from __future__ import annotations

from pathlib import Path

from livesketch.errors import AnimationError
from livesketch.export.animated import Animated, check_frame_count
from livesketch.export.svg import frame_svg


def write(animation: Animated, directory: str | Path, precision: int = 2) -> list[Path]:
    """Write every frame into ``directory`` (made when missing), one at a time; returns the paths in frame order."""
    check_frame_count(animation)
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise AnimationError(f"{directory} exists and is not a folder; the frames are written into a folder")
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for i, points in enumerate(animation.frames):
        path = directory / f"frame_{i:03d}.svg"
        path.write_text(frame_svg(animation.sketch, points, precision), encoding="utf-8")
        paths.append(path)
    return paths
