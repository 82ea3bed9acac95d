"""Runs on Hugging Face ZeroGPU: each GPU call is borrowed for a bounded time, so a long run is
split into several calls that continue from the run's checkpoint.

When the ``spaces`` package reports ZeroGPU (``spaces.config.Config.zero_gpu``), the page's run
function is wrapped in ``spaces.GPU(duration=...)``. A call may last at most ``MAX_CALL_S``
seconds; the steps one call takes are what fits in that time at the measured time per step
(capacity.StepTimes) with ``MARGIN`` to spare, and the duration asked for is those steps' expected
time plus ``LOAD_S`` for moving the prior onto the GPU. Each call resumes from the checkpoint the
previous one wrote (``animate(..., resume=True, pause_at=...)``); the checkpoint holds the field,
the optimisers and every random generator, so the split run's animation is the unsplit one's.

Progress inside a call reaches the page when the call runs in this process (a fake ``spaces`` in
the tests); on ZeroGPU the call runs in a forked process, and the page hears of each call's end.
"""

from __future__ import annotations

import math
import statistics
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

#: the longest GPU call asked for (ZeroGPU's own cap on a call's duration is in this range)
MAX_CALL_S = 120
#: share of a call's time its steps are planned to take (the rest absorbs noise)
MARGIN = 0.8
#: seconds a call spends before its first step (the prior to the GPU, the prompt's embedding)
LOAD_S = 10


def zero_gpu() -> ModuleType | None:
    """The ``spaces`` module when it is installed and reports ZeroGPU, else None."""
    try:
        import spaces
    except ImportError:
        return None
    config = getattr(getattr(spaces, "config", None), "Config", None)
    return spaces if getattr(config, "zero_gpu", False) else None


def steps_per_call(step_s: float | None) -> int | None:
    """How many steps one GPU call takes at ``step_s`` seconds per step (None: unmeasured, so
    the first call measures with a few steps)."""
    if step_s is None or step_s <= 0:
        return None
    return max(1, math.floor((MAX_CALL_S - LOAD_S) * MARGIN / step_s))


def call_duration(steps: int, step_s: float | None) -> int:
    """Seconds to ask ``spaces.GPU`` for, for ``steps`` steps at ``step_s`` seconds per step."""
    if step_s is None:
        return MAX_CALL_S
    return min(MAX_CALL_S, math.ceil(LOAD_S + steps * step_s / MARGIN))


#: steps of the first call when nothing was measured yet (it measures the rest)
FIRST_CALL_STEPS = 5


@dataclass
class Chunk:
    """What one GPU call needs, as plain data (ZeroGPU pickles a call's arguments and result):
    the run's request and settings, its work folder, and which prior provider holds its prior."""

    request: Any
    config: Any
    folder: Path
    provider: str


#: the prior providers of this process by name; a forked GPU call finds its provider here
PROVIDERS: dict[str, Any] = {}


def run_chunk(chunk: Chunk, pause_at: int | None, resume: bool, stop: bool, duration: int) -> Any:
    """One GPU call: continue the run from its checkpoint until ``pause_at`` steps (None: the
    end); with ``stop``, take no step and write the outputs of the state so far (a cancelled run).

    ``duration`` is not used here: ``spaces.GPU`` reads it (see :func:`_duration`).
    """
    from livesketch import animate, fit

    request, config = chunk.request, chunk.config
    cancel = threading.Event()
    if stop:
        cancel.set()
    common = dict(config=config, out_dir=chunk.folder, resume=resume, pause_at=pause_at, cancel=cancel)
    if request.prior == "fit":
        return fit(request.sketch, request.reference, **common)
    prior = PROVIDERS[chunk.provider].get(request.prior, config.frames)
    return animate(request.sketch, request.prompt, prior=prior, **common)


def _duration(chunk: Chunk, pause_at: int | None, resume: bool, stop: bool, duration: int) -> int:
    return duration


def run_in_calls(
    spaces: ModuleType,
    chunk: Chunk,
    step_s: float | None,
    resume: bool,
    report: Callable[[Any], None],
    cancel: threading.Event,
) -> Any:
    """Run ``chunk`` to its end in as many ``spaces.GPU`` calls as its steps need; the Animation.

    ``step_s`` is the measured time per step (None: the first call measures it); ``report``
    hears the animation after every call but the last. Cancel is seen between calls: one more
    short call then writes the outputs of the state so far (``info["cancelled"]``).
    """
    call = spaces.GPU(run_chunk, duration=_duration)
    total, done = chunk.config.steps, 0
    while True:
        per = steps_per_call(step_s) or FIRST_CALL_STEPS
        pause_at = done + per if done + per < total else None
        animation = call(chunk, pause_at, resume, False, call_duration(per, step_s))
        if not animation.info.get("paused"):
            return animation
        resume = True
        done = int(animation.info["steps_done"])
        measured = animation.info["timings_ms"]["per_step"][-per:]
        step_s = statistics.fmean(measured) / 1000.0 if measured else step_s
        report(animation)
        if cancel.is_set():
            return call(chunk, None, True, True, call_duration(0, step_s))
