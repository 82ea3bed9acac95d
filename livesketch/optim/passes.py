"""Passes: what one optimisation step is made of, and the field and parameter groups they step.

A step runs one or more passes; each renders every frame, scores them with its loss and steps its
own Adam over its parameter groups. SDS passes come from the run's recipe
(:mod:`livesketch.optim.recipes`): the paper's pass ``local`` steps the shared + local parameters
and pass ``global`` the shared + global ones, each drawing its own augmentation, timestep and noise;
``fast`` makes one ``joint`` pass that steps every parameter (as ``fit`` does). With a path
switched off its pass is skipped; the "no network" ablation has one pass over the free offsets.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import torch

from livesketch.field import DIRECT_LR_SCALE, DirectField, DisplacementField, GroupedField
from livesketch.optim.config import RunSettings

if TYPE_CHECKING:
    from livesketch.sketch import Sketch

#: (frames (F, 3, H, W), step index) -> scalar loss
LossFn = Callable[[torch.Tensor, int], torch.Tensor]


@dataclass
class Pass:
    """One render -> loss -> backward -> optimiser step within a step.

    Attributes:
        name: label of its losses in the loss curve (``local``, ``global``, ``image``).
        groups: Adam parameter groups as (parameters, base learning rate).
        loss: (frames (F, 3, H, W), step index) -> scalar loss.
        augment: warp the frames before the loss.
        roll: circularly shift the frames by a random amount before the loss (loop seams).
        timing: label of the loss's time in the timings (``prior`` or ``loss``).
    """

    name: str
    groups: list[tuple[list[torch.nn.Parameter], float]]
    loss: LossFn
    augment: bool = False
    roll: bool = False
    timing: str = "loss"
    optimizer: torch.optim.Optimizer | None = field(default=None, repr=False)


def build_field(
    sketch: Sketch, settings: RunSettings, moving: list[tuple[str, np.ndarray]] | None = None
) -> torch.nn.Module:
    """The field for these settings, initialised from ``settings.seed`` (the same on every device).

    With ``moving`` ((name, point indices) of the groups that move) a :class:`GroupedField` of one
    field per group, each on its group's points about its group's centre, built in that order.
    """
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(settings.seed)
        if moving is None:
            return _field(sketch.points, sketch.canvas, settings)
        parts = [(name, idx, _field(sketch.points[idx], sketch.canvas, settings)) for name, idx in moving]
        return GroupedField(sketch.points, settings.frames, parts)


def _field(points: np.ndarray, canvas: int, settings: RunSettings) -> torch.nn.Module:
    """One field on ``points`` about their mean (the direct offsets without a network)."""
    if not settings.net:
        return DirectField(points, points.mean(axis=0), canvas, settings.frames)
    return DisplacementField(
        points,
        points.mean(axis=0),
        canvas,
        settings.frames,
        local=settings.local,
        global_=settings.global_path,
        weights=settings.weights(),
        loop=settings.loop,
        uniform_scale=settings.uniform_scale,
        anchor=settings.anchor,
    )


def field_groups(field_: torch.nn.Module, lr_local: float, lr_global: float) -> dict[str, list[tuple[list, float]]]:
    """Adam groups as (parameters, base lr): ``local`` and ``global`` for the two SDS optimisers
    (empty where that path is off; the shared parameters join both) and ``joint`` for one
    optimiser over everything (fit). The "no network" offsets get ``lr_local * DIRECT_LR_SCALE``.
    """
    g = field_.parameter_groups()
    parts = field_.fields if isinstance(field_, GroupedField) else [field_]
    direct = bool(parts) and all(isinstance(f, DirectField) for f in parts)
    local_lr = lr_local * (DIRECT_LR_SCALE if direct else 1.0)
    return {
        "local": [(g["shared"] + g["local"], local_lr)] if g["local"] else [],
        "global": [(g["shared"] + g["global"], lr_global)] if g["global"] else [],
        "joint": [(ps, lr) for ps, lr in ((g["shared"] + g["local"], local_lr), (g["global"], lr_global)) if ps],
    }
