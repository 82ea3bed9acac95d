"""ZeroGPU: a run split into several ``spaces.GPU`` calls, each resuming from the checkpoint,
gives exactly the animation of the unsplit run (tiny random prior, CPU, a fake ``spaces``)."""

from __future__ import annotations

import pickle
import sys
import types

import numpy as np
import pytest

import livesketch
from livesketch.webapp import zerogpu
from livesketch.webapp.capacity import StepTimes
from livesketch.webapp.config import TINY, AppConfig
from livesketch.webapp.jobs import JobRunner
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.results import ResultStore
from livesketch.webapp.runs import RunRequest, make_task

STEPS, FRAMES, SIZE = 12, 2, 32
pytestmark = pytest.mark.usefixtures("one_torch_thread")  # two shared cores


class FakeSpaces(types.ModuleType):
    """``spaces`` as on a ZeroGPU Space: GPU(fn, duration=...) runs fn, pickling what crosses the call."""

    def __init__(self) -> None:
        super().__init__("spaces")
        self.config = types.SimpleNamespace(Config=types.SimpleNamespace(zero_gpu=True))
        self.calls: list[tuple[int | None, int]] = []  # (pause_at, duration asked for)

    def GPU(self, fn, duration):  # noqa: N802 (the package's name)
        def call(*args):
            args = pickle.loads(pickle.dumps(args))  # ZeroGPU ships the arguments to the GPU process
            self.calls.append((args[1], duration(*args)))
            return pickle.loads(pickle.dumps(fn(*args)))  # ... and the result back

        return call


def _run(tmp_path, name: str) -> livesketch.Animation:
    app = AppConfig(
        prior=TINY, results_dir=tmp_path / name, device="cpu", size=SIZE, preview_every=100, checkpoint_every=100
    )
    sketch = livesketch.Sketch.from_strokes([np.array([[20, 20], [60, 30], [90, 70], [120, 110]], float)])
    request = RunRequest(sketch=sketch, prompt="a line waving", prior=TINY, steps=STEPS, frames=FRAMES, seed=3)
    # a measured 22 s per step: the first call takes floor((120 - 10) * 0.8 / 22) = 4 steps
    StepTimes(app.results_dir).record(TINY, SIZE, FRAMES, [22_000.0])
    runner = JobRunner(1)
    task = make_task(request, PriorProvider(tmp_path / "cache", "cpu"), ResultStore(app.results_dir), app)
    final = list(runner.submit(task).stream())[-1]
    runner.shutdown()
    assert final.kind == "done", final.message
    return final.animation


def test_a_run_split_over_gpu_calls_equals_the_unsplit_run(tmp_path, monkeypatch):
    unsplit = _run(tmp_path, "unsplit")
    spaces = FakeSpaces()
    monkeypatch.setitem(sys.modules, "spaces", spaces)
    assert zerogpu.zero_gpu() is spaces
    split = _run(tmp_path, "split")

    assert len(spaces.calls) >= 2 and spaces.calls[0] == (
        4,
        zerogpu.call_duration(4, 22.0),
    )  # sized by the measured time
    assert spaces.calls[-1][0] is None  # the last call runs to the end
    assert all(duration <= zerogpu.MAX_CALL_S for _, duration in spaces.calls)
    assert split.info["steps_done"] == unsplit.info["steps_done"] == STEPS
    # CPU arithmetic is deterministic and the checkpoint restores the field, both optimisers and
    # every generator, so the split run is the same computation: bit for bit, not approximately.
    assert np.array_equal(split.frames, unsplit.frames)
    assert split.info["loss"] == unsplit.info["loss"]


def test_call_sizes_follow_the_measured_step_time():
    assert zerogpu.steps_per_call(None) is None  # unmeasured: the first call measures
    assert zerogpu.steps_per_call(0.5) == 176  # (120 - 10) * 0.8 / 0.5
    assert zerogpu.call_duration(176, 0.5) == 120 and zerogpu.call_duration(10, 0.5) == 17
    assert zerogpu.steps_per_call(500.0) == 1  # a step longer than a call still progresses
