"""The ModelScope architecture kept as data: published parameter counts on the meta device; tokenizer."""

from __future__ import annotations

import pytest
import torch
from transformers import CLIPTokenizer

from livesketch.prior.architecture import build_component, build_components, component_config
from livesketch.prior.tokenizer import BOS, EOS, learn_merges, write_tiny_tokenizer


def test_modelscope_parameter_counts_on_the_meta_device():
    parts = build_components("modelscope", device="meta")
    counts = parts.parameter_counts()
    assert counts["unet"] == 1_411_233_860
    assert round(counts["vae"] / 1e6, 2) == 83.65
    assert round(counts["text_encoder"] / 1e6, 1) == 340.4
    assert round(sum(p.numel() for p in parts.vae.encoder.parameters()) / 1e6, 1) == 34.2
    assert all(p.is_meta for p in parts.unet.parameters())


def test_modelscope_configs_are_the_published_ones():
    unet = component_config("modelscope", "unet")
    assert unet["block_out_channels"] == [320, 640, 1280, 1280] and unet["cross_attention_dim"] == 1024
    assert component_config("modelscope", "vae")["scaling_factor"] == 0.18215
    scheduler = build_component("modelscope", "scheduler")
    assert type(scheduler).__name__ == "DDIMScheduler"
    assert scheduler.config.beta_schedule == "scaled_linear" and scheduler.config.num_train_timesteps == 1000
    assert scheduler.config.prediction_type == "epsilon" and not scheduler.config.clip_sample
    torch.testing.assert_close(scheduler.betas[[0, -1]], torch.tensor([0.00085, 0.012]))


def test_unknown_architecture_or_component():
    with pytest.raises(ValueError, match="architecture"):
        component_config("cogvideox", "unet")
    with pytest.raises(ValueError, match="component"):
        component_config("tiny", "transformer")
    with pytest.raises(ValueError, match="has no component 'unet'"):
        component_config("wan", "unet")


def test_random_weights_in_a_chosen_dtype():
    unet = build_component("tiny", "unet", dtype=torch.bfloat16)
    assert unet.dtype == torch.bfloat16 and not unet.training


def test_tiny_tokenizer_reads_like_clip(tmp_path):
    size = write_tiny_tokenizer(tmp_path)
    tokenizer = CLIPTokenizer.from_pretrained(tmp_path)
    assert len(tokenizer) == size and tokenizer.model_max_length == 77
    encoded = tokenizer("A Cat dancing", padding="max_length", max_length=77, truncation=True).input_ids
    assert len(encoded) == 77
    assert encoded[0] == tokenizer.convert_tokens_to_ids(BOS) and encoded[4] == tokenizer.convert_tokens_to_ids(EOS)
    assert tokenizer.convert_ids_to_tokens(encoded[1:4]) == ["a</w>", "cat</w>", "dancing</w>"]
    assert tokenizer.decode(encoded, skip_special_tokens=True) == "a cat dancing"
    # an unseen word still tokenizes, byte by byte where no merge applies
    assert tokenizer.decode(tokenizer("zyx qü").input_ids, skip_special_tokens=True) == "zyx qü"


def test_bpe_merges_most_frequent_pair_first():
    merges = learn_merges(["ab", "ab", "ab", "cd"], 2)
    assert merges[0] == ("a", "b</w>")
    assert merges[1] == ("c", "d</w>")


def test_wan_configs_are_the_published_ones_on_the_meta_device():
    """Wan 2.1 T2V 1.3B: dim 1536 (12 heads of 128), 30 layers, ffn 8960; its files hold 1.42B
    transformer parameters (5.68 GB in fp32), umT5-XXL 5.68B (11.4 GB in bf16), the VAE 127M."""
    transformer = build_component("wan", "transformer", device="meta")
    config = transformer.config
    assert config.num_attention_heads * config.attention_head_dim == 1536 and config.num_layers == 30
    assert config.ffn_dim == 8960 and tuple(config.patch_size) == (1, 2, 2)
    assert round(sum(p.numel() for p in transformer.parameters()) / 1e9, 2) == 1.42
    text = build_component("wan", "text_encoder", device="meta")
    assert (
        type(text).__name__ == "UMT5EncoderModel" and round(sum(p.numel() for p in text.parameters()) / 1e9, 2) == 5.68
    )
    vae = build_component("wan", "vae", device="meta")
    assert vae.config.z_dim == 16 and len(vae.config.latents_mean) == len(vae.config.latents_std) == 16
    assert round(sum(p.numel() for p in vae.parameters()) / 1e6) == 127
    scheduler = build_component("wan", "scheduler")
    assert type(scheduler).__name__ == "UniPCMultistepScheduler"
    assert scheduler.config.prediction_type == "flow_prediction" and scheduler.config.flow_shift == 3.0
