"""``livesketch export ANIMATION.svg --to FORMAT -o OUT``: convert an animation the project wrote.

The input is an animated SVG written by livesketch (SMIL or CSS keyframes); it is read back with
:func:`livesketch.load_animation` and written in the asked format. The playback mode (linear or
discrete) stays the input's unless ``--calc-mode`` says otherwise.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from livesketch.errors import AnimationError, one_line

FORMATS = ("lottie", "dotlottie", "css", "svg", "gif", "mp4", "frames")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``export``."""
    p = subparsers.add_parser(
        "export", help="convert an animated SVG to Lottie, dotLottie, CSS SVG, GIF, MP4 or frames"
    )
    p.add_argument("animation", type=Path, help="an animated SVG written by livesketch")
    p.add_argument("--to", required=True, choices=FORMATS, help="the format to write")
    p.add_argument("-o", "--out", type=Path, required=True, help="the file to write (a folder for --to frames)")
    p.add_argument(
        "--calc-mode",
        choices=("linear", "discrete"),
        default=None,
        help="interpolate or hold frames (default: as the input)",
    )
    p.add_argument("--precision", type=int, default=2, help="decimals of canvas pixels in vector outputs (default 2)")
    p.add_argument("--size", type=int, default=512, help="longer side of GIF/MP4 frames in pixels (default 512)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Read the animation, write it in the asked format and print what was written."""
    from livesketch.animation import load_animation

    animation = load_animation(args.animation)
    try:
        written = _write(animation, args)
    except OSError as exc:  # a full disk, a folder where the file goes, a file that takes no writes
        why = one_line(exc.strerror or str(exc) or type(exc).__name__, 160)
        raise AnimationError(
            f"cannot write {args.out} ({why}); choose another output path or free some space"
        ) from None
    print(written)
    return 0


def _write(animation, args: argparse.Namespace) -> Path:
    """Write ``animation`` as ``args.to`` into ``args.out``; the writer's OSError passes up."""
    from livesketch.export import css, dotlottie, frames, lottie, smil, video

    mode = args.calc_mode or animation.info.get("calc_mode", "linear")
    vector = {"lottie": lottie, "dotlottie": dotlottie, "css": css, "svg": smil}
    if args.to in vector:
        return vector[args.to].write(animation, args.out, args.precision, mode)
    if args.to == "frames":
        frames.write(animation, args.out, args.precision)
        return args.out
    return (video.write_gif if args.to == "gif" else video.write_mp4)(animation, args.out, args.size)
