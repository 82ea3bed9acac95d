"""FLOP and live-byte counting (bench flops) against hand counts, and the recipes' cost goals."""

from __future__ import annotations

import json

import pytest
import torch
import torch.nn.functional as F

from livesketch.bench.cost import CostMode, fused_attention
from livesketch.bench.flops import count
from livesketch.cli import main
from livesketch.prior.architecture import build_component


def test_linear_and_conv_flops_match_hand_counts():
    lin = torch.nn.Linear(16, 32, device="meta")
    conv = torch.nn.Conv2d(3, 8, 3, padding=1, device="meta")
    with CostMode() as mode:
        mode.phase = "linear"
        lin(torch.empty(8, 16, device="meta"))
        mode.phase = "conv"
        conv(torch.empty(2, 3, 16, 16, device="meta"))
    assert mode.dense[("linear", "meta")] == 2 * 8 * 16 * 32  # multiply-adds of the weight
    assert mode.dense[("conv", "meta")] == 2 * (2 * 8 * 16 * 16) * (3 * 3 * 3)
    # the biases are added inside addmm / convolution, whose formulas count the products only
    assert mode.total("linear") == mode.dense[("linear", "meta")]
    assert mode.total("conv") == mode.dense[("conv", "meta")]
    with CostMode() as mode:
        torch.empty(5, 7, device="meta").relu()
    assert mode.total() == 35  # a pointwise op: one per output element


def test_live_bytes_follow_storage_lifetimes():
    weight = torch.empty(100, device="meta")  # 400 bytes, resident
    with CostMode([weight], extra_bytes=1000) as mode:
        a = torch.empty(1000, device="meta")  # 4000
        b = torch.empty(500, device="meta")  # 2000
        view = weight.t()  # a view of a resident tensor is no new memory
        del a
        c = torch.empty(250, device="meta")  # 1000
    assert mode.peak == 400 + 1000 + 4000 + 2000
    assert mode.live == 400 + 1000 + 2000 + 1000
    del b, c, view


def test_tiny_unet_step_matches_a_count_by_layer():
    """Every conv, linear and attention of a tiny UNet call, counted from shapes by hooks."""
    unet = build_component("tiny", "unet", device="meta")
    hand = 0

    def layer(module, inputs, output):
        nonlocal hand
        w = module.weight
        hand += 2 * output.numel() * w[0].numel()  # per output: one multiply-add per weight of its filter / row

    hooks = [
        m.register_forward_hook(layer)
        for m in unet.modules()
        if isinstance(m, (torch.nn.Linear, torch.nn.Conv2d, torch.nn.Conv3d))
    ]
    original = F.scaled_dot_product_attention

    def attention(q, k, v, *args, **kwargs):
        nonlocal hand
        hand += 4 * q.shape[:-2].numel() * q.shape[-2] * k.shape[-2] * q.shape[-1]  # QK^T and AV
        return original(q, k, v, *args, **kwargs)

    F.scaled_dot_product_attention = attention
    try:
        with torch.no_grad(), CostMode() as mode:
            unet(
                torch.empty(2, 4, 3, 8, 8, device="meta"),
                torch.tensor([10, 10], device="meta"),
                encoder_hidden_states=torch.empty(2, 77, unet.config.cross_attention_dim, device="meta"),
            )
    finally:
        F.scaled_dot_product_attention = original
        for h in hooks:
            h.remove()
    assert hand > 0 and sum(mode.dense.values()) == hand


def test_fused_attention_counts_the_same_flops_without_the_score_matrix():
    q = torch.empty(2, 4, 256, 32, device="meta", dtype=torch.float16)
    results = []
    for fused in (False, True):
        with CostMode() as mode, fused_attention() if fused else torch.no_grad():
            F.scaled_dot_product_attention(q, q, q)
        results.append((sum(mode.dense.values()), mode.peak))
    (math_flops, math_peak), (fused_flops, fused_peak) = results
    assert math_flops == fused_flops == 4 * 2 * 4 * 256 * 256 * 32
    assert fused_peak < math_peak and math_peak >= 2 * 4 * 256 * 256 * 2  # the (L x L) scores


@pytest.mark.timeout(900)  # four meta-device counts of the full model: ~30 s of CPU, more on a loaded box
def test_recipes_meet_their_flop_and_memory_goals():
    """The issue's goals at 24 frames, 256 px, fp16, counted with the real ModelScope configs."""
    paper = count(recipe="paper", checkpointing="off")
    assert paper["animation_pflop"] <= 56  # no recomputation when memory allows
    assert paper["per_step_tflop"]["encode"] == pytest.approx(2 * 6.55, rel=0.01)
    assert paper["per_step_tflop"]["unet"] == pytest.approx(2 * 14.67, rel=0.01)
    checkpointed = count(recipe="paper", checkpointing="on")
    assert checkpointed["peak_gb"] <= 6 < paper["peak_gb"]
    fast = count(recipe="fast", checkpointing="on")
    assert fast["animation_pflop"] <= 14 and fast["animation_pflop"] <= paper["animation_pflop"] / 4
    assert fast["peak_gb"] <= 4
    taesd = count(recipe="fast", encoder="taesd", checkpointing="on")
    assert taesd["animation_pflop"] <= 9 and taesd["peak_gb"] <= 4
    assert taesd["per_step_tflop"]["encode"] < fast["per_step_tflop"]["encode"] / 5


def test_bench_flops_cli_prints_the_documented_keys(capsys):
    assert main(["bench", "flops", "--arch", "tiny", "--frames", "4", "--size", "64", "--recipe", "fast"]) == 0
    result = json.loads(capsys.readouterr().out.strip())
    for key in ("recipe", "encoder", "frames", "steps", "step_tflop", "animation_pflop", "peak_gb", "h100_bound_s"):
        assert key in result, key
    assert set(result["per_step_tflop"]) == {"render", "encode", "unet", "backward", "optimizer"}
    assert result["per_step_tflop"]["render"] > 0 and result["per_step_tflop"]["optimizer"] > 0
    assert result["recipe"] == "fast" and result["steps"] == 400 and result["frames"] == 4


def test_bench_gpu_without_cuda_exits_2_with_one_line(capsys):
    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA: bench gpu would run")
    assert main(["bench", "gpu"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "CUDA" in err[0]
