"""What this server can do: whether it has a GPU, its limits per device, and how long a run takes.

Limits. A GPU server takes AppConfig's ``max_steps`` / ``max_frames`` / ``size``; a server without
one takes the smaller ``cpu_limits`` (a CPU step is tens of times slower). The page's controls
show these ranges and the Run form refuses anything outside them, so what a box shows is what runs.

Time. Every finished run leaves its measured time per step, per frame, in
``<results_dir>/step_times.json`` (keyed by prior and render size; the warm-up measures the page's
default settings once at start-up, so the first visitor already sees a figure). The figure is the
average of the measurements weighted by their steps, over the last ``MEMORY_STEPS`` steps: a
finished run of 100 steps outweighs the warm-up's 3. A step renders
and scores every frame, so its time grows with the frame count; the expected time of a run is
``steps x frames x seconds per step and frame``. The page shows it before Run and warns above
``WARN_S``. The same figure is also kept per frame count (``prior@size/frames``): an estimate for a
frame count measured over at least ``MEASURED_STEPS`` steps is "measured here"; one scaled from
other frame counts, or from the warm-up's few steps only, is said to be a guess.

During a run the time left is :func:`remaining_s`: the run's own pace (the median of its recent
steps) blended with the stored one, ``s = w x own + (1 - w) x stored`` seconds per step with
``w = min(n / OWN_STEPS, 1)`` after ``n`` timed steps, times the steps left. The stored figure sets
the estimate before the first step and fades out over the first ``OWN_STEPS``: a stored figure can
be several times off (the warm-up's few steps on a busy machine), a run's own median is not.
"""

from __future__ import annotations

import json
import logging
import math
import os
import statistics
import threading
from pathlib import Path

from livesketch.files import UnreadableFile, read_capped
from livesketch.webapp.config import TINY, TOY, AppConfig, DeviceLimits

log = logging.getLogger(__name__)

#: an expected time above this gets a warning before Run
WARN_S = 600
#: steps of measurements the running average remembers (older ones fade as new runs finish)
MEMORY_STEPS = 300
#: the step times file holds a few entries per prior and size; anything larger is not one
MAX_TABLE_BYTES = 1_000_000
#: steps an estimate must be measured over (at this frame count) not to be called a guess
MEASURED_STEPS = 20
#: timed steps after which a run's time left is reckoned from its own pace alone
OWN_STEPS = 5


def has_gpu(config: AppConfig) -> bool:
    """Whether runs get a CUDA GPU here (``spaces`` reporting ZeroGPU counts: each run borrows one)."""
    from livesketch.webapp.zerogpu import zero_gpu

    if config.device == "cpu":
        return False
    if config.device.startswith("cuda") or zero_gpu() is not None:
        return True
    import torch

    return torch.cuda.is_available()


def limits(config: AppConfig) -> DeviceLimits:
    """The limits of this server's device."""
    if has_gpu(config):
        return DeviceLimits(config.max_steps, config.max_frames, config.size)
    return config.cpu_limits


def needs_gpu(prior: str) -> bool:
    """A prior from the Hugging Face hub (ModelScope, zeroscope) is far too slow without a GPU;
    the toy and tiny priors and local folders are tried anywhere."""
    return prior not in (TOY, TINY) and not Path(prior).expanduser().is_dir() and not os.path.isabs(prior)


def unavailable(config: AppConfig, prior: str) -> str | None:
    """Why ``prior`` cannot be chosen on this server (one line, no server path), or None."""
    if needs_gpu(prior) and not has_gpu(config):
        return "this server has no GPU, and the model needs one (a run would take hours)"
    return None


def _entry(value: object) -> list[float] | None:
    """One stored measurement, [seconds per step and frame > 0, steps >= 0], or None when it is not one."""
    if not isinstance(value, list) or len(value) != 2:
        return None
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value):
        return None
    return [float(value[0]), float(value[1])] if value[0] > 0 and value[1] >= 0 else None


def read_table(path: Path) -> dict[str, list[float]]:
    """The measurements stored in ``path``: none when there is no file; a file that is not such a
    table (damaged, hand-edited, another program's) keeps only its good entries, with one log line,
    and the next measurement writes the file anew."""
    try:
        data = json.loads(read_capped(path, MAX_TABLE_BYTES))
    except UnreadableFile as exc:
        if path.exists() or path.is_symlink():
            log.warning("the measured step times in %s were ignored: the file %s", path, exc)
        return {}
    except (ValueError, RecursionError):
        data = None
    entries = data.items() if isinstance(data, dict) else ()
    table = {k: e for k, v in entries if isinstance(k, str) and (e := _entry(v)) is not None}
    if not isinstance(data, dict) or len(table) != len(data):
        log.warning("the measured step times in %s are damaged: %d good entries kept", path, len(table))
    return table


class StepTimes:
    """Measured seconds per step and frame, per (prior, render size), kept across restarts."""

    def __init__(self, results_dir: Path) -> None:
        self.path = Path(results_dir) / "step_times.json"
        self._lock = threading.Lock()
        #: key -> [seconds per step and frame, steps it was measured over]
        self._table: dict[str, list[float]] = read_table(self.path)

    @staticmethod
    def key(prior: str, size: int, frames: int | None = None) -> str:
        return f"{prior}@{int(size)}" + (f"/{int(frames)}" if frames is not None else "")

    def per_frame_step(self, prior: str, size: int) -> float | None:
        """Seconds per step and frame measured for ``prior`` at ``size`` px, or None."""
        entry = self._table.get(self.key(prior, size))
        return float(entry[0]) if entry else None

    def record(self, prior: str, size: int, frames: int, step_ms: list[float]) -> None:
        """Add a run's per-step times (ms): their mean, stalls included (a busy server's runs take
        that long), the first step left out when there are more (it carries one-off set-up)."""
        steps = step_ms[1:] if len(step_ms) > 1 else step_ms
        if not steps or frames < 1:
            return
        value, weight = statistics.fmean(steps) / 1000.0 / frames, len(steps)
        with self._lock:
            for key in (self.key(prior, size), self.key(prior, size, frames)):
                old, old_weight = self._table.get(key, (0.0, 0))
                old_weight = min(old_weight, max(MEMORY_STEPS - weight, 0))
                self._table[key] = [(old * old_weight + value * weight) / (old_weight + weight), old_weight + weight]
            tmp = self.path.with_name(self.path.name + ".tmp")
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                tmp.write_text(json.dumps(self._table, indent=1), encoding="utf-8")
                os.replace(tmp, self.path)
            except OSError:
                log.warning("could not store the measured step times in %s", self.path)

    def expected_s(self, prior: str, size: int, steps: int, frames: int) -> float | None:
        """Expected seconds of a run of ``steps`` steps of ``frames`` frames, or None when unmeasured."""
        per = self.step_s(prior, size, frames)
        return None if per is None else per * steps

    def step_s(self, prior: str, size: int, frames: int) -> float | None:
        """Expected seconds per step of ``frames`` frames: that frame count's own figure, else the
        per-frame figure scaled to it; None when unmeasured."""
        entry = self._table.get(self.key(prior, size, frames)) or self._table.get(self.key(prior, size))
        return float(entry[0]) * frames if entry else None

    def measured(self, prior: str, size: int, frames: int) -> bool:
        """Whether the estimate for ``frames`` frames was measured at that frame count over at
        least MEASURED_STEPS steps (else it is a guess)."""
        entry = self._table.get(self.key(prior, size, frames))
        return entry is not None and entry[1] >= MEASURED_STEPS


def remaining_s(step: int, total: int, own_s: float | None, measured: int, stored_s: float | None) -> float | None:
    """Seconds left after ``step`` of ``total`` steps: the run's own median step time ``own_s``
    (over ``measured`` steps) blended with the stored ``stored_s`` (module docstring); None with neither."""
    left = max(int(total) - int(step), 0)
    w = min(int(measured) / OWN_STEPS, 1.0) if own_s is not None else 0.0
    if stored_s is None:
        return None if w == 0 else own_s * left
    return (w * own_s + (1 - w) * stored_s if w else stored_s) * left
