"""The page's progress is honest: a bar from step 1, a time left at the run's own pace, a notice when
a run stalls, the queue position while it waits, and "Your runs" in the words of the progress line.

Runs here are tasks whose steps the test releases one at a time (and a fake clock), so nothing
depends on how fast this machine is: the follower thread writes each event into the record and
the test waits for that write, then reads the page's view of the record.
"""

from __future__ import annotations

import json
import re
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import livesketch
from livesketch.optim.loop import Progress
from livesketch.webapp import tracking
from livesketch.webapp.capacity import OWN_STEPS, remaining_s
from livesketch.webapp.config import TINY, AppConfig
from livesketch.webapp.handlers import my_runs, watch_run
from livesketch.webapp.jobs import JobRunner
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.results import ResultStore
from livesketch.webapp.runs import RunRequest, make_task, render_size
from livesketch.webapp.services import Services

FRAMES = 2


class Clock:
    """A clock the test sets."""

    def __init__(self, now: float = 1000.0) -> None:
        self.now = now

    def __call__(self) -> float:
        return self.now


class Steps:
    """A run whose steps the test releases: a status line, then one progress event per release,
    each step timed at ``step_s`` seconds by its own clock."""

    def __init__(self, total: int, step_s: float) -> None:
        self.total, self.step_s = total, step_s
        self.go = threading.Semaphore(0)
        self.animation = livesketch.static_animation(_sketch(), FRAMES)

    def release(self, count: int = 1) -> None:
        for _ in range(count):
            self.go.release()

    def __call__(self, ctx) -> object:
        ctx.status("Optimising.")
        for step in range(1, self.total + 1):
            while not self.go.acquire(timeout=0.05):
                if ctx.cancel.is_set():
                    return self.animation
            ctx.progress(
                Progress(step, self.total, 0.0, 0.0, lambda: self.animation, step_s=self.step_s, measured=step)
            )
        return self.animation


def _sketch() -> livesketch.Sketch:
    return livesketch.Sketch.from_strokes([np.array([[20, 20], [60, 30], [90, 70], [120, 110]], float)])


@pytest.fixture
def services(tmp_path):
    config = AppConfig(prior=TINY, results_dir=tmp_path, size=32, frames=FRAMES, preview_every=5, device="cpu")
    made = Services(
        config, JobRunner(config.queue_size), PriorProvider(tmp_path / "cache", "cpu"), ResultStore(tmp_path)
    )
    made.clock = Clock()
    yield made
    made.runner.shutdown(timeout_s=5)


def _start(services: Services, monkeypatch, task: Steps, steps: int) -> str:
    """Start a run of ``steps`` steps through tracking.start whose work is ``task``."""
    monkeypatch.setattr(tracking, "make_task", lambda *args, **kwargs: task)
    request = RunRequest(sketch=_sketch(), prompt="a line waving", prior=TINY, steps=steps, frames=FRAMES)
    return tracking.start(services, request, "<svg/>", visitor=None)


def _until(check, what: str) -> None:
    """Wait for the follower thread to have written what ``check`` looks for."""
    deadline = time.monotonic() + 20
    while not check():
        assert time.monotonic() < deadline, f"the record never showed {what}"
        time.sleep(0.01)


def _look(services: Services, run_id: str) -> tuple[str, str]:
    """(the progress line, the run's row in "Your runs") as a page opened now shows them; both
    must be in the same phase, with the same words."""
    updates = next(watch_run(services, run_id, poll_s=0))
    line, mark = str(updates[0]), str(updates[-1])
    row = my_runs(services, json.dumps([run_id]))
    state = re.search(r'data-state="([a-z]+)"', line).group(1)
    assert f'data-state="{state}"' in row and mark.startswith(f"{state}: ")
    words = re.search(r'class="ls-run-state">([^<]*)<', row).group(1)
    assert mark == f"{state}: {words}"
    return line, row


def _store_pace(services: Services, step_s: float) -> None:
    """What earlier runs measured here: ``step_s`` seconds per step of FRAMES frames (30 steps)."""
    size = render_size(TINY, services.config)
    services.step_times.record(TINY, size, FRAMES, [step_s * 1000.0] * 31)


def test_the_bar_shows_from_the_start_and_the_time_left_follows_the_runs_own_steps(services, monkeypatch):
    _store_pace(services, 1.0)  # stored: 1 s a step; this run takes 0.2 s a step
    task = Steps(20, 0.2)
    run_id = _start(services, monkeypatch, task, 20)
    status = services.records.status(run_id)
    assert (status.total, status.eta_s) == (20, pytest.approx(20.0))  # before step 1: the stored pace
    _until(lambda: services.records.status(run_id).message == "Optimising.", "the run starting")
    line, _ = _look(services, run_id)
    assert '<progress max="20" value="0">' in line and 'data-state="starting"' in line and "ETA 20 s" in line

    task.release()
    _until(lambda: services.records.status(run_id).step == 1, "step 1")
    line, _ = _look(services, run_id)
    assert '<progress max="20" value="1">' in line and 'data-state="running"' in line  # a bar at step 1
    w = 1 / OWN_STEPS
    assert services.records.status(run_id).eta_s == pytest.approx((w * 0.2 + (1 - w) * 1.0) * 19)
    assert services.records.preview(run_id) is None  # previews come every preview_every steps only

    task.release(9)
    _until(lambda: services.records.status(run_id).step == 10, "step 10")
    assert services.records.status(run_id).eta_s == pytest.approx(0.2 * 10)  # its own pace alone
    assert services.records.status(run_id).preview == 10
    task.release(10)
    _until(lambda: services.records.status(run_id).final, "the end")


def test_remaining_time_blends_the_stored_pace_only_over_the_first_steps():
    assert remaining_s(0, 10, None, 0, None) is None  # nothing measured anywhere: no figure
    assert remaining_s(0, 10, None, 0, 2.0) == pytest.approx(20.0)
    assert remaining_s(4, 10, 0.5, 4, None) == pytest.approx(3.0)  # no stored pace: the run's own
    assert remaining_s(2, 10, 0.5, 2, 2.0) == pytest.approx((0.4 * 0.5 + 0.6 * 2.0) * 8)
    assert remaining_s(OWN_STEPS, 10, 0.5, OWN_STEPS, 2.0) == pytest.approx(0.5 * (10 - OWN_STEPS))


def test_a_run_without_steps_for_the_stall_time_says_so_and_the_notice_goes_with_the_next_step(services, monkeypatch):
    clock = services.clock
    task = Steps(3, 0.2)
    run_id = _start(services, monkeypatch, task, 3)
    task.release()
    _until(lambda: services.records.status(run_id).step == 1, "step 1")
    clock.now += services.config.stall_s - 1
    line, row = _look(services, run_id)
    assert 'data-state="running"' in line and "No step" not in line
    clock.now += 1
    line, row = _look(services, run_id)
    assert 'data-state="stalled"' in line and '<progress max="3" value="1">' in line  # the bar stays
    assert "No step for 40 s: the server is busy; the run goes on." in line
    assert "stalled: the server is busy" in row
    task.release()
    _until(lambda: services.records.status(run_id).step == 2, "step 2")
    line, row = _look(services, run_id)
    assert 'data-state="running"' in line and "No step" not in line and "stalled" not in row
    task.release()
    _until(lambda: services.records.status(run_id).final, "the end")


def test_waiting_runs_show_how_many_runs_are_ahead_in_the_line_and_the_list(services, monkeypatch):
    first, second, third = Steps(2, 0.1), Steps(2, 0.1), Steps(2, 0.1)
    ids = [_start(services, monkeypatch, task, 2) for task in (first, second, third)]
    _until(lambda: services.records.status(ids[0]).message == "Optimising.", "the first run starting")
    _until(lambda: services.records.status(ids[2]).position == 2, "the third run's place")
    line, row = _look(services, ids[1])
    assert "Waiting: 1 run ahead." in line and "waiting, 1 run ahead" in row
    line, row = _look(services, ids[2])
    assert "Waiting: 2 runs ahead." in line and "waiting, 2 runs ahead" in row
    first.release(2)
    _until(lambda: services.records.status(ids[2]).position == 1, "the third run moving up")
    line, row = _look(services, ids[2])
    assert "Waiting: 1 run ahead." in line and "waiting, 1 run ahead" in row
    line, row = _look(services, ids[1])
    assert 'data-state="starting"' in line or 'data-state="running"' in line
    second.release(2)
    third.release(2)
    _until(lambda: services.records.status(ids[2]).final, "the end")


def test_the_web_app_run_reports_every_step_and_builds_an_animation_only_for_previews(tmp_path):
    config = AppConfig(prior=TINY, results_dir=tmp_path, steps=4, frames=2, size=32, preview_every=3, device="cpu")
    store = ResultStore(tmp_path)
    request = RunRequest(sketch=_sketch(), prompt="a line waving", prior=TINY, steps=4, frames=2)
    got: list[Progress] = []
    ctx = SimpleNamespace(
        status=lambda message: None, progress=got.append, cancel=threading.Event(), stopping=False, result=None
    )
    make_task(request, PriorProvider(tmp_path / "cache", "cpu"), store, config)(ctx)
    assert [p.step for p in got] == [1, 2, 3, 4]
    assert [p.animation is not None for p in got] == [False, False, True, True]
    assert all(p.measured == p.step and p.step_s > 0 for p in got)


def test_the_expected_time_before_run_says_when_it_is_a_guess(services):
    from livesketch.webapp.forms import DEFAULT_CHOICE
    from livesketch.webapp.handlers import expected_time

    size = render_size(TINY, services.config)
    assert "not measured on this server yet" in expected_time(services, DEFAULT_CHOICE, 100, FRAMES)
    services.step_times.record(TINY, size, FRAMES, [900.0, 300.0, 300.0])  # a warm-up's few steps
    shown = expected_time(services, DEFAULT_CHOICE, 100, FRAMES)
    assert "about 30 s" in shown and "a guess" in shown and "measured here" not in shown
    _store_pace(services, 0.3)
    shown = expected_time(services, DEFAULT_CHOICE, 100, FRAMES)
    assert "about 30 s (100 steps at 0.30 s per step, measured here)" in shown
    other = expected_time(services, DEFAULT_CHOICE, 100, 2 * FRAMES)  # scaled to another frame count
    assert "about 1 min 00 s" in other and "a guess" in other
    assert Path(services.step_times.path).is_file()
