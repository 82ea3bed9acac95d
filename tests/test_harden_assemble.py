"""``livesketch assemble`` keeps every frame's geometry as drawn, also where it leaves the canvas.

Frames were read as still sketches, which are cut where the document's viewport ends
(livesketch.svg.clip): a drawing moving partly out of view changed shape from frame to frame
(a 30 px translation assembled 1.4 px off, a 1.25x scale 0.8 px) or failed as "a different
stroke structure".
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from livesketch import Animation, load_animation, load_svg
from livesketch.cli import main
from livesketch.cli.sketch import assemble_frames

SAILBOAT = Path(__file__).resolve().parents[1] / "livesketch" / "examples" / "sailboat.svg"


def _moves(points: np.ndarray, kind: str, count: int = 4) -> np.ndarray:
    """(count, N, 2) frames: a 30 px translation or a 1.25x scale about the centre, reached at the end."""
    t = np.linspace(0.0, 1.0, count)[:, None, None]
    if kind == "translate":
        return points[None] + t * np.array([30.0, 0.0])
    centre = points.mean(axis=0)
    return centre + (points[None] - centre) * (1.0 + 0.25 * t)


def _frame_files(tmp_path: Path, truth: Animation) -> list[Path]:
    """The truth's frames as per-frame SVGs, with enough decimals to compare at 1e-3 px."""
    paths = []
    for i in range(truth.num_frames):
        path = tmp_path / f"frame_{i:03d}.svg"
        path.write_text(truth.frame_svg(i, precision=6), encoding="utf-8")
        paths.append(path)
    return paths


@pytest.mark.parametrize("kind", ["translate", "scale"])
def test_assembled_frames_keep_the_geometry_past_the_canvas_edge(tmp_path, kind: str) -> None:
    sketch = load_svg(SAILBOAT, clip_edge=False)
    truth = Animation(sketch, _moves(sketch.points, kind))
    assert truth.frames[-1].max() > sketch.canvas  # part of the drawing leaves the canvas
    got = assemble_frames(_frame_files(tmp_path, truth), fps=8.0)
    assert got.frames.shape == truth.frames.shape
    np.testing.assert_allclose(got.frames, truth.frames, atol=1e-3, rtol=0)


def test_the_assemble_command_writes_the_frames_as_drawn(tmp_path, capsys) -> None:
    sketch = load_svg(SAILBOAT, clip_edge=False)
    truth = Animation(sketch, _moves(sketch.points, "translate"))
    out = tmp_path / "assembled.svg"
    code = main(["assemble", *map(str, _frame_files(tmp_path, truth)), "-o", str(out)])
    assert code == 0 and capsys.readouterr().out.strip() == str(out)
    back = load_animation(out)
    assert back.num_frames == truth.num_frames
    np.testing.assert_allclose(back.frames, truth.frames, atol=0.01, rtol=0)  # the SVG's 2 decimals
