"""A CSS-animated SVG: one ``@keyframes`` rule per stroke animating the ``d`` property.

An alternative to the default SMIL file for pages that drive animations from CSS (pause with
``animation-play-state``, restyle, read ``document.getAnimations()``). Browser support of the
``d`` property (MDN browser-compat data): Chrome/Edge 52+ and Firefox 97+ animate it; Safari parses
the property but ignores it, so there the file shows its first frame, still. SMIL stays the
default for that reason.

Each stroke's ``<path>`` carries frame 0 as its ``d`` attribute (what a browser without CSS ``d``
draws) and an id; the stylesheet maps that id to its keyframes. Ids and keyframe names start with a
hash of the content, so several of these SVGs inlined in one page do not take each other's
keyframes. ``linear`` keyframes sit at ``k / F`` with frame 0 again at 100 % and a linear timing
function; ``discrete`` uses ``step-end`` so frame ``k`` holds for its whole ``1 / fps``.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from livesketch.export.animated import Animated, check_playback, keyframe_indices
from livesketch.export.svg import FOOTER, grouped_body, header, num, path_data, style

_TIMING = {"linear": "linear", "discrete": "step-end"}


def css_svg(animation: Animated, precision: int = 2, calc_mode: str = "linear") -> str:
    """The SVG text whose strokes play the animation with CSS keyframes."""
    check_playback(animation, calc_mode)
    sketch = animation.sketch
    per_frame = path_data(sketch, animation.frames, precision)
    count = len(per_frame)
    shown = keyframe_indices(count, calc_mode)
    if calc_mode == "discrete":
        shown.append(count - 1)  # the 100 % keyframe ends the last frame's hold
    offsets = [num(100.0 * k / count) for k in range(len(shown))]
    dur = num(count / animation.fps)
    digest = hashlib.sha1(f"{dur}{calc_mode}".encode())
    for frame in per_frame:
        digest.update("".join(frame).encode())
    prefix = "ls" + digest.hexdigest()[:8]
    rules = []
    for s in range(sketch.num_strokes):
        name = f"{prefix}-{s}"
        steps = "".join(f'{offset}%{{d:path("{per_frame[k][s]}")}}' for offset, k in zip(offsets, shown))
        rules.append(
            f"@keyframes {name}{{{steps}}}\n#{name}{{animation:{name} {dur}s {_TIMING[calc_mode]} infinite}}\n"
        )
    body = grouped_body(sketch, lambda s: f'<path id="{prefix}-{s}" d="{per_frame[0][s]}" {style(sketch, s)}/>\n')
    return header(sketch, "<style>\n" + "".join(rules) + "</style>\n") + body + FOOTER


def write(animation: Animated, path: str | Path, precision: int = 2, calc_mode: str = "linear") -> Path:
    """Write the CSS-animated SVG to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(css_svg(animation, precision, calc_mode), encoding="utf-8")
    return path
