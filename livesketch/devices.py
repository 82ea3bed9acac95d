"""Device names users type (``auto``, ``cpu``, ``cuda``, ``cuda:N``) -> a usable torch device."""

from __future__ import annotations

import torch

from livesketch.checks import shown
from livesketch.errors import LiveSketchError


def resolve_device(device: str | torch.device, error: type[LiveSketchError] = LiveSketchError) -> torch.device:
    """``"auto"``: CUDA when available, else CPU; a requested CUDA device must exist.

    Raises ``error`` (one line) for an unknown name, a missing GPU or a GPU index out of range.
    """
    if not isinstance(device, (str, torch.device)):  # torch.device(0) is a GPU, torch.device(2**70) overflows
        raise error(f"device must be a name such as auto, cpu, cuda or cuda:N, not {shown(device)}")
    if str(device) == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(device)
    except (RuntimeError, ValueError):
        raise error(f"unknown device {shown(device)}; use auto, cpu, cuda or cuda:N") from None
    if device.type not in ("cpu", "cuda"):
        raise error(f"device {device} is not supported; use auto, cpu, cuda or cuda:N")
    if device.type == "cuda" and not torch.cuda.is_available():
        raise error(
            "CUDA was requested but no CUDA GPU is available; use --device cpu or install a CUDA build of torch"
        )
    if device.type == "cuda" and device.index is not None and device.index >= torch.cuda.device_count():
        raise error(
            f"there is no GPU {device}; this machine has {torch.cuda.device_count()}: "
            f"use cuda:0 .. cuda:{torch.cuda.device_count() - 1}"
        )
    return device
