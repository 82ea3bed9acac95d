"""``livesketch bench server``: the web server against one visitor's costly requests.

Two cases, each on the server's own objects (``create_app``: the page, the job layer, the parse
workers), driven through the page's handlers in-process as its events call them:

- ``parses``: one visitor sends six Run requests whose sketch is 19,900 circles far larger than the
  drawing (1.3 MB, inside every cap; cutting them at the edge takes minutes), then another visitor
  presses Run on a one-stroke sketch. Measured: seconds until that run is queued and until it is
  running. The goal: it starts within 10 s.
- ``reference``: a fit run whose reference video is a GIF of 24 frames of 4096 x 4096. Measured:
  the server process's resident memory after start-up, its peak before the run and its peak at
  the end (``ru_maxrss``; the GIF is written by a process of its own). The goal: the server stays
  under 1 GB.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

#: the sketch of the ``parses`` case: circles of radius ~9e5 in a 0 0 1 1 viewBox
HEAVY_CIRCLES = 19_900
GOAL_START_S = 10.0
GOAL_SERVER_MB = 1000


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench server``."""
    p = subparsers.add_parser("server", help="the web server against one visitor's costly requests")
    p.add_argument("case", choices=("parses", "reference"))
    p.add_argument("--steps", type=int, default=4, help="steps of the measured run (default 4)")
    p.set_defaults(func=run)


def _heavy_svg() -> str:
    body = '<circle cx="0.5" cy="0.5" r="900000" fill="#000" stroke="#000"/>' * HEAVY_CIRCLES
    return f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1 1">{body}</svg>'


def _one_stroke_svg() -> str:
    d = "M20 20 C 60 30 90 70 120 110"
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 256 256"><path d="{d}" stroke="#000" fill="none"/></svg>'
    )


def _visitor(host: str):
    from types import SimpleNamespace

    return SimpleNamespace(headers={}, client=SimpleNamespace(host=host), session_hash=host, query_params={})


def _form(svg: str, prior: str, steps: int, reference: str | None = None):
    from livesketch.webapp.forms import RunForm

    return RunForm(
        svg, "A line moving to the right.", prior, reference, 0.5, 1.0, 0.01, 0.05, 0.1, steps, 4, 8.0, 7, False
    )


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux


def _wait_running(services, run_id: str, limit_s: float) -> float | None:
    """Seconds until the run's record says running (or done), None past ``limit_s``."""
    start = time.perf_counter()
    while time.perf_counter() - start < limit_s:
        status = services.records.status(run_id)
        if status is not None and status.state in ("running", "done"):
            return time.perf_counter() - start
        time.sleep(0.05)
    return None


def _parses(services, args: argparse.Namespace) -> dict:
    from livesketch.webapp.forms import DEFAULT_CHOICE
    from livesketch.webapp.handlers import run_page

    heavy = _heavy_svg()
    answers: list[str] = []

    def attack() -> None:
        answers.append(
            str(next(run_page(services, _form(heavy, DEFAULT_CHOICE, args.steps), _visitor("198.51.100.66")))[0])
        )

    attackers = [threading.Thread(target=attack, daemon=True) for _ in range(6)]
    for thread in attackers:
        thread.start()
    time.sleep(1.0)  # the six are in: two being read, four turned away
    clicked = time.perf_counter()
    page = run_page(services, _form(_one_stroke_svg(), DEFAULT_CHOICE, args.steps), _visitor("203.0.113.5"))
    first = next(page)
    queued_s = time.perf_counter() - clicked
    run_id = first[8]
    running_s = _wait_running(services, run_id, 120) if isinstance(run_id, str) and run_id else None
    page.close()
    return {
        "heavy_requests": 6,
        "heavy_answered_before_start": len(answers),
        "queued_s": round(queued_s, 2),
        "running_s": None if running_s is None else round(queued_s + running_s, 2),
        "goal_start_s": GOAL_START_S,
    }


#: writes the reference GIF in a process of its own, so its frames never count in the server's memory
_WRITE_GIF = """
import sys
from PIL import Image, ImageDraw
frames = []
for i in range(24):
    frame = Image.new("L", (4096, 4096), 255)
    ImageDraw.Draw(frame).rectangle((400 + 100 * i, 1800, 1400 + 100 * i, 2300), fill=0)
    frames.append(frame.convert("P"))
frames[0].save(sys.argv[1], save_all=True, append_images=frames[1:], duration=80, loop=0)
"""


def _reference_gif(folder: Path) -> Path:
    """24 frames of 4096 x 4096: white, a black bar that moves (about 100 kB on disk)."""
    path = folder / "reference.gif"
    subprocess.run([sys.executable, "-c", _WRITE_GIF, str(path)], check=True, timeout=600)
    return path


def _reference(services, args: argparse.Namespace) -> dict:
    from gradio.utils import get_upload_folder

    from livesketch.bench.webapp import rss_mb
    from livesketch.webapp.handlers import reference_frames, run_page

    uploads = Path(get_upload_folder()) / "bench"
    uploads.mkdir(parents=True, exist_ok=True)
    path = _reference_gif(uploads)
    started_mb, peak_before_mb = rss_mb(), _peak_mb()
    frames, _ = reference_frames(services, str(path), _visitor("203.0.113.5"))
    updates = list(run_page(services, _form(_one_stroke_svg(), "fit", args.steps, str(path)), _visitor("203.0.113.5")))
    done = bool(updates) and str(updates[-1][4]).startswith("/a/")
    return {
        "reference": "GIF, 24 frames of 4096 x 4096",
        "reference_bytes": path.stat().st_size,
        "frames_offered": frames,
        "finished": done,
        "server_rss_after_start_mb": round(started_mb, 1),
        "server_peak_before_mb": round(peak_before_mb, 1),
        "server_peak_mb": round(_peak_mb(), 1),
        "goal_server_mb": GOAL_SERVER_MB,
    }


def _settle(services, limit_s: float = 900) -> None:
    """Wait for the start-up's own job (loading and timing the prior) to end, so the case measures
    the visitors' requests, not it."""
    start = time.perf_counter()
    while services.runner.busy() and time.perf_counter() - start < limit_s:
        time.sleep(0.2)


def run(args: argparse.Namespace) -> int:
    """Start the server's parts in a temporary results folder, run the case, print one JSON line."""
    from livesketch.errors import LiveSketchError

    if args.steps < 1:
        raise LiveSketchError("--steps must be at least 1")
    with tempfile.TemporaryDirectory(prefix="livesketch-bench-") as tmp:
        os.environ["GRADIO_TEMP_DIR"] = str(Path(tmp) / "uploads")
        from livesketch.webapp.config import TOY, AppConfig
        from livesketch.webapp.server import create_app

        config = AppConfig(prior=TOY, results_dir=Path(tmp), device="cpu")
        start = time.perf_counter()
        _, services = create_app(config)
        services.parse_gate.workers.warm()
        _settle(services)
        try:
            result = (_parses if args.case == "parses" else _reference)(services, args)
        finally:
            services.runner.stop()
            services.runner.shutdown()
            services.parse_gate.close()
    print(
        json.dumps(
            {"benchmark": "server", "case": args.case, **result, "wall_s": round(time.perf_counter() - start, 1)}
        )
    )
    return 0
