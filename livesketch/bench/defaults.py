"""``livesketch bench defaults``: one run of the web app with the settings it preselects on this machine.

The app is built as ``python app.py`` builds it (its warm-up included), with ModelScope configured
and, without a GPU, the page's own choice: the toy prior and its recommended settings. The run goes
through the page's Run handler with the fish example; the JSON line has the expected time the page
showed before Run and the run's wall time (the goal on a CPU server: under 2 minutes).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

#: the CPU server's goal for a run with the page's defaults
GOAL_S = 120


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench defaults``."""
    p = subparsers.add_parser(
        "defaults", help="wall time of one web-app run with the settings the page preselects here"
    )
    p.add_argument("--device", default="auto", help="auto, cpu or cuda (default auto)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build the app, take the page's preselected prior and settings, run once; print one JSON line."""
    import re

    from livesketch.webapp.config import AppConfig
    from livesketch.webapp.forms import RunForm, choice_prior
    from livesketch.webapp.handlers import expected_time, page_state, prior_settings, run_page
    from livesketch.webapp.runs import render_size
    from livesketch.webapp.server import create_app
    from livesketch.webapp.ui import EXAMPLES

    with tempfile.TemporaryDirectory(prefix="livesketch-bench-") as tmp:
        t0 = time.perf_counter()
        _, services = create_app(
            AppConfig(prior="ali-vilab/text-to-video-ms-1.7b", results_dir=Path(tmp), device=args.device)
        )
        while services.runner.busy():  # the warm-up: the preselected prior loaded and timed
            time.sleep(0.1)
        start_s = time.perf_counter() - t0
        choice = page_state(services)[1]
        choice = choice if isinstance(choice, str) else "default"
        _, steps, frames, motion = prior_settings(services, choice)
        shown = expected_time(services, choice, steps, frames)
        name = choice_prior(services.config, choice)
        expected_s = services.step_times.expected_s(name, render_size(name, services.config), steps, frames)
        warm_up_step_s = expected_s / steps if expected_s is not None else None
        svg = (EXAMPLES / "fish.svg").read_text(encoding="utf-8")
        form = RunForm(
            svg,
            "A fish moving to the left.",
            choice,
            None,
            motion,
            1.0,
            0.01,
            0.05,
            0.1,
            steps,
            frames,
            8.0,
            1000,
            False,
        )
        size = render_size(name, services.config)
        t1 = time.perf_counter()
        try:
            last = list(run_page(services, form))[-1]
        finally:
            services.runner.shutdown()
        wall = time.perf_counter() - t1
        after = services.step_times.expected_s(name, size, steps, frames)  # the warm-up's and the run's
    expected = re.search(r"about ([^(]+) \(", shown)
    print(
        json.dumps(
            {
                "benchmark": "defaults",
                "choice": choice,
                "steps": steps,
                "frames": frames,
                "start_s": round(start_s, 1),
                "expected_shown": expected.group(1).strip() if expected else None,
                "expected_s": round(expected_s, 1) if expected_s is not None else None,
                "warm_up_step_s": round(warm_up_step_s, 3) if warm_up_step_s is not None else None,
                "expected_after_run_s": round(after, 1) if after is not None else None,
                "wall_s": round(wall, 1),
                "finished": str(last[4]).startswith("/a/"),
                "goal_s": GOAL_S,
            }
        )
    )
    return 0
