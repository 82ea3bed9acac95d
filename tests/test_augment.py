"""Augmentation: one warp for all frames, white fill, the specified ranges, differentiable."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from livesketch.optim.augment import AugmentConfig, apply_warp, augment, homography, sample_warp


def _frames(n: int = 3, size: int = 32, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.rand(n, 3, size, size, generator=g)


def test_same_warp_for_every_frame():
    frames = _frames(4)
    out = augment(frames, torch.Generator().manual_seed(7))
    warp = sample_warp(32, torch.Generator().manual_seed(7))
    for i in range(4):
        assert torch.allclose(out[i : i + 1], apply_warp(frames[i : i + 1], warp), atol=1e-6)
    same = frames[:1].expand(3, -1, -1, -1).clone()
    warped = augment(same, torch.Generator().manual_seed(3))
    assert torch.equal(warped[0], warped[1]) and torch.equal(warped[1], warped[2])


def test_white_fill_and_white_stays_white():
    white = torch.ones(2, 3, 32, 32)
    assert torch.allclose(augment(white, torch.Generator().manual_seed(1)), white, atol=1e-6)
    black = torch.zeros(1, 3, 32, 32)
    g = torch.Generator().manual_seed(2)
    filled = [augment(black, g) for _ in range(10)]
    # Some warps leave the image (perspective pulls the corners in): those pixels are pure white.
    assert any(bool((f == 1.0).any()) for f in filled)
    assert all(bool((f >= 0).all() and (f <= 1).all()) for f in filled)


def test_identity_settings_change_nothing():
    frames = _frames(2)
    out = augment(frames, torch.Generator().manual_seed(0), AugmentConfig(distortion=0.0, crop_scale=(1.0, 1.0)))
    assert torch.allclose(out, frames, atol=1e-5)


def test_crop_warp_equals_crop_then_resize():
    frames = _frames(1, size=16)
    k = 0.5  # the top-left quarter, scaled up 2x
    warp = torch.tensor([[k, 0.0, 0.0], [0.0, k, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)
    out = apply_warp(frames, warp)
    crop = frames[..., :8, :8]
    ref = F.interpolate(crop, scale_factor=2, mode="bilinear", align_corners=False)
    # Inside the crop box the two agree; on its outer border the warp reads the neighbouring pixels.
    assert torch.allclose(out[..., 1:-1, 1:-1], ref[..., 1:-1, 1:-1], atol=1e-5)


def test_sampled_ranges_match_the_paper():
    size = 64.0
    g = torch.Generator().manual_seed(5)
    areas = []
    for _ in range(200):
        w = sample_warp(64, g, AugmentConfig(distortion=0.0))
        k, x0, y0 = float(w[0, 0]), float(w[0, 2]), float(w[1, 2])
        areas.append(k * k)
        assert 0 <= x0 and x0 + k * size <= size + 1e-9 and 0 <= y0 and y0 + k * size <= size + 1e-9
        assert abs(float(w[0, 1])) < 1e-12 and abs(float(w[1, 1]) - k) < 1e-12  # square crop, ratio 1
    assert min(areas) >= 0.4 - 1e-9 and max(areas) <= 1.0 + 1e-9
    assert min(areas) < 0.5 and max(areas) > 0.9
    corners = torch.tensor([[0, 0, 1], [size, 0, 1], [size, size, 1], [0, size, 1]], dtype=torch.float64)
    for _ in range(50):
        w = sample_warp(64, g, AugmentConfig(crop_scale=(1.0, 1.0)))
        landed = corners @ torch.linalg.inv(w).T
        landed = landed[:, :2] / landed[:, 2:]
        inward = torch.tensor([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=torch.float64)
        moved = (landed - corners[:, :2]) * inward
        assert bool((moved >= -1e-6).all() and (moved <= 0.5 * size / 2 + 1e-6).all())


def test_homography_maps_the_four_points():
    src = torch.tensor([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    dst = torch.tensor([[1.0, 2.0], [9.0, 1.0], [11.0, 12.0], [-1.0, 8.0]])
    h = homography(src, dst)
    p = torch.cat([src.double(), torch.ones(4, 1, dtype=torch.float64)], 1) @ h.T
    assert torch.allclose(p[:, :2] / p[:, 2:], dst.double(), atol=1e-9)


def test_deterministic_and_differentiable():
    frames = _frames(2).requires_grad_(True)
    a = augment(frames, torch.Generator().manual_seed(11))
    b = augment(frames, torch.Generator().manual_seed(11))
    assert torch.equal(a, b)
    a.sum().backward()
    assert frames.grad is not None and frames.grad.abs().sum() > 0
