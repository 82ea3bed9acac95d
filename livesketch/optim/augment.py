"""Augmentations for score distillation: one random warp per pass, the same for every frame.

The paper (after VectorFusion) scores randomly warped renderings so the optimisation cannot cheat
with pixel-exact adversarial patterns: a random perspective (distortion 0.5), then a random resized
crop (area 0.4-1.0 of the image, square) back to the full size, with white where the warp leaves
the image. The same warp is applied to all frames of a video so it adds no fake motion.

Written with ``torch.nn.functional.grid_sample`` over a homography grid (no torchvision): the
perspective and the crop compose into ONE 3x3 homography that maps output pixels to input pixels,
so each pass costs one differentiable resampling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F


@dataclass(frozen=True)
class AugmentConfig:
    """Warp ranges.

    Attributes:
        distortion: how far (fraction of half the side) each corner may move inward in the
            perspective warp; 0 disables it.
        crop_scale: range of the crop's area as a fraction of the image's; (1, 1) disables it.
    """

    distortion: float = 0.5
    crop_scale: tuple[float, float] = (0.4, 1.0)


def homography(src: torch.Tensor, dst: torch.Tensor) -> torch.Tensor:
    """The 3x3 matrix H (float64) with ``H @ [src, 1] ~ [dst, 1]`` for four (4, 2) point pairs."""
    src = src.to(torch.float64)
    dst = dst.to(torch.float64)
    rows = []
    rhs = []
    for (x, y), (u, v) in zip(src.tolist(), dst.tolist()):
        rows.append([x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y])
        rows.append([0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y])
        rhs.extend([u, v])
    h = torch.linalg.solve(torch.tensor(rows, dtype=torch.float64), torch.tensor(rhs, dtype=torch.float64))
    return torch.cat([h, torch.ones(1, dtype=torch.float64)]).reshape(3, 3)


def sample_warp(size: int, generator: torch.Generator, config: AugmentConfig = AugmentConfig()) -> torch.Tensor:
    """Draw one warp: the (3, 3) float64 homography from OUTPUT pixel coordinates to INPUT ones.

    Pixel coordinates are continuous with (0, 0) at the top-left corner of the image and
    (size, size) at the bottom-right. Randomness comes only from ``generator`` (a CPU generator),
    so a seed gives the same warps on every device.
    """
    s = float(size)
    corners = torch.tensor([[0.0, 0.0], [s, 0.0], [s, s], [0.0, s]], dtype=torch.float64)
    # Perspective: each corner moves inward by up to distortion * half the side, per axis.
    inward = torch.tensor([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]], dtype=torch.float64)
    shift = torch.rand(4, 2, generator=generator, dtype=torch.float64) * (config.distortion * s / 2.0)
    moved = corners + inward * shift
    # The image's corners land on ``moved``; the sampling map goes the other way.
    persp_out_to_in = homography(moved, corners)
    # Square crop of a random area fraction at a random position (ratio 1 always fits a square).
    lo, hi = config.crop_scale
    area = lo + (hi - lo) * float(torch.rand(1, generator=generator, dtype=torch.float64))
    side = s * math.sqrt(area)
    x0, y0 = (torch.rand(2, generator=generator, dtype=torch.float64) * (s - side)).tolist()
    k = side / s
    crop_out_to_in = torch.tensor([[k, 0.0, x0], [0.0, k, y0], [0.0, 0.0, 1.0]], dtype=torch.float64)
    # Output pixel -> its place in the crop box of the perspective image -> the source pixel.
    return persp_out_to_in @ crop_out_to_in


def apply_warp(frames: torch.Tensor, warp: torch.Tensor) -> torch.Tensor:
    """Resample frames (F, C, H, W) in [0, 1] through ``warp`` (output -> input pixels), white outside.

    Bilinear and differentiable with respect to the frames; every frame gets the same warp.
    """
    f, _, h, w = frames.shape
    ys, xs = torch.meshgrid(
        torch.arange(h, dtype=torch.float64) + 0.5, torch.arange(w, dtype=torch.float64) + 0.5, indexing="ij"
    )
    pix = torch.stack([xs, ys, torch.ones_like(xs)], dim=-1) @ warp.T
    src = pix[..., :2] / pix[..., 2:]
    # grid_sample's normalised coordinates with align_corners=False: -1 and 1 are the outer edges.
    grid = torch.stack([src[..., 0] / w * 2.0 - 1.0, src[..., 1] / h * 2.0 - 1.0], dim=-1)
    grid = grid.to(device=frames.device, dtype=frames.dtype)[None].expand(f, h, w, 2)
    # Sample the ink (1 - image) with zero padding, so everything outside the source is white.
    ink = F.grid_sample(1.0 - frames, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    return 1.0 - ink


def augment(frames: torch.Tensor, generator: torch.Generator, config: AugmentConfig = AugmentConfig()) -> torch.Tensor:
    """One random perspective + resized crop, identical for all frames (F, C, H, W), white fill."""
    if frames.shape[-1] != frames.shape[-2]:
        raise ValueError("augment expects square frames")
    return apply_warp(frames, sample_warp(frames.shape[-1], generator, config))
