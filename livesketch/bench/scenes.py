"""Scenes of two objects for the group benchmarks: two sketches side by side, each at about half size.

:func:`compose` scales each sketch so the longer side of its box is ``FILL`` of the canvas side and
centres it in its half (left, right), widths scaled alike, each in its own named group. Since we
drew the scene we know which strokes belong to which object: :func:`grouped_right` scores an
automatic grouping against that, and ``livesketch bench grouping`` runs it over every pair of a
folder's sketches (one JSON line: the share of strokes grouped right, per scene and overall).

A stroke is grouped right when it lies in its object's *main* group (the found group holding most
of that object's strokes) and that group's strokes are mostly of this object. Splitting an object
loses the strokes outside its main group; merging two objects loses the smaller one's strokes.
"""

from __future__ import annotations

import argparse
import itertools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from livesketch.sketch import DEFAULT_CANVAS, Sketch, ViewBox

#: the longer side of each object's box, as a share of the canvas side
FILL = 0.42
#: the horizontal centres of the two objects, as shares of the canvas side
CENTRES = (0.26, 0.74)


def place(sketch: Sketch, centre_x: float, canvas: int = DEFAULT_CANVAS, fill: float = FILL) -> Sketch:
    """``sketch`` scaled to ``fill`` of the canvas and centred at (``centre_x``, half) of it."""
    lo, hi = sketch.points.min(axis=0), sketch.points.max(axis=0)
    k = fill * canvas / max(float((hi - lo).max()), 1e-9)
    target = np.array([centre_x * canvas, canvas / 2.0])
    points = (sketch.points - (lo + hi) / 2.0) * k + target
    return replace(
        sketch,
        points=points,
        widths=sketch.widths * k,
        dashes=tuple(tuple(d * k for d in dash) for dash in sketch.dashes),
        dash_offsets=sketch.dash_offsets * k,
        canvas=canvas,
        viewbox=ViewBox.identity(canvas),
        warnings=[],
        group_names=(),
        stroke_groups=None,
    )


def concatenate(parts: list[Sketch], names: list[str]) -> Sketch:
    """One sketch of ``parts`` (same canvas) drawn in order, part ``k`` the group ``names[k]``."""
    first = parts[0]
    sizes = [np.diff(p.offsets) for p in parts]
    cat = np.concatenate
    sketch = Sketch(
        points=cat([p.points for p in parts]),
        offsets=np.concatenate([[0], np.cumsum(cat(sizes))]).astype(np.int64),
        closed=cat([p.closed for p in parts]),
        widths=cat([p.widths for p in parts]),
        colors=cat([p.colors for p in parts]),
        opacities=cat([p.opacities for p in parts]),
        fills=cat([p.fills for p in parts]),
        fill_opacities=cat([p.fill_opacities for p in parts]),
        canvas=first.canvas,
        viewbox=first.viewbox,
        linecaps=cat([p.linecaps for p in parts]),
        linejoins=cat([p.linejoins for p in parts]),
        miter_limits=cat([p.miter_limits for p in parts]),
        dashes=tuple(d for p in parts for d in p.dashes),
        dash_offsets=cat([p.dash_offsets for p in parts]),
        fill_rules=cat([p.fill_rules for p in parts]),
    )
    labels = cat([np.full(p.num_strokes, k) for k, p in enumerate(parts)])
    return sketch.with_groups(names, labels)


def compose(left: Sketch, right: Sketch, names: tuple[str, str] = ("left", "right"), fill: float = FILL) -> Sketch:
    """The scene of ``left`` and ``right`` side by side at about half size, in groups ``names``."""
    canvas = DEFAULT_CANVAS
    parts = [place(left, CENTRES[0], canvas, fill), place(right, CENTRES[1], canvas, fill)]
    return concatenate(parts, list(names))


def grouped_right(truth: np.ndarray, found: np.ndarray) -> float:
    """The share of strokes grouped right (see the module docstring): (S,) true and found labels."""
    truth, found = np.asarray(truth), np.asarray(found)
    right = 0
    for obj in np.unique(truth):
        mine = found[truth == obj]
        groups, counts = np.unique(mine, return_counts=True)
        main = groups[np.argmax(counts)]
        members = truth[found == main]
        values, share = np.unique(members, return_counts=True)
        if values[np.argmax(share)] == obj and np.sum(members == obj) * 2 > len(members):
            right += int(np.max(counts))
    return right / max(1, len(truth))


def grouping_report(paths: list[Path], fill: float = FILL) -> dict:
    """Every pair of ``paths`` composed, flattened and grouped automatically; the share right."""
    import livesketch
    from livesketch.grouping import auto_groups

    sketches = {p.stem: livesketch.load_svg(p) for p in paths}
    rows = []
    total = right = 0
    for a, b in itertools.combinations(sorted(sketches), 2):
        scene = compose(sketches[a], sketches[b], (a, b), fill)
        found = auto_groups(scene.with_groups([], np.full(scene.num_strokes, -1)))
        share = grouped_right(scene.stroke_groups, found)
        total += scene.num_strokes
        right += round(share * scene.num_strokes)
        rows.append({"scene": f"{a}+{b}", "strokes": scene.num_strokes, "found": int(found.max()) + 1, "right": share})
    return {
        "bench": "grouping",
        "sketches": len(paths),
        "fill": fill,
        "scenes": len(rows),
        "strokes": total,
        "grouped_right": round(right / max(1, total), 4),
        "scenes_all_right": sum(r["right"] == 1.0 for r in rows),
        "two_groups_found": sum(r["found"] == 2 for r in rows),
        "results": [r | {"right": round(r["right"], 4)} for r in rows],
    }


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench grouping``."""
    p = subparsers.add_parser("grouping", help="--groups auto on scenes of two sketches side by side: strokes right")
    p.add_argument(
        "--sketches",
        type=Path,
        nargs="+",
        default=None,
        help="folders of SVG sketches (default: the package examples and the unseen set)",
    )
    p.add_argument(
        "--fill",
        type=float,
        default=FILL,
        help=f"each object's longer side as a share of the canvas (default {FILL}; 0.5 makes the two touch)",
    )
    p.set_defaults(func=run)


def default_folders() -> list[Path]:
    """The package's example sketches and the benchmark's unseen ones."""
    from importlib import resources

    root = Path(str(resources.files("livesketch")))
    return [root / "examples", root / "bench" / "unseen"]


def run(args: argparse.Namespace) -> int:
    """Print the grouping report as one JSON line."""
    from livesketch.errors import AnimationError

    paths = [p for folder in args.sketches or default_folders() for p in sorted(Path(folder).glob("*.svg"))]
    if len(paths) < 2:
        raise AnimationError("bench grouping needs at least two .svg sketches; pass --sketches DIR")
    if not 0.05 <= args.fill <= 0.5:
        raise AnimationError("--fill must be from 0.05 to 0.5 (two objects side by side)")
    print(json.dumps(grouping_report(paths, args.fill)))
    return 0
