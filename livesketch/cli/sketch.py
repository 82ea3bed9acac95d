"""``livesketch inspect`` and ``livesketch assemble``: look at a sketch, build an animation from frames."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from livesketch.errors import AnimationError

if TYPE_CHECKING:
    from livesketch.animation import Animation


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``inspect`` and ``assemble``."""
    inspect = subparsers.add_parser("inspect", help="print a sketch's structure as JSON")
    inspect.add_argument("sketch", type=Path, help="an SVG file")
    inspect.add_argument(
        "--groups",
        choices=("file", "auto"),
        default="file",
        help="file: the groups of the file's top-level named <g>; auto: split the strokes into objects by their "
        "layout (default file)",
    )
    inspect.set_defaults(func=run_inspect)

    assemble = subparsers.add_parser("assemble", help="build one animated SVG from per-frame SVGs")
    assemble.add_argument("frames", type=Path, nargs="+", help="frame SVGs sharing one stroke structure, in order")
    assemble.add_argument("-o", "--output", type=Path, required=True, help="the animated SVG to write")
    assemble.add_argument("--fps", type=float, default=8.0, help="frames per second (default 8)")
    assemble.add_argument("--gif", type=Path, help="also write a GIF here")
    assemble.add_argument("--mp4", type=Path, help="also write an MP4 here")
    assemble.set_defaults(func=run_assemble)


def group_rows(sketch) -> list[dict]:
    """Each group of ``sketch``: its name, stroke count and box (x, y, width, height in the user's units)."""
    rows = []
    for name, strokes in sketch.groups():
        user = sketch.viewbox.to_user(sketch.points[sketch.point_index(strokes)])
        lo, hi = user.min(axis=0), user.max(axis=0)
        box = [round(float(v), 2) for v in (lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1])]
        rows.append({"id": name, "strokes": len(strokes), "box": box})
    return rows


def inspect_summary(path: Path, groups: str = "file") -> dict:
    """The JSON-ready summary ``inspect`` prints (the groups as ``groups`` says: the file's, or found)."""
    from livesketch.svg.load import load_svg

    sketch = load_svg(path)
    if groups == "auto":
        from livesketch.grouping import group_automatically

        sketch = group_automatically(sketch)
    return {
        "width": sketch.viewbox.doc_width,
        "height": sketch.viewbox.doc_height,
        "strokes": sketch.num_strokes,
        "segments": int(sketch.segments_per_stroke().sum()),
        "points": sketch.num_points,
        "closed": int(sketch.closed.sum()),
        "filled": int(sketch.filled.sum()),
        "groups": group_rows(sketch),
        "warnings": list(sketch.warnings),
    }


def run_inspect(args: argparse.Namespace) -> int:
    """Print the sketch summary."""
    print(json.dumps(inspect_summary(args.sketch, args.groups)))
    return 0


def assemble_frames(paths: list[Path], fps: float) -> Animation:
    """One animation from frame SVGs; the first frame gives the structure and style.

    Frames are read without the still sketch's cut at the canvas edge (``clip_edge=False``): a
    drawing that moves partly out of view keeps its shape, as the keyframes of an animated SVG do.
    """
    from livesketch.animation import Animation
    from livesketch.svg.load import load_svg

    first = load_svg(paths[0], clip_edge=False)
    frames = [first.points]
    for path in paths[1:]:
        frame = load_svg(path, clip_edge=False)
        same = (
            frame.num_points == first.num_points
            and np.array_equal(frame.offsets, first.offsets)
            and np.array_equal(frame.closed, first.closed)
        )
        if not same:
            raise AnimationError(
                f"frame {str(path)!r} has a different stroke structure from {str(paths[0])!r}; "
                "give frames of one sketch with the same strokes and segments"
            )
        frames.append(frame.points)
    return Animation(first, np.stack(frames), fps=fps)


def run_assemble(args: argparse.Namespace) -> int:
    """Write the animated SVG (and GIF/MP4 when asked)."""
    if not (args.fps > 0 and np.isfinite(args.fps)):
        raise AnimationError("--fps must be a positive number")
    animation = assemble_frames(args.frames, args.fps)
    written = [animation.write_svg(args.output)]
    if args.gif:
        written.append(animation.write_gif(args.gif))
    if args.mp4:
        written.append(animation.write_mp4(args.mp4))
    for path in written:
        print(path)
    return 0
