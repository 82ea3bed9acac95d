"""``livesketch render SKETCH.svg -o OUT.png``: a still picture drawn by the project's rasterizer."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from livesketch.errors import LiveSketchError
from livesketch.limits import LIMITS


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``render``."""
    p = subparsers.add_parser("render", help="render a sketch to a PNG with the differentiable rasterizer")
    p.add_argument("sketch", type=Path, help="an SVG file")
    p.add_argument("-o", "--output", type=Path, required=True, help="the PNG to write")
    p.add_argument("--size", type=int, default=256, help="side of the square image in pixels (default 256)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Render and write the PNG."""
    import torch
    from PIL import Image

    import livesketch

    if not 1 <= args.size <= LIMITS.render_size:
        raise LiveSketchError(f"--size must be from 1 to {LIMITS.render_size} pixels; pass a --size in that range")
    if not args.output.parent.is_dir():
        raise LiveSketchError("the output folder does not exist; create it or pick another -o path")
    sketch = livesketch.load_svg(args.sketch)
    with torch.no_grad():
        image = livesketch.render(sketch, size=args.size)[0]
    pixels = (image.permute(1, 2, 0).numpy() * 255).round().clip(0, 255).astype(np.uint8)
    Image.fromarray(pixels, "RGB").save(args.output)
    return 0
