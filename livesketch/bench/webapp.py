"""``livesketch bench webapp``: memory of the web app's Run handler over many runs.

Drives the page's own Run handler (``run_page``) through the job layer with the tiny prior, as
the server does but in-process, and reports the resident memory after the first and the last run.
The goal: 20 runs grow it by under 100 MB (a leak of frames or models per run would show here).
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
    p.set_defaults(func=run)


def _rss_mb() -> float:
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
                rss.append(_rss_mb())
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
