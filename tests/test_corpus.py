"""The paper's 20 sketches (../shared, skipped when absent): load, count, export, reload."""

from __future__ import annotations

import re

import numpy as np
import pytest
from lxml import etree

from livesketch import load_animation, load_svg, static_animation

from conftest import shared_sketch_paths

SVG = "{http://www.w3.org/2000/svg}"
PATHS = shared_sketch_paths()


def test_corpus_is_present_or_skipped(shared_sketch_dir) -> None:
    assert len(PATHS) == 20


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_sketch_loads_and_exports(path) -> None:
    source = path.read_text()
    sketch = load_svg(path)
    assert sketch.num_strokes == len(re.findall(r"<path\b", source))
    assert sketch.segments_per_stroke().tolist() == [1] * sketch.num_strokes  # single-cubic strokes
    assert sketch.warnings == [] and not sketch.closed.any() and not sketch.filled.any()
    np.testing.assert_allclose(sketch.widths, 3.0)
    # 256 x 256 without a viewBox: canvas pixels are the file's own numbers
    numbers = [float(v) for d in re.findall(r' d="([^"]+)"', source) for v in re.findall(r"-?[\d.]+(?:e-?\d+)?", d)]
    np.testing.assert_allclose(sketch.points.ravel(), numbers, atol=1e-9)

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
    assert np.abs(back.frames - animation.frames).max() <= 1e-2
