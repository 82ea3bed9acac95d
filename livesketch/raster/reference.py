"""cairo's rendering of a sketch at given points: the reference the rasterizer is held to.

Used by the benchmark (cairo's speed) and the tests (cairo's pixels). The SVG written here holds
only numbers derived from the sketch's arrays, never text from a source document.
"""

from __future__ import annotations

import io

import numpy as np

from livesketch.sketch import Sketch


def _rgb(colour: np.ndarray) -> str:
    r, g, b = (int(round(float(c) * 255)) for c in np.clip(colour, 0, 1))
    return f"rgb({r},{g},{b})"


def _rule(sketch: Sketch, s: int) -> str:
    """Stroke ``s``'s fill rule, one of the two keywords (the rasterizer draws both)."""
    return "evenodd" if str(sketch.fill_rules[s]) == "evenodd" else "nonzero"


def sketch_svg(sketch: Sketch, points: np.ndarray | None = None, precision: int = 3) -> str:
    """The sketch (with its points replaced by ``points`` (N, 2) canvas px) as an SVG document.

    Strokes have round caps and joins, as the rasterizer draws them; fills use each stroke's rule.
    """
    pts = np.asarray(sketch.points if points is None else points, dtype=np.float64)
    c = sketch.canvas
    paths = []
    for s in range(sketch.num_strokes):
        p = pts[sketch.offsets[s] : sketch.offsets[s + 1]]
        closed = bool(sketch.closed[s])
        ring = np.concatenate([p, p[:1]]) if closed else p
        coords = [f"{x:.{precision}f} {y:.{precision}f}" for x, y in ring]
        d = (
            "M "
            + coords[0]
            + "".join(f" C {coords[i]} {coords[i + 1]} {coords[i + 2]}" for i in range(1, len(coords) - 1, 3))
        )
        if closed:
            d += " Z"
        fill = (
            f'fill="{_rgb(sketch.fills[s])}" fill-opacity="{float(sketch.fill_opacities[s]):.4f}" '
            f'fill-rule="{_rule(sketch, s)}"'
            if sketch.fill_opacities[s] > 0
            else 'fill="none"'
        )
        paths.append(
            f'<path d="{d}" {fill} stroke="{_rgb(sketch.colors[s])}" stroke-opacity="{float(sketch.opacities[s]):.4f}" '
            f'stroke-width="{float(sketch.widths[s]):.4f}" stroke-linecap="round" stroke-linejoin="round"/>'
        )
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{c}" height="{c}" viewBox="0 0 {c} {c}">'
        + "".join(paths)
        + "</svg>"
    )


def cairo_render(svg: str | bytes, size: int) -> np.ndarray:
    """(size, size, 3) float RGB in [0, 1] of ``svg`` rendered by cairosvg on white."""
    import cairosvg
    from PIL import Image

    data = svg.encode() if isinstance(svg, str) else svg
    png = cairosvg.svg2png(bytestring=data, output_width=size, output_height=size)
    rgba = np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"), dtype=np.float64) / 255
    alpha = rgba[..., 3:]
    return rgba[..., :3] * alpha + (1 - alpha)
