"""``livesketch bench io``: time loading a generated sketch and writing its animated SVG and Lottie,
print the size of every output format for that animation, time refusing inputs over the loader's
caps (a path of 210,000 segments, 100,000 elements; goal: under 2 s each), time loading the heavy
but accepted inputs of a public server (an arc-heavy path file and a file of plain circles, each
under the 5 MB upload cap) and refusing a GIF decompression bomb as a reference video."""

from __future__ import annotations

import argparse
import json
import struct
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from livesketch.errors import LiveSketchError

if TYPE_CHECKING:
    from livesketch.animation import Animation


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``io`` benchmark."""
    parser = subparsers.add_parser("io", help="time SVG load, animated-SVG and Lottie write; sizes of every format")
    parser.add_argument("--strokes", type=int, default=300, help="strokes in the generated sketch (default 300)")
    parser.add_argument("--frames", type=int, default=24, help="frames of the written animation (default 24)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repetitions; the median is reported (default 5)")
    parser.set_defaults(func=run)


def generated_sketch(strokes: int, seed: int = 0) -> str:
    """SVG text of ``strokes`` random single-cubic strokes on 256 x 256, like the paper's sketches."""
    rng = np.random.default_rng(seed)
    coords = rng.uniform(0, 256, size=(strokes, 8))
    paths = "".join(
        f'<path d="M {c[0]:.4f} {c[1]:.4f} C {c[2]:.4f} {c[3]:.4f} {c[4]:.4f} {c[5]:.4f} {c[6]:.4f} {c[7]:.4f}" '
        'stroke-width="3.0" fill="none" stroke="rgb(1, 1, 1)" stroke-opacity="1.0" '
        'stroke-linecap="round" stroke-linejoin="round"/>\n'
        for c in coords
    )
    return f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="256" height="256"><g>\n{paths}</g></svg>'


def over_the_caps() -> dict[str, str]:
    """SVG texts just past the loader's size caps, which it must refuse without doing all the work."""
    stroke = '<path d="M 10 10 C 50 50 90 10 130 60" stroke="black" fill="none"/>'
    open_svg = '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256">'
    return {
        "huge_path": f'{open_svg}<path stroke="black" d="M 0 0{" l 1 1" * 210_000}"/></svg>',
        "many_elements": f"{open_svg}{stroke}{'<g/>' * 100_000}</svg>",
    }


def _refusal_ms(text: str, repeats: int) -> float:
    from livesketch.svg.load import load_svg

    def refuse() -> None:
        try:
            load_svg(text)
        except LiveSketchError:
            return
        raise LiveSketchError("an input over the loader's caps was accepted")

    return _median_ms(refuse, repeats)


def arc_sketch(arcs: int = 150_000, seed: int = 0) -> str:
    """SVG text of ``arcs`` elliptical arcs (rotated, large/small) in paths of 1000, ~4.8 MB."""
    rng = np.random.default_rng(seed)
    paths = []
    for _ in range(max(1, arcs // 1000)):
        c = rng.uniform(10, 240, size=(1000, 5))
        d = "M 10 10 " + " ".join(f"A {r1:.1f} {r2:.1f} {rot:.0f} 0 1 {x:.1f} {y:.1f}" for r1, r2, rot, x, y in c)
        paths.append(f'<path d="{d}" stroke="black" fill="none"/>')
    return f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 256 256">{"".join(paths)}</svg>'


def circle_sketch(circles: int = 19_000, seed: int = 0) -> str:
    """SVG text of ``circles`` plain stroked circles (under the loader's 20000-element cap)."""
    c = np.random.default_rng(seed).uniform(5, 250, size=(circles, 3))
    body = "".join(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r / 10:.1f}" stroke="black" fill="none"/>' for x, y, r in c)
    return f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 256 256">{body}</svg>'


def gif_bomb(frames: int = 400, width: int = 4000, height: int = 4000) -> bytes:
    """A GIF of ``frames`` 1-pixel frames on a ``width`` x ``height`` screen: a few KB that a
    decoder expands into full-screen frames (16 Mpx each at the default size)."""
    out = bytearray(b"GIF89a" + struct.pack("<HHBBB", width, height, 0xF0, 0, 0) + b"\x00\x00\x00\xff\xff\xff")
    out += b"\x21\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00"  # loop forever
    for _ in range(frames):
        out += b"\x21\xf9\x04\x00\x0a\x00\x00\x00"  # graphic control: 100 ms
        # One 1x1 image at (0, 0): LZW minimum code size 2, codes clear (4), 0, end (5) in 9 bits.
        out += b"\x2c" + struct.pack("<HHHHB", 0, 0, 1, 1, 0) + b"\x02\x02\x44\x01\x00"
    return bytes(out + b"\x3b")


def _refuse_gif_bomb_ms() -> float:
    """Milliseconds to refuse :func:`gif_bomb` as a fit reference (24 frames at 256 px)."""
    from livesketch.optim.reference import load_reference

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bomb.gif"
        path.write_bytes(gif_bomb())
        start = time.perf_counter()
        try:
            load_reference(path, 24, 256)
        except LiveSketchError:
            return (time.perf_counter() - start) * 1000
    raise LiveSketchError("the GIF bomb was not refused")


def _median_ms(fn: Callable[[], object], repeats: int, clock: Callable[[], float] = time.perf_counter) -> float:
    """Median milliseconds of ``fn`` by ``clock`` (wall time; ``time.process_time`` for CPU time,
    which a busy machine inflates less)."""
    times = []
    for _ in range(repeats):
        start = clock()
        fn()
        times.append((clock() - start) * 1000)
    return float(np.median(times))


def format_sizes(animation: Animation, size: int = 512) -> dict[str, int]:
    """Bytes of every output format of ``animation`` (``frames``: all frame SVGs together)."""
    from livesketch.export import outputs

    with tempfile.TemporaryDirectory() as tmp:
        written = outputs.save(animation, tmp, set(outputs.NAMES) - {"svg"}, size)
        return {
            name: sum(f.stat().st_size for f in Path(path).glob("*.svg"))
            if name == "frames"
            else Path(path).stat().st_size
            for name, path in written.items()
        }


def run(args: argparse.Namespace) -> int:
    """Print one JSON line: median load and write times in milliseconds, and every format's size."""
    from livesketch.animation import Animation
    from livesketch.export import lottie
    from livesketch.svg.load import load_svg

    if args.strokes < 1 or args.frames < 1 or args.repeats < 1:
        raise LiveSketchError("--strokes, --frames and --repeats must be at least 1")
    text = generated_sketch(args.strokes)
    sketch = load_svg(text)
    rng = np.random.default_rng(1)
    frames = sketch.points[None] + rng.normal(0, 2.0, size=(args.frames, *sketch.points.shape))
    animation = Animation(sketch, frames)
    load_ms = _median_ms(lambda: load_svg(text), args.repeats)
    write_ms = _median_ms(animation.to_svg, args.repeats)
    heavy = {name: make() for name, make in (("arcs_150k", arc_sketch), ("circles_19k", circle_sketch))}
    heavy_ms = {
        f"load_{name}_ms": round(_median_ms(lambda t=t: load_svg(t), min(args.repeats, 3)), 1)
        for name, t in heavy.items()
    }
    lottie_ms = _median_ms(lambda: lottie.to_json(animation), args.repeats)
    lottie_cpu_ms = _median_ms(lambda: lottie.to_json(animation), args.repeats, time.process_time)
    print(
        json.dumps(
            {
                "benchmark": "io",
                "strokes": args.strokes,
                "frames": args.frames,
                "repeats": args.repeats,
                "load_ms": round(load_ms, 2),
                "write_ms": round(write_ms, 2),
                "lottie_ms": round(lottie_ms, 2),
                "lottie_cpu_ms": round(lottie_cpu_ms, 2),
                "svg_bytes": len(animation.to_svg().encode()),
                **heavy_ms,
                **{f"{name}_bytes": len(t.encode()) for name, t in heavy.items()},
                "refuse_gif_bomb_ms": round(_refuse_gif_bomb_ms(), 1),
                "bytes": format_sizes(animation),
                **{
                    f"refuse_{name}_ms": round(_refusal_ms(text, args.repeats), 1)
                    for name, text in over_the_caps().items()
                },
            }
        )
    )
    return 0
