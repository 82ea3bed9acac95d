"""The Wan family's costs: bench flops on the meta device with the published 1.3B configs (the
issue's goal of <= 10 PFLOP and <= 8 GB at 256 x 256, 17 frames, the family's recipe), the same
JSON keys as ModelScope's count, and bench gpu's Wan run exercised on the tiny architecture."""

from __future__ import annotations

import pytest

from livesketch.bench.flops import count
from livesketch.bench.gpu import wan_animate


@pytest.mark.timeout(600)  # one meta-device count of the full model: ~15 s of CPU, more on a loaded box
def test_wan_at_256_px_meets_the_flop_and_memory_goal():
    wan = count("wan", resolution=(256, 256), checkpointing="on")
    assert wan["recipe"] == "fast" and wan["frames"] == 17 and wan["dtype"] == "bfloat16"
    assert wan["parameters"]["unet"] == 1_418_996_800
    # [unconditional, conditional] through the transformer: 1,280 tokens, ~3.8 TFLOP each
    assert wan["per_step_tflop"]["unet"] == pytest.approx(2 * 3.78, rel=0.02)
    # the encoder's forward again in the backward pass (chunk by chunk), and its backward
    assert wan["per_step_tflop"]["backward"] > 1.9 * wan["per_step_tflop"]["encode"]
    assert wan["animation_pflop"] <= 10 and wan["peak_gb"] <= 8


def test_wan_counts_have_modelscope_s_keys():
    wan = count("wan-tiny", frames=5, resolution=(32, 32), size=64)
    ms = count("tiny", frames=4, size=64, recipe="fast")
    assert set(wan) == set(ms) and set(wan["per_step_tflop"]) == set(ms["per_step_tflop"])
    assert wan["chunk"] is None and wan["encoder_grad_frames"] == 5 and wan["resolution"] == [32, 32]
    assert all(wan["per_step_tflop"][k] > 0 for k in ("render", "encode", "unet", "backward"))


def test_bench_gpu_s_wan_run_works_on_the_tiny_architecture(one_torch_thread):
    result = wan_animate(2, "cpu", (32, 32), "on", arch="wan-tiny")
    assert result["recipe"] == "fast" and result["frames"] == 17 and result["resolution"] == [32, 32]
    assert result["checkpointed"] is True and result["ms_per_step"] > 0 and result["animation_s"] > 0
    assert result["peak_gpu_mb"] is None and result["peak_prompt_gpu_mb"] is None  # no CUDA here
