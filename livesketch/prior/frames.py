"""Bring rendered frames to a backbone's native resolution, differentiably.

Frames are scaled to fit (aspect ratio kept) and centred on white: a square sketch becomes a
320x320 picture between white side bars on ZeroScope's 576x320 canvas, and is simply resized for
ModelScope's 256x256.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F


def fit_frames(frames: torch.Tensor, resolution: tuple[int, int]) -> torch.Tensor:
    """Resize (F, C, H, W) frames in [0, 1] to ``resolution`` = (height, width) on a white letterbox."""
    height, width = resolution
    h, w = frames.shape[-2:]
    if (h, w) == (height, width):
        return frames
    scale = min(height / h, width / w)
    new_h, new_w = max(1, round(h * scale)), max(1, round(w * scale))
    if (new_h, new_w) != (h, w):
        # antialias only matters (and only applies) when shrinking
        frames = F.interpolate(frames, size=(new_h, new_w), mode="bilinear", align_corners=False, antialias=scale < 1)
    top, left = (height - new_h) // 2, (width - new_w) // 2
    return F.pad(frames, (left, width - new_w - left, top, height - new_h - top), value=1.0)
