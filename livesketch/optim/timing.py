"""Step timings: how long each part of an optimisation step takes.

Without ``profile`` a run times whole steps only and the GPU runs ahead freely. With it, each part
of a step (field, render, augment, prior, backward, optimiser) is a :meth:`StepClock.part`, timed
between two device synchronisations so that its time is its own and not the queue's.

Parts nest, and a part's time is its *own*: the time of the parts inside it is reported under their
names and taken out of it. That is how a prior splits its score into pieces without the loop knowing
them: a prior that accepts a clock (``prior.clocked(clock)``, a context manager for the run) wraps
its pieces in ``clock.part(name)``. The diffusers prior times its VAE encode as ``encode``, so
run.json tells the encoder from the UNet inside ``prior``.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from typing import Any

import torch


def synchronize(device: torch.device) -> None:
    """Wait until the device has finished its queued work (a no-op off CUDA)."""
    if device.type == "cuda":
        torch.cuda.synchronize(device)


class StepClock:
    """Milliseconds per named part of the current step (only when ``enabled``)."""

    def __init__(self, device: torch.device, enabled: bool) -> None:
        self.device = device
        self.enabled = enabled
        self._parts: dict[str, float] = {}
        self._inner: list[float] = []  # per open part: milliseconds of the parts nested in it

    @contextlib.contextmanager
    def part(self, label: str) -> Iterator[None]:
        """Time the block as ``label`` (its own time: nested parts are reported on their own)."""
        if not self.enabled:
            yield
            return
        synchronize(self.device)
        t0 = time.perf_counter()
        self._inner.append(0.0)
        try:
            yield
        finally:
            synchronize(self.device)
            total = (time.perf_counter() - t0) * 1000.0
            inner = self._inner.pop()
            self._parts[label] = self._parts.get(label, 0.0) + total - inner
            if self._inner:
                self._inner[-1] += total

    def take(self) -> dict[str, float]:
        """The parts timed since the last call (and reset)."""
        parts, self._parts = self._parts, {}
        return parts


def clocked(prior: Any, clock: StepClock) -> contextlib.AbstractContextManager:
    """``prior.clocked(clock)`` when the prior times its own parts, else nothing."""
    accept = getattr(prior, "clocked", None)
    return accept(clock) if callable(accept) else contextlib.nullcontext()
