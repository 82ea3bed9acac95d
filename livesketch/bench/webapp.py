"""``livesketch bench webapp``: memory of the web app's Run handler over many runs, or (``--eta``)
how true its time left is.

Drives the page's own Run handler (``run_page``) through the job layer with the tiny prior, as
the server does but in-process, and reports the resident memory after the first and the last run.
The goal: 20 runs grow it by under 100 MB (a leak of frames or models per run would show here).

``--eta``: the app as ``app.py`` builds it (its warm-up timing included) with the toy prior and
the page's defaults for it, one run of the fish example through ``run_page``. At steps 10, 25, 50
and 75 % of the run it compares the time left the page showed with the time the remaining steps
then took, ``error = shown / actual - 1`` (goal: within 25 %), beside the session-average rate
the page used before (elapsed / steps done x steps left, from the same run's step times). It also
gives the estimate shown before Run against the steps' actual time, and the time from the last
step to the result (packing the downloads), which the time left does not count.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench webapp``."""
    p = subparsers.add_parser("webapp", help="memory growth over repeated runs of the web app's Run handler")
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--steps", type=int, default=2, help="steps per run (default 2)")
    p.add_argument(
        "--eta",
        action="store_true",
        help="instead: one toy-prior run at the page's defaults, the time left vs the truth",
    )
    p.set_defaults(func=run)


#: where in a run (per cent of its steps) --eta compares the time left with the truth
ETA_AT = (10, 25, 50, 75)
#: the goal: the time left within this fraction of the truth from step 10 on
ETA_GOAL = 0.25


def rss_mb() -> float:
    """This process's resident memory now, MB."""
    import os

    return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def run(args: argparse.Namespace) -> int:
    """Run the handler ``--runs`` times; print one JSON line with the RSS after the first and last."""
    import numpy as np

    import livesketch
    from livesketch.errors import LiveSketchError
    from livesketch.webapp.config import TINY, AppConfig
    from livesketch.webapp.forms import DEFAULT_CHOICE
    from livesketch.webapp.handlers import RunForm, run_page
    from livesketch.webapp.services import create_services

    if args.eta:
        return _eta()
    if args.runs < 2 or args.steps < 1:
        raise LiveSketchError("--runs must be at least 2 and --steps at least 1")
    sketch = livesketch.Sketch.from_strokes([np.array([[20, 20], [60, 30], [90, 70], [120, 110]], float)])
    svg = livesketch.static_animation(sketch, 1).frame_svg(0)
    with tempfile.TemporaryDirectory(prefix="livesketch-bench-") as tmp:
        config = AppConfig(prior=TINY, results_dir=Path(tmp), steps=args.steps, frames=2, size=32, device="cpu")
        services = create_services(config)
        form = RunForm(
            svg, "a line waving", DEFAULT_CHOICE, None, 0.5, 1.0, 0.01, 0.05, 0.1, args.steps, 2, 8.0, 7, False
        )
        rss, start = [], time.perf_counter()
        try:
            for _ in range(args.runs):
                last = list(run_page(services, form))[-1]
                if not str(last[4]).startswith("/a/"):
                    raise LiveSketchError("a run through the page handler did not finish; check the tiny prior")
                rss.append(rss_mb())
        finally:
            services.runner.shutdown()
    print(
        json.dumps(
            {
                "benchmark": "webapp",
                "runs": args.runs,
                "steps": args.steps,
                "rss_first_mb": round(rss[0], 1),
                "rss_last_mb": round(rss[-1], 1),
                "growth_mb": round(rss[-1] - rss[0], 1),
                "goal_growth_mb": 100,
                "wall_s": round(time.perf_counter() - start, 1),
            }
        )
    )
    return 0


def _eta() -> int:
    """One run at the toy prior's page defaults; print the ETA errors as one JSON line."""
    import re

    from livesketch.errors import LiveSketchError
    from livesketch.webapp.config import TOY, AppConfig
    from livesketch.webapp.forms import DEFAULT_CHOICE, RunForm
    from livesketch.webapp.handlers import expected_time, prior_settings, run_page
    from livesketch.webapp.server import create_app
    from livesketch.webapp.ui import EXAMPLES

    with tempfile.TemporaryDirectory(prefix="livesketch-bench-") as tmp:
        _, services = create_app(AppConfig(prior=TOY, results_dir=Path(tmp), device="cpu"))
        while services.runner.busy():  # the warm-up: the prior loaded and timed
            time.sleep(0.1)
        _, steps, frames, motion, *weights = prior_settings(services, DEFAULT_CHOICE)
        shown = expected_time(services, DEFAULT_CHOICE, steps, frames)
        svg = (EXAMPLES / "fish.svg").read_text(encoding="utf-8")
        form = RunForm(
            svg, "A fish moving to the left.", DEFAULT_CHOICE, None, motion, *weights, steps, frames, 8.0, 1000, False
        )
        seen: dict[int, tuple[float, float | None]] = {}  # step -> (when first shown, the time left shown)
        started = None
        try:
            for update in run_page(services, form):
                status = services.records.status(update[8]) if update[8] else None
                now = time.perf_counter()
                if status is None or status.state != "running":
                    continue
                started = started or (now if status.message == "Optimising." else None)
                seen.setdefault(status.step, (now, status.eta_s))
            done = time.perf_counter()
        finally:
            services.runner.shutdown()
    first_step = min((t for s, (t, _) in seen.items() if s >= 1), default=None)
    if steps not in seen or first_step is None:
        raise LiveSketchError("the run did not finish; check the toy prior")
    last = seen[steps][0]
    errors, before = {}, {}
    for percent in ETA_AT:
        step = min(s for s in seen if s >= steps * percent // 100)
        when, eta = seen[step]
        actual = last - when
        errors[str(step)] = round(eta / actual - 1, 3) if eta is not None and actual > 0 else None
        rate = (when - (started or first_step)) / step  # the old estimate: the session's average step
        before[str(step)] = round(rate * (steps - step) / actual - 1, 3) if actual > 0 else None
    expected = re.search(r"about ([^(]+) \(", shown)
    print(
        json.dumps(
            {
                "benchmark": "webapp-eta",
                "steps": steps,
                "frames": frames,
                "expected_shown": expected.group(1).strip() if expected else None,
                "expected_is_guess": "a guess" in shown,
                "steps_s": round(last - (started or first_step), 1),
                "eta_error": errors,
                "eta_error_session_average": before,
                "goal_abs_error": ETA_GOAL,
                "met": all(e is not None and abs(e) <= ETA_GOAL for e in errors.values()),
                "finish_s": round(done - last, 1),
            }
        )
    )
    return 0
