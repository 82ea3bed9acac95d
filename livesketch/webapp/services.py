"""The server's long-lived parts, made once per app and shared by every page handler."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from livesketch.webapp.capacity import StepTimes
from livesketch.webapp.config import AppConfig
from livesketch.webapp.jobs import JobRunner
from livesketch.webapp.parsing import ParseGate
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.records import RunRecords
from livesketch.webapp.results import ResultStore


@dataclass
class Services:
    """Settings, the job worker, the prior cache, the result store, the run records, the measured
    step times and the SVG parse gate.

    ``parse_gate`` bounds how many SVG parses (pure-Python work holding a core) run at once, in
    worker processes of its own, so a burst of large uploads queues instead of starving the page's
    other handlers, and gives each visitor one of them at a time (parsing.ParseGate).

    ``clock`` (seconds) times a run's signs of life in its record and how long it has been silent
    (phases.py); tests drive a fake one.
    """

    config: AppConfig
    runner: JobRunner
    priors: PriorProvider
    store: ResultStore
    clock: Callable[[], float] = time.time
    records: RunRecords = field(init=False)
    step_times: StepTimes = field(init=False)
    parse_gate: ParseGate = field(init=False)

    def __post_init__(self) -> None:
        self.records = RunRecords(self.config.results_dir)
        self.step_times = StepTimes(self.config.results_dir)
        self.parse_gate = ParseGate(self.config.parse_concurrency, wait_s=self.config.parse_budget_s)


def create_services(config: AppConfig) -> Services:
    """Make the results folder (SetupError when it cannot be used) and the parts that live as long as the server."""
    store = ResultStore(config.results_dir)
    priors = PriorProvider(config.results_dir / "cache", device=config.device)
    if config.ray is not None:
        from livesketch.webapp.ray_runner import RayJobRunner

        runner = RayJobRunner(config, priors)
    else:
        runner = JobRunner(config.queue_size, per_visitor=config.runs_per_visitor)
    return Services(config=config, runner=runner, priors=priors, store=store)
