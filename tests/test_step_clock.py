"""The step clock: parts nest and report their own time; a prior times its own parts through it."""

from __future__ import annotations

import contextlib

import torch

from livesketch.optim import timing
from livesketch.optim.timing import StepClock, clocked


def test_a_part_reports_its_own_time_and_a_nested_part_its_own(monkeypatch):
    now = iter([0.0, 1.0, 3.0, 10.0])  # prior opens at 0, encode runs 1..3, prior closes at 10 (seconds)
    monkeypatch.setattr(timing.time, "perf_counter", lambda: next(now))
    clock = StepClock(torch.device("cpu"), enabled=True)
    with clock.part("prior"):
        with clock.part("encode"):
            pass
    assert clock.take() == {"prior": 8000.0, "encode": 2000.0}
    assert clock.take() == {}  # taken: the next step starts empty


def test_a_disabled_clock_times_nothing(monkeypatch):
    monkeypatch.setattr(timing.time, "perf_counter", lambda: (_ for _ in ()).throw(AssertionError("timed")))
    clock = StepClock(torch.device("cpu"), enabled=False)
    with clock.part("render"):
        pass
    assert clock.take() == {}


def test_a_prior_accepts_the_clock_for_the_run_only_when_it_offers_to():
    class Timed:
        clock = None

        @contextlib.contextmanager
        def clocked(self, clock):
            self.clock = clock
            yield
            self.clock = None

    clock, prior = StepClock(torch.device("cpu"), enabled=True), Timed()
    with clocked(prior, clock):
        assert prior.clock is clock
    assert prior.clock is None
    with clocked(object(), clock):  # a prior that does not time its parts is left alone
        pass
