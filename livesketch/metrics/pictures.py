"""Two pictures of a run, for people who would rather look than read.

- ``motion.svg``: small line charts over the frames of the similarity transform from frame 0
  (translation x and y in px, rotation in degrees clockwise, scale), plus the run's loss curves
  when it has them (``info["loss"]``, one series per pass).
- ``onion.svg``: every frame's strokes overlaid on one sheet, the earliest faintest, so the path of
  the motion shows on paper.

Both are written from this module's own template and numbers only: labels are fixed words,
numbers are formatted floats, stroke paths and colours come from the exporter (which rebuilds
them from validated numbers), so nothing from an input file is echoed. Each is written to a
temporary file and renamed over its name, so a link left at ``motion.svg`` is replaced, never
written through.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from livesketch.export.svg import FOOTER, header, path_data, style
from livesketch.files import write_replacing
from livesketch.metrics.motion import similarity_to_first

MOTION_SVG = "motion.svg"
ONION_SVG = "onion.svg"
#: the fixed names the animator gives its passes; any other series is drawn as "loss N"
LOSS_LABELS = {
    "local": "loss, local pass",
    "global": "loss, global pass",
    "joint": "loss, joint pass",
    "image": "loss, image",
}
_W, _H, _PAD, _GAP = 360, 64, 44, 26
_COLOURS = ("#1f77b4", "#d62728", "#2ca02c")


def _fmt(value: float) -> str:
    return f"{value:.3g}"


def _panel(top: float, title: str, series: list[np.ndarray], min_span: float) -> str:
    """One chart: its title, value range (at least ``min_span``, centred), and a polyline per series."""
    values = np.concatenate(series)
    lo, hi = float(values.min()), float(values.max())
    if hi - lo < min_span:
        mid = (hi + lo) / 2.0
        lo, hi = mid - min_span / 2.0, mid + min_span / 2.0
    span = hi - lo
    parts = [
        f'<text x="{_PAD}" y="{top - 6:.1f}" font-size="11">{title}</text>',
        f'<rect x="{_PAD}" y="{top:.1f}" width="{_W - _PAD - 8}" height="{_H}" fill="none" stroke="#ccc"/>',
        f'<text x="{_PAD - 4}" y="{top + 9:.1f}" font-size="9" text-anchor="end">{_fmt(hi)}</text>',
        f'<text x="{_PAD - 4}" y="{top + _H:.1f}" font-size="9" text-anchor="end">{_fmt(lo)}</text>',
    ]
    for colour, y in zip(_COLOURS, series):
        x = np.linspace(_PAD, _W - 8, len(y)) if len(y) > 1 else np.array([_PAD, _W - 8.0])
        y = np.repeat(y, 2) if len(y) == 1 else y
        pts = " ".join(f"{a:.1f},{top + _H - (b - lo) / span * _H:.1f}" for a, b in zip(x, y))
        parts.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" stroke-width="1.5"/>')
    return "\n".join(parts)


def motion_chart_svg(frames: np.ndarray, losses: dict | None = None) -> str:
    """The motion chart of (F, N, 2) frames and optional loss series ``{name: [values]}``."""
    sim = similarity_to_first(frames)
    panels = [
        ("translation from frame 0, px (blue x, red y)", [sim.translation[:, 0], sim.translation[:, 1]], 2.0),
        ("rotation, degrees clockwise", [sim.rotation_deg], 2.0),
        ("scale", [sim.scale], 0.02),
    ]
    for i, (name, values) in enumerate((losses or {}).items()):
        curve = np.asarray(values, dtype=np.float64).ravel()
        curve = curve[np.isfinite(curve)]
        if len(curve):
            panels.append((f"{LOSS_LABELS.get(name, f'loss {i + 1}')} over steps", [curve], 1e-12))
    height = len(panels) * (_H + _GAP) + _GAP
    body = "\n".join(_panel(_GAP + k * (_H + _GAP), *panel) for k, panel in enumerate(panels))
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{_W}" height="{height}" viewBox="0 0 {_W} {height}" '
        'font-family="sans-serif">\n<rect width="100%" height="100%" fill="white"/>\n'
        f"{body}\n"
        f'<text x="{_W - 8}" y="{height - 6}" font-size="9" text-anchor="end">'
        f"frames 1 to {len(sim.scale)}</text>\n</svg>\n"
    )


def onion_svg(sketch, frames: np.ndarray) -> str:
    """Every frame of (F, N, 2) ``frames`` overlaid, opacity rising from 0.1 (first) to 1 (last)."""
    paths = path_data(sketch, frames)
    styles = [style(sketch, s) for s in range(sketch.num_strokes)]
    count = len(paths)
    layers = []
    for k, frame in enumerate(paths):
        opacity = 1.0 if count == 1 else 0.1 + 0.9 * (k / (count - 1)) ** 2
        strokes = "".join(f'<path d="{d}" {attrs}/>' for d, attrs in zip(frame, styles))
        layers.append(f'<g opacity="{opacity:.3f}">{strokes}</g>\n')
    paper = '<rect x="-1e6" y="-1e6" width="2e6" height="2e6" fill="white"/>\n'  # white beyond any viewBox
    return header(sketch, paper) + "".join(layers) + FOOTER


def write_pictures(animation, out_dir: str | Path, prefix: str = "") -> dict[str, Path]:
    """Write ``motion.svg`` and ``onion.svg`` (each name after ``prefix``) of an Animation; return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    losses = animation.info.get("loss") if isinstance(animation.info.get("loss"), dict) else None
    written = {"motion": out_dir / f"{prefix}{MOTION_SVG}", "onion": out_dir / f"{prefix}{ONION_SVG}"}
    write_replacing(written["motion"], motion_chart_svg(animation.frames, losses))
    write_replacing(written["onion"], onion_svg(animation.sketch, animation.frames))
    return written
