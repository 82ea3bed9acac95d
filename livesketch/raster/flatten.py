"""Cubic Bezier segments to polylines, with a curvature-adaptive, bucketed piece count.

Flattening is a fixed linear map from control points to polyline vertices, so it runs under
plain autograd (the tensors are tiny); the per-pixel work downstream has its own backward.
"""

from __future__ import annotations

import torch

from livesketch.raster.config import BUCKETS


def segment_counts(ctrl: torch.Tensor, tolerance: float) -> torch.Tensor:
    """(F, M) pieces per cubic from Wang's formula, rounded up to a bucket of :data:`BUCKETS`.

    ``ctrl`` is (F, M, 4, 2) in output px. The bound ``sqrt(0.75 * max|second difference| / tol)``
    guarantees the polyline stays within ``tolerance`` of the curve.
    """
    with torch.no_grad():
        d1 = (ctrl[:, :, 0] - 2 * ctrl[:, :, 1] + ctrl[:, :, 2]).norm(dim=-1)
        d2 = (ctrl[:, :, 1] - 2 * ctrl[:, :, 2] + ctrl[:, :, 3]).norm(dim=-1)
        need = torch.sqrt(0.75 * torch.maximum(d1, d2) / tolerance)
        buckets = torch.tensor(BUCKETS, dtype=need.dtype, device=need.device)
        # Index of the first bucket that is enough; curves needing more than the last get the last.
        which = torch.searchsorted(buckets, need.contiguous()).clamp(max=len(BUCKETS) - 1)
        return torch.tensor(BUCKETS, device=need.device)[which]


def _bernstein(k: int, like: torch.Tensor) -> torch.Tensor:
    """(k + 1, 4) cubic Bernstein weights at t = j / k; exact 0/1 at the ends so joints coincide."""
    j = torch.arange(k + 1, dtype=like.dtype, device=like.device)
    t, s = j / k, (k - j) / k
    return torch.stack([s**3, 3 * t * s**2, 3 * t**2 * s, t**3], dim=1)


def flatten(ctrl: torch.Tensor, counts: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Flatten every (frame, cubic) into ``counts[f, m]`` straight pieces.

    Args:
        ctrl: (F, M, 4, 2) control points.
        counts: (F, M) pieces per cubic, each a member of :data:`BUCKETS`.

    Returns:
        ``(a, b, frame, segment)``: piece start and end points (P, 2) and the frame and cubic each
        piece belongs to (P,), grouped by bucket.
    """
    parts_a, parts_b, parts_f, parts_m = [], [], [], []
    for k in BUCKETS:
        idx = (counts == k).nonzero()
        if idx.numel() == 0:
            continue
        f, m = idx[:, 0], idx[:, 1]
        w = _bernstein(k, ctrl)[None, :, :, None]
        c = ctrl[f, m][:, None]
        # Elementwise and end-symmetric, so a reversed curve and a lone frame round the same way.
        verts = (w[:, :, 0] * c[:, :, 0] + w[:, :, 3] * c[:, :, 3]) + (
            w[:, :, 1] * c[:, :, 1] + w[:, :, 2] * c[:, :, 2]
        )
        parts_a.append(verts[:, :-1].reshape(-1, 2))
        parts_b.append(verts[:, 1:].reshape(-1, 2))
        parts_f.append(f.repeat_interleave(k))
        parts_m.append(m.repeat_interleave(k))
    if not parts_a:
        empty = ctrl.new_zeros((0, 2))
        none = torch.zeros(0, dtype=torch.long, device=ctrl.device)
        return empty, empty, none, none
    return torch.cat(parts_a), torch.cat(parts_b), torch.cat(parts_f), torch.cat(parts_m)
