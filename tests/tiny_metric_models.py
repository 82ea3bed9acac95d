"""Tiny random CLIP and X-CLIP models in the transformers format, built here from configs (no download).

Each folder holds what the real repos hold: config.json + weights, preprocessor_config.json (224 px,
CLIP's normalisation) and a CLIP tokenizer (the tiny BPE vocabulary of livesketch.prior.tokenizer).
"""

from __future__ import annotations

from pathlib import Path

CLIP_MEAN = [0.48145466, 0.4578275, 0.40821073]
CLIP_STD = [0.26862954, 0.26130258, 0.27577711]
_LAYERS = dict(hidden_size=32, intermediate_size=37, num_hidden_layers=1, num_attention_heads=4)


def _processor_args() -> dict:
    return dict(
        size={"shortest_edge": 224}, crop_size={"height": 224, "width": 224}, image_mean=CLIP_MEAN, image_std=CLIP_STD
    )


def _text_config(folder: Path) -> dict:
    from livesketch.prior.tokenizer import write_tiny_tokenizer

    return dict(_LAYERS, vocab_size=write_tiny_tokenizer(folder), max_position_embeddings=77)


def make_tiny_clip(folder: Path) -> Path:
    """A CLIPModel (ViT 224/32) with CLIPImageProcessor and tokenizer, saved in ``folder``."""
    import torch
    from transformers import CLIPConfig, CLIPImageProcessor, CLIPModel

    torch.manual_seed(0)
    config = CLIPConfig(
        text_config=_text_config(folder), vision_config=dict(_LAYERS, image_size=224, patch_size=32), projection_dim=16
    )
    CLIPModel(config).save_pretrained(folder)
    CLIPImageProcessor(**_processor_args()).save_pretrained(folder)
    return folder


def make_tiny_xclip(folder: Path, num_frames: int = 8) -> Path:
    """An XCLIPModel seeing ``num_frames`` frames, with VideoMAEImageProcessor and tokenizer."""
    import torch
    from transformers import VideoMAEImageProcessor, XCLIPConfig, XCLIPModel

    torch.manual_seed(0)
    vision = dict(
        _LAYERS,
        image_size=224,
        patch_size=32,
        num_frames=num_frames,
        mit_hidden_size=16,
        mit_intermediate_size=24,
        mit_num_hidden_layers=1,
        mit_num_attention_heads=2,
    )
    config = XCLIPConfig(
        text_config=_text_config(folder),
        vision_config=vision,
        projection_dim=16,
        prompt_layers=1,
        prompt_num_attention_heads=2,
    )
    XCLIPModel(config).save_pretrained(folder)
    VideoMAEImageProcessor(**_processor_args()).save_pretrained(folder)
    return folder
