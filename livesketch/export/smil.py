"""The default animated SVG: SMIL ``<animate attributeName="d">`` on every stroke.

It plays in Chromium, Firefox and Safari, inline or as an ``<img>`` (no script). ``linear`` writes
F + 1 values over F / fps seconds (the first frame repeated to close the loop), ``discrete`` F
values with ``calcMode="discrete"`` (see :mod:`livesketch.export.animated`).
"""

from __future__ import annotations

from pathlib import Path

from livesketch.export.animated import Animated, check_playback, keyframe_indices
from livesketch.export.svg import FOOTER, grouped_body, header, num, path_data, style


def animated_svg(animation: Animated, precision: int = 2, calc_mode: str = "linear") -> str:
    """The SVG text whose strokes play the animation in a loop."""
    check_playback(animation, calc_mode)
    sketch = animation.sketch
    per_frame = path_data(sketch, animation.frames, precision)
    values = [per_frame[k] for k in keyframe_indices(len(per_frame), calc_mode)]
    dur = num(len(per_frame) / animation.fps)

    def path(s: int) -> str:
        return (
            f'<path d="{per_frame[0][s]}" {style(sketch, s)}>'
            f'<animate attributeName="d" dur="{dur}s" repeatCount="indefinite" calcMode="{calc_mode}" '
            f'values="{";".join(frame[s] for frame in values)}"/></path>\n'
        )

    return header(sketch) + grouped_body(sketch, path) + FOOTER


def write(animation: Animated, path: str | Path, precision: int = 2, calc_mode: str = "linear") -> Path:
    """Write the SMIL SVG to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(animated_svg(animation, precision, calc_mode), encoding="utf-8")
    return path
