"""Motion metrics from control points alone: what an animation does, measured without weights.

The core is the least-squares similarity transform (Umeyama 1991) taking frame 0's control points
``P`` to frame ``f``'s ``Q``: the rotation ``R``, uniform scale ``s`` and translation ``t`` that
minimise ``sum_i |s R p_i + t - q_i|^2``. With centred points ``p~ = p - mean(P)``, ``q~ = q -
mean(Q)`` the optimum has a closed form in two dimensions:

    a = sum(p~ . q~),  b = sum(p~ x q~)      (dot and 2-D cross products)
    angle = atan2(b, a),  s = sqrt(a^2 + b^2) / sum|p~|^2,  t = mean(Q) - s R mean(P)

The sketch lives in canvas pixels with y pointing down, so a positive ``angle`` turns x towards y:
clockwise as seen on screen. What the transform leaves over (``residual_px``, the rms distance
after it) is the local motion: the part of the animation that is not a rigid move of the whole.

The other measures of a point track ``x_i(f)`` (frame ``f``, control point ``i``), all in canvas
pixels and all from frame 0, so an animation read back from its SVG measures like the one in memory:

- displacement: ``|x_i(f) - x_i(0)|``, its mean and maximum over every frame and point;
- jitter: the mean squared second difference ``|x_i(f+1) - 2 x_i(f) + x_i(f-1)|^2`` over the
  interior frames, in px^2 per frame interval squared: 0 for any motion at constant speed, ``16 a^2``
  for a point flickering by ``+-a`` every frame, ``12 sigma^2`` for white noise of deviation sigma;
- loop error: the rms distance from the last frame to the first, the jump a looping player shows at
  the seam, to be read beside ``step_px`` (the rms distance between consecutive frames).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Similarity:
    """Per-frame similarity transforms from frame 0, each array of length F.

    Attributes:
        translation: (F, 2) movement of the centroid in canvas pixels (x right, y down).
        rotation_deg: (F,) angle in degrees, positive = clockwise on screen.
        scale: (F,) uniform scale factor (1 = unchanged).
        residual_px: (F,) rms distance between the transformed frame 0 and the frame.
    """

    translation: np.ndarray
    rotation_deg: np.ndarray
    scale: np.ndarray
    residual_px: np.ndarray


def similarity_to_first(frames: np.ndarray) -> Similarity:
    """The least-squares similarity transform from ``frames[0]`` to every frame of (F, N, 2)."""
    frames = np.asarray(frames, dtype=np.float64)
    if frames.ndim != 3 or frames.shape[-1] != 2 or frames.shape[1] < 1:
        raise ValueError(f"frames must have shape (F, N, 2); got {frames.shape}")
    return fit_similarity(frames[0], frames)[0]


def fit_similarity(base: np.ndarray, frames: np.ndarray) -> tuple[Similarity, np.ndarray]:
    """The least-squares similarity from (N, 2) ``base`` to every frame of (F, N, 2), and what it
    leaves: the (F, N, 2) residual vectors ``frame - fitted`` (their rms is ``residual_px``)."""
    base = np.asarray(base, dtype=np.float64)
    frames = np.asarray(frames, dtype=np.float64)
    base_mean = base.mean(axis=0)
    means = frames.mean(axis=1)
    p = base - base_mean
    q = frames - means[:, None, :]
    spread = float(np.sum(p * p))
    a = np.einsum("nk,fnk->f", p, q)
    b = np.einsum("n,fn->f", p[:, 0], q[:, :, 1]) - np.einsum("n,fn->f", p[:, 1], q[:, :, 0])
    angle = np.arctan2(b, a)
    scale = np.sqrt(a * a + b * b) / spread if spread > 0 else np.ones(len(frames))
    cos, sin = np.cos(angle), np.sin(angle)
    rotated = np.stack(
        [cos[:, None] * p[:, 0] - sin[:, None] * p[:, 1], sin[:, None] * p[:, 0] + cos[:, None] * p[:, 1]], axis=-1
    )
    left = frames - (scale[:, None, None] * rotated + means[:, None, :])
    residual = np.sqrt(np.mean(np.sum(left**2, axis=-1), axis=-1))
    return Similarity(means - base_mean, np.degrees(angle), scale, residual), left


def displacement(frames: np.ndarray) -> np.ndarray:
    """(F, N) distance of every point from where it is in frame 0."""
    frames = np.asarray(frames, dtype=np.float64)
    return np.linalg.norm(frames - frames[:1], axis=-1)


def jitter(frames: np.ndarray) -> float:
    """Mean squared second difference of every point's track (px^2); 0 with fewer than 3 frames."""
    frames = np.asarray(frames, dtype=np.float64)
    if len(frames) < 3:
        return 0.0
    second = frames[2:] - 2.0 * frames[1:-1] + frames[:-2]
    return float(np.mean(np.sum(second * second, axis=-1)))


def rms_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Root-mean-square distance between corresponding points of (N, 2) arrays ``a`` and ``b``."""
    return float(np.sqrt(np.mean(np.sum((np.asarray(a) - np.asarray(b)) ** 2, axis=-1))))


def loop_error(frames: np.ndarray) -> float:
    """The rms jump from the last frame back to the first (0 for a single frame)."""
    return rms_distance(frames[-1], frames[0])


def step_size(frames: np.ndarray) -> float:
    """The rms distance between consecutive frames, averaged over the F - 1 steps (0 for one frame)."""
    frames = np.asarray(frames, dtype=np.float64)
    if len(frames) < 2:
        return 0.0
    return float(np.mean(np.sqrt(np.mean(np.sum(np.diff(frames, axis=0) ** 2, axis=-1), axis=-1))))
