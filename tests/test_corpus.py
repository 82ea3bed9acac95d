"""Every sketch of the corpus loads, exports and reloads: the project's examples always, the
paper's 20 (../shared) as well when present, with the checks only their plain format allows."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import SHARED_SKETCHES, corpus_paths, example_paths, shared_sketch_paths
from lxml import etree

from livesketch import load_animation, load_svg, static_animation

SVG = "{http://www.w3.org/2000/svg}"
PATHS = corpus_paths()


def test_corpus_holds_the_examples_and_the_paper_sketches_when_present() -> None:
    names = {p.name for p in example_paths()}
    assert {"cat.svg", "sailboat.svg", "snail.svg"} <= names and len(names) >= 7
    assert len(shared_sketch_paths()) in (0, 20)  # all of the paper's or none


def _paper_format(path, source: str, sketch) -> None:
    """The paper's files: 256 x 256, no viewBox, one cubic per path, width 3, numbers kept exactly."""
    assert sketch.num_strokes == len(re.findall(r"<path\b", source))
    assert sketch.segments_per_stroke().tolist() == [1] * sketch.num_strokes
    assert not sketch.closed.any() and not sketch.filled.any()
    np.testing.assert_allclose(sketch.widths, 3.0)
    numbers = [float(v) for d in re.findall(r' d="([^"]+)"', source) for v in re.findall(r"-?[\d.]+(?:e-?\d+)?", d)]
    np.testing.assert_allclose(sketch.points.ravel(), numbers, atol=1e-9)


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_sketch_loads_and_exports(path) -> None:
    source = path.read_text()
    # A few of the paper's strokes reach past the canvas: loading cuts them (test_clip.py) and says so.
    clipped = load_svg(path)
    assert all(" the drawing" in w for w in clipped.warnings) and clipped.num_strokes >= 5
    sketch = load_svg(path, clip_edge=False)
    assert sketch.warnings == [] and sketch.num_strokes >= 5
    if path.parent == SHARED_SKETCHES:
        _paper_format(path, source, sketch)

    animation = static_animation(sketch, 24)
    text = animation.to_svg()
    root = etree.fromstring(text.encode())  # well-formed
    paths = root.findall(f".//{SVG}path")
    assert len(paths) == sketch.num_strokes
    for element in paths:
        values = element.find(f"{SVG}animate").get("values").split(";")
        assert len(values) == 25 and len(set(values)) == 1
    back = load_animation(text)
    assert back.num_frames == 24 and back.fps == pytest.approx(8)
    assert back.sketch.num_strokes == sketch.num_strokes
    assert np.array_equal(back.sketch.closed, sketch.closed) and np.array_equal(back.sketch.filled, sketch.filled)
    assert np.abs(back.frames - animation.frames).max() <= 1e-2
