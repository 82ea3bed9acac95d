"""viewBox geometry: how an SVG's user units land on its viewport (``viewBox`` and
``preserveAspectRatio``), for the loader and the exporters (SVG, Lottie) alike."""

from __future__ import annotations

import numpy as np

#: preserveAspectRatio alignments, by their lower-case spelling
_ALIGNS = {
    a.lower(): a
    for a in (
        "none",
        "xMinYMin",
        "xMidYMin",
        "xMaxYMin",
        "xMinYMid",
        "xMidYMid",
        "xMaxYMid",
        "xMinYMax",
        "xMidYMax",
        "xMaxYMax",
    )
}


def parse_preserve_aspect_ratio(text: str | None) -> str:
    """The normalised preserveAspectRatio value (the default for anything invalid)."""
    parts = (text or "").split()
    if parts and parts[0] == "defer":
        parts = parts[1:]
    if not parts or parts[0].lower() not in _ALIGNS or len(parts) > 2:
        return "xMidYMid meet"
    align = _ALIGNS[parts[0].lower()]
    if align == "none":
        return "none"
    mode = parts[1].lower() if len(parts) == 2 else "meet"
    return f"{align} {mode if mode in ('meet', 'slice') else 'meet'}"


def viewbox_matrix(vb: tuple[float, float, float, float], width: float, height: float, par: str) -> np.ndarray:
    """The 3x3 matrix mapping viewBox user units onto a ``width`` x ``height`` viewport."""
    vx, vy, vw, vh = vb
    sx, sy = width / vw, height / vh
    if par == "none":
        tx, ty = -vx * sx, -vy * sy
    else:
        align, mode = par.split()
        s = max(sx, sy) if mode == "slice" else min(sx, sy)
        sx = sy = s
        fx = {"Min": 0.0, "Mid": 0.5, "Max": 1.0}[align[1:4]]
        fy = {"Min": 0.0, "Mid": 0.5, "Max": 1.0}[align[5:8]]
        tx = -vx * s + (width - vw * s) * fx
        ty = -vy * s + (height - vh * s) * fy
    return np.array([[sx, 0.0, tx], [0.0, sy, ty], [0.0, 0.0, 1.0]])
