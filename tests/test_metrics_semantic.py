"""CLIP / X-CLIP plumbing with tiny random models, and the one-line error when a model can't be had."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from tiny_metric_models import CLIP_MEAN, CLIP_STD, make_tiny_clip, make_tiny_xclip

import livesketch
from livesketch.errors import MetricModelError
from livesketch.metrics import evaluate
from livesketch.metrics.semantic import (
    DEFAULT_CLIP,
    DEFAULT_XCLIP,
    ClipScorer,
    ModelSpec,
    XClipScorer,
    locate,
    uniform_indices,
)

FISH = "livesketch/examples/fish.svg"


@pytest.fixture(scope="module")
def scorers(tmp_path_factory):
    root = tmp_path_factory.mktemp("metric-models")
    clip = ClipScorer(ModelSpec("CLIP", str(make_tiny_clip(root / "clip")), "--clip"))
    xclip = XClipScorer(ModelSpec("X-CLIP", str(make_tiny_xclip(root / "xclip")), "--xclip"))
    return clip, xclip, root


def moving_fish(frames: int = 24) -> livesketch.Animation:
    sketch = livesketch.load_svg(FISH)
    shift = 3.0 * np.sin(2 * np.pi * np.arange(frames) / frames)
    return livesketch.Animation(sketch, sketch.points[None] + shift[:, None, None] * np.array([1.0, 0.0]))


def test_uniform_sampling_takes_the_centre_of_each_stretch():
    assert uniform_indices(24, 8).tolist() == [1, 4, 7, 10, 13, 16, 19, 22]
    assert uniform_indices(8, 8).tolist() == list(range(8))
    assert uniform_indices(4, 8).tolist() == [0, 0, 1, 1, 2, 2, 3, 3]


def test_clip_preprocessing_and_cosine(scorers):
    clip, _, _ = scorers
    white = np.full((256, 256, 3), 255, np.uint8)
    pixels = clip.processor(images=[white], return_tensors="pt")["pixel_values"]
    assert tuple(pixels.shape) == (1, 3, 224, 224)
    assert pixels[0, :, 0, 0].numpy() == pytest.approx((1 - np.array(CLIP_MEAN)) / np.array(CLIP_STD), abs=1e-5)
    drawing = livesketch.static_animation(livesketch.load_svg(FISH), 1)
    from livesketch.metrics.semantic import raster

    image = raster(drawing)[0]
    assert image.shape == (256, 256, 3) and (image[0, 0] == 255).all()  # white background
    assert clip.consistency(np.repeat(image[None], 3, axis=0), image) == pytest.approx(1.0, abs=1e-6)
    assert clip.consistency(np.full((1, 256, 256, 3), 30, np.uint8), image) < 0.999


def test_xclip_sees_8_uniform_frames_as_one_video(scorers):
    _, xclip, _ = scorers
    frames = np.stack([np.full((256, 256, 3), 10 * k, np.uint8) for k in range(24)])
    pixels = xclip.pixel_values(frames)
    assert tuple(pixels.shape) == (1, 8, 3, 224, 224)
    expected = (10 * uniform_indices(24, 8) / 255 - CLIP_MEAN[0]) / CLIP_STD[0]
    assert pixels[0, :, 0, 0, 0].numpy() == pytest.approx(expected, abs=1e-4)
    score = xclip.alignment(frames, "a fish swimming")
    assert -1.0 <= score <= 1.0


def test_evaluate_fills_both_metrics_and_the_still_scores_clip_one(scorers):
    clip, xclip, _ = scorers
    row = evaluate(moving_fish(), "a fish swimming", clip=clip, xclip=xclip)
    assert row["still"]["clip_consistency"] == pytest.approx(1.0, abs=1e-6)
    assert 0.0 < row["clip_consistency"] <= 1.0 + 1e-6
    assert isinstance(row["xclip_alignment"], float) and isinstance(row["still"]["xclip_alignment"], float)
    assert evaluate(moving_fish(), None, clip=clip, xclip=xclip)["xclip_alignment"] is None  # no prompt, no X-CLIP


def test_locate_errors(tmp_path):
    with pytest.raises(MetricModelError, match="does not exist"):
        locate(ModelSpec("CLIP", str(tmp_path / "missing"), "--clip"))
    with pytest.raises(MetricModelError, match="no config.json"):
        locate(ModelSpec("CLIP", str(tmp_path), "--clip"))


def test_unreachable_hub_is_one_line(monkeypatch):
    import huggingface_hub

    class Down:
        def model_info(self, *args, **kwargs):
            raise ConnectionError("connection refused\nmore detail")

    monkeypatch.setattr(huggingface_hub, "is_offline_mode", lambda: False)
    monkeypatch.setattr(huggingface_hub, "try_to_load_from_cache", lambda repo, name: None)
    monkeypatch.setattr(huggingface_hub, "HfApi", Down)
    with pytest.raises(MetricModelError, match="cannot reach the Hugging Face Hub") as info:
        locate(ModelSpec("X-CLIP", DEFAULT_XCLIP, "--xclip"))
    assert (
        "\n" not in str(info.value)
        and DEFAULT_XCLIP in str(info.value)
        and "--xclip /path/to/folder" in str(info.value)
    )


def run_eval(args: list[str], env: dict[str, str]) -> tuple[subprocess.CompletedProcess, float]:
    full_env = {k: v for k, v in os.environ.items() if not k.startswith(("HF_", "LIVESKETCH_"))} | env
    start = time.perf_counter()
    result = subprocess.run(
        [sys.executable, "-m", "livesketch", "eval", *args], env=full_env, capture_output=True, text=True, timeout=120
    )
    return result, time.perf_counter() - start


def test_offline_defaults_print_the_table_and_one_line(tmp_path):
    svg = moving_fish(8).write_svg(tmp_path / "fish.svg")
    result, elapsed = run_eval(
        [str(svg), "--prompt", "a fish"], {"HF_HUB_OFFLINE": "1", "HF_HOME": str(tmp_path / "hf")}
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("livesketch: error:") and "Traceback" not in result.stderr
    for model, flag in ((DEFAULT_CLIP, "--clip"), (DEFAULT_XCLIP, "--xclip")):
        assert model in lines[0] and f"{flag} /path/to/folder" in lines[0]
    assert "jitter" in result.stdout and "still" in result.stdout  # the weight-free table still printed
    assert elapsed < 60  # hang guard; the error itself comes before torch/transformers load a model


def test_offline_xclip_default_with_a_local_clip(tmp_path, scorers, monkeypatch, capsys):
    """In-process (the subprocess test above covers start-up): offline, nothing cached, CLIP from a folder."""
    import huggingface_hub

    from livesketch.cli import main

    monkeypatch.setattr(huggingface_hub, "is_offline_mode", lambda: True)
    monkeypatch.setattr(huggingface_hub, "try_to_load_from_cache", lambda repo, name: None)
    _, _, root = scorers
    svg = moving_fish(8).write_svg(tmp_path / "fish.svg")
    assert (
        main(["eval", str(svg), "--json", "--clip", str(root / "clip"), "--prompt", "a fish", "--device", "cpu"]) == 2
    )
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert (
        len(lines) == 1
        and DEFAULT_XCLIP in lines[0]
        and DEFAULT_CLIP not in lines[0]
        and "--xclip /path/to/folder" in lines[0]
    )
    row = json.loads(out)
    assert row["xclip_alignment"] is None and isinstance(row["clip_consistency"], float)
    assert row["still"]["clip_consistency"] == pytest.approx(1.0, abs=1e-6)
