"""``livesketch render`` and ``livesketch bench raster``."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from PIL import Image
from test_raster_cases import two_strokes

import livesketch
from livesketch.bench import raster as raster_bench
from livesketch.bench.raster import default_sketch, moving_frames
from livesketch.cli import main
from livesketch.raster.reference import sketch_svg


def write_sketch(tmp_path):
    path = tmp_path / "sketch.svg"
    path.write_text(sketch_svg(two_strokes(canvas=64)))
    return path


def test_render_writes_the_rasterizers_png(tmp_path):
    src = write_sketch(tmp_path)
    out = tmp_path / "out.png"
    assert main(["render", str(src), "-o", str(out), "--size", "96"]) == 0
    pixels = np.asarray(Image.open(out))
    assert pixels.shape == (96, 96, 3)
    expected = livesketch.render(livesketch.load_svg(src), size=96)[0].permute(1, 2, 0).numpy() * 255
    assert np.abs(pixels - expected).max() <= 0.51


def test_render_errors_are_one_line_exit_2(tmp_path, capsys):
    src = write_sketch(tmp_path)
    assert main(["render", str(src), "-o", str(tmp_path / "missing" / "x.png")]) == 2
    assert main(["render", str(tmp_path / "nope.svg"), "-o", str(tmp_path / "x.png")]) == 2
    assert main(["render", str(src), "-o", str(tmp_path / "x.png"), "--size", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("livesketch: error: ") for line in err)


def test_bench_raster_prints_one_json_line(tmp_path, capsys):
    src = write_sketch(tmp_path)
    threads = torch.get_num_threads()
    try:
        assert (
            main(
                [
                    "bench",
                    "raster",
                    "--sketch",
                    str(src),
                    "--frames",
                    "3",
                    "--size",
                    "32",
                    "--repeat",
                    "1",
                    "--threads",
                    "1",
                ]
            )
            == 0
        )
    finally:
        torch.set_num_threads(threads)
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    result = json.loads(lines[0])
    assert result["frames"] == 3 and result["size"] == 32 and result["threads"] == 1 and result["strokes"] == 2
    for key in ("forward_ms", "forward_backward_ms", "cairosvg_forward_ms", "ratio_fwd_bwd_to_cairo"):
        assert result[key] > 0
    assert result["peak_mb"] >= 0 and result["process_peak_rss_mb"] > 0
    assert abs(result["ratio_fwd_bwd_to_cairo"] - result["forward_backward_ms"] / result["cairosvg_forward_ms"]) < 0.01


def test_bench_refuses_cuda_without_a_gpu(tmp_path, capsys):
    if torch.cuda.is_available():
        pytest.skip("a GPU is present")
    threads = torch.get_num_threads()
    try:
        assert main(["bench", "raster", "--device", "cuda", "--sketch", str(write_sketch(tmp_path))]) == 2
    finally:
        torch.set_num_threads(threads)
    assert "CUDA" in capsys.readouterr().err


def test_bench_default_sketch_and_moving_frames(tmp_path, monkeypatch):
    # a paper sketch when ../shared is there, else the first project example; both in every checkout
    shared = raster_bench.SHARED_SKETCH
    assert default_sketch() == (shared if shared.is_file() else sorted(raster_bench.EXAMPLES.glob("*.svg"))[0])
    monkeypatch.setattr(raster_bench, "SHARED_SKETCH", tmp_path / "absent.svg")
    path = default_sketch()
    assert path.parent == raster_bench.EXAMPLES and livesketch.load_svg(path).num_strokes >= 5
    points = np.zeros((5, 2))
    frames = moving_frames(points, 24)
    assert frames.shape == (24, 5, 2) and 0 < np.abs(frames).max() <= 2.0
    assert not np.allclose(frames[0], frames[6])
