"""Provenance: what run.json says about a run, and what a checkpoint must match to be resumed.

``base_info`` starts run.json (kind, seed, device, the full settings, the sketch's size and digest,
the field's type and size, the versions of everything that shapes the result). ``fingerprint`` is
everything that changes the optimisation; a checkpoint made under another one is not resumed
(``steps`` may grow on resume: the schedule follows the new total).
"""

from __future__ import annotations

import hashlib
import platform
from dataclasses import asdict
from typing import TYPE_CHECKING

import numpy as np
import torch

from livesketch.field import count_parameters
from livesketch.optim.config import RunSettings

if TYPE_CHECKING:
    from livesketch.sketch import Sketch


def package_versions() -> dict[str, str]:
    """Versions of what shapes a run's result, for run.json."""
    import importlib.metadata as md

    versions = {"python": platform.python_version(), "platform": platform.platform()}
    for name in ("livesketch", "torch", "numpy", "diffusers", "transformers"):
        try:
            versions[name] = md.version(name)
        except md.PackageNotFoundError:
            versions[name] = "not installed"
    versions["cuda"] = torch.version.cuda or "none"
    return versions


def sketch_digest(sketch: Sketch) -> str:
    """A short hash of the sketch's geometry and structure (checkpoints must match it)."""
    h = hashlib.sha256()
    for arr in (sketch.points, sketch.offsets, sketch.closed, sketch.widths):
        h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()[:16]


def base_info(kind: str, sketch: Sketch, settings: RunSettings, field_: torch.nn.Module) -> dict:
    """The run description common to animate and fit (the start of run.json)."""
    device = settings.resolved_device()
    return {
        "kind": kind,
        "seed": settings.seed,
        "device": str(device),
        "config": asdict(settings),
        "sketch": {"strokes": sketch.num_strokes, "points": sketch.num_points, "digest": sketch_digest(sketch)},
        "field": {"type": type(field_).__name__, "parameters": count_parameters(field_)},
        "versions": package_versions(),
    }


def fingerprint(kind: str, sketch: Sketch, settings: RunSettings, extra: dict) -> dict:
    # Everything that changes the optimisation; steps may grow on resume (the schedule follows).
    cfg = asdict(settings)
    for key in ("steps", "preview_every", "checkpoint_every"):
        cfg.pop(key)
    cfg["device"] = str(settings.resolved_device())
    cfg["betas"] = list(cfg["betas"])
    return {"kind": kind, "sketch": sketch_digest(sketch), **{f"config.{k}": v for k, v in cfg.items()}, **extra}
