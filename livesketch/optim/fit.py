"""Fit the displacement field to a reference video with an image loss: motion made elsewhere (any
video generator, a hand-drawn flipbook) carried by the sketch's own strokes.

Same field, same loop (:func:`livesketch.optim.loop.run_passes`) and same outputs as ``animate``; the
SDS passes are replaced by ONE pass per step whose loss compares the rendered frames with the
reference and steps all of the field's parameters (shared + local at ``lr_local``, global at
``lr_global``). No augmentation: the reference is pixel-aligned.

The loss is coarse-to-fine for reach: thin strokes give an image loss no gradient once a stroke
and its target stop overlapping, so the loss is a sum of mean squared errors of the ink
(1 - luminance) over an average-pooling pyramid (factors 1, 2, 4, ... 2**levels). Coarse levels
see strokes that are tens of pixels apart; their weight decays over the run
(``(1 - s/steps) ** 2`` for every level but the finest) so the end of the run is pixel-accurate.
Each level's MSE is multiplied by its pooling factor, which keeps the levels' gradients on the same
order of magnitude (pooling averages the ink away).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
import torch.nn.functional as F

from livesketch import checks
from livesketch.errors import AnimationError
from livesketch.limits import LIMITS
from livesketch.optim.animate import check_sketch, load_sketch
from livesketch.optim.config import RunSettings
from livesketch.optim.loop import Control, Progress, run_passes
from livesketch.optim.passes import Pass, build_field, field_groups
from livesketch.optim.provenance import base_info, fingerprint
from livesketch.optim.reference import frame_count, load_reference

if TYPE_CHECKING:
    from livesketch.sketch import Sketch


@dataclass
class FitConfig(RunSettings):
    """Settings of :func:`fit`; see RunSettings for the shared ones.

    Attributes:
        lr_local: base rate of the shared + local parameters (higher than SDS's: the loss is clean).
        lr_global: base rate of the global parameters.
        levels: depth of the pooling pyramid; reach is about ``2 ** levels`` pixels of the render.
        frames: None (the default) makes as many frames as the reference has (:meth:`for_reference`).
    """

    frames: int | None = None
    steps: int = 300
    lr_local: float = 2e-3
    lr_global: float = 1e-2
    levels: int = 5

    def for_reference(self, reference: str | Path | np.ndarray) -> FitConfig:
        """These settings with ``frames`` set: the reference's own frame count when None (at most
        LIMITS.frames: a longer reference is sampled at that many evenly spaced times)."""
        if self.frames is not None:
            return self
        return replace(self, frames=min(frame_count(reference), LIMITS.frames))

    def validate(self) -> None:
        """Raise AnimationError (one line) on settings that cannot run."""
        if self.frames is None:
            raise AnimationError("frames is not set; call FitConfig.for_reference(reference) or pass frames")
        super().validate()
        checks.whole(self.levels, "levels", 0, 8, error=AnimationError)
        if self.lr_local is None:
            raise AnimationError("lr_local must be a positive number, not None")


def pyramid_loss(frames: torch.Tensor, target: torch.Tensor, levels: int, coarse_weight: float) -> torch.Tensor:
    """Sum over the pooling pyramid of ``factor * MSE(ink)``; levels above 0 weighted by ``coarse_weight``."""
    ink = 1.0 - frames.mean(dim=1, keepdim=True)
    ink_t = 1.0 - target.mean(dim=1, keepdim=True)
    total = F.mse_loss(ink, ink_t)
    for level in range(1, levels + 1):
        if ink.shape[-1] < 2 or coarse_weight == 0.0:
            break
        ink, ink_t = F.avg_pool2d(ink, 2), F.avg_pool2d(ink_t, 2)
        total = total + coarse_weight * (2**level) * F.mse_loss(ink, ink_t)
    return total


def fit(
    sketch: Sketch | str | Path,
    reference: str | Path | np.ndarray,
    *,
    config: FitConfig | None = None,
    callback: Callable[[Progress], None] | None = None,
    cancel: threading.Event | None = None,
    out_dir: str | Path | None = None,
    resume: bool = False,
    pause_at: int | None = None,
) -> Any:
    """Fit the sketch's displacement field to a reference video; returns a livesketch.Animation.

    Args:
        sketch: a Sketch, or an SVG path/text for :func:`livesketch.load_svg`.
        reference: a GIF/MP4 file, a folder of PNG frames, an animated SVG, or an array
            (T, H, W[, C]); resampled to ``config.frames`` frames (by default as many as it has)
            of ``config.size`` pixels.
        config, callback, cancel, out_dir, resume, pause_at: as for :func:`livesketch.animate`.
    """
    check_sketch(sketch)
    control = Control(callback, cancel, out_dir, resume, pause_at)
    config = _checked(config, reference, control)
    sketch = load_sketch(sketch)
    device = config.resolved_device()
    target = load_reference(reference, config.frames, config.size).to(device)
    field_ = build_field(sketch, config)
    groups = field_groups(field_, config.lr_local, config.lr_global)["joint"]

    def loss(frames: torch.Tensor, step: int) -> torch.Tensor:
        return pyramid_loss(frames, target, config.levels, (1.0 - step / config.steps) ** 2)

    passes = [Pass("image", groups, loss, timing="loss")]
    digest = _array_digest(target)
    info = base_info("fit", sketch, config, field_)
    info.update(reference={"frames": int(target.shape[0]), "size": int(target.shape[-1]), "digest": digest})
    run_fingerprint = fingerprint("fit", sketch, config, {"reference": digest})
    return run_passes(
        sketch,
        field_,
        passes,
        config,
        fingerprint=run_fingerprint,
        info=info,
        control=control,
        generators={"augment": torch.Generator().manual_seed(config.seed + 1)},
    )


def _checked(config: Any, reference: Any, control: Control) -> FitConfig:
    """The settings with ``frames`` known, once they and every other argument of :func:`fit` are
    valid: all but the frame count are checked before the reference is even opened to count its
    frames, so a bad value costs no decoding."""
    config = FitConfig() if config is None else config
    if not isinstance(config, FitConfig):
        raise AnimationError(f"config must be a FitConfig or None, not {checks.shown(config)}")
    if not isinstance(reference, np.ndarray):
        checks.path(reference, "reference", error=AnimationError)
    control.validate()
    (config if config.frames is not None else replace(config, frames=1)).validate()
    config = config.for_reference(reference)
    config.validate()
    return config


def _array_digest(frames: torch.Tensor) -> str:
    import hashlib

    return hashlib.sha256(frames.detach().cpu().numpy().tobytes()).hexdigest()[:16]
