"""Start the web app in-process on a free port (tiny settings) for the server and browser tests."""

from __future__ import annotations

import os
import socket
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import pytest
import torch

from livesketch.webapp.config import AppConfig
from livesketch.webapp.server import create_app

#: the tiny run settings every served test uses: 64 px, 4 frames, 6 steps, a preview every 2
TINY_RUNS = dict(device="cpu", steps=6, frames=4, size=64, preview_every=2)
#: the page's Run form for a small valid run (no sketch yet: each test gives its ``svg``)
RUN_FORM = dict(
    svg=None,
    prompt="waving",
    prior="default",
    reference=None,
    motion=0.5,
    translation=1.0,
    rotation=0.01,
    scale=0.05,
    shear=0.1,
    steps=2,
    frames=2,
    fps=8,
    seed=7,
    loop=False,
    video_size="sketch",
)


def one_stroke_svg() -> str:
    """A one-stroke sketch as the SVG the editor sends."""
    import numpy as np

    import livesketch

    sketch = livesketch.Sketch.from_strokes([np.array([[20, 20], [60, 30], [90, 70], [120, 110]], float)])
    return livesketch.static_animation(sketch, 1).frame_svg(0)


@pytest.fixture(scope="module", autouse=True)
def one_torch_thread():
    """Two shared cores: oversubscribed torch threads stall the tiny prior badly (autouse in the
    modules that import it)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@contextmanager
def uploads_in(results_dir: Path):
    """Gradio's uploads go to ``results_dir/uploads`` (as app.py does) while the block runs: its shared
    temp folder names files by content, so another server's clean-up there could delete this one's
    example files."""
    before = os.environ.get("GRADIO_TEMP_DIR")
    os.environ["GRADIO_TEMP_DIR"] = str(Path(results_dir) / "uploads")
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("GRADIO_TEMP_DIR", None)
        else:
            os.environ["GRADIO_TEMP_DIR"] = before


@contextmanager
def running(server, services, start_s: float):
    """Run a uvicorn ``server`` of the app in a thread until the block ends; it has ``start_s`` seconds
    to come up and for the prior's warm-up load to end."""
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + start_s
    while not server.started or services.runner.busy():  # also wait for the prior's warm-up load
        assert time.monotonic() < deadline and thread.is_alive(), "the app did not start"
        time.sleep(0.05)
    try:
        yield
    finally:
        server.should_exit = True
        thread.join(timeout=10)
        services.runner.shutdown()


@contextmanager
def serve(results_dir: Path, prior: str, start_s: float = 60, **settings):
    """Start the app on a free port (``start_s`` seconds to come up) and yield its URL and services until done."""
    import uvicorn

    with uploads_in(results_dir):
        config = AppConfig(prior=prior, results_dir=results_dir, **{**TINY_RUNS, **settings})
        app, services = create_app(config)
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        uv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", proxy_headers=False))
        with running(uv, services, start_s):
            yield f"http://127.0.0.1:{port}", services


def open_editor(page, url: str):
    """Go to the app's page; return, with the response to the page's request, once its editor shows
    and its load events have had 15 s to answer (no request open for half a second).

    On a page without ``?run=`` the load events (the banner, the time estimate, the list of runs)
    leave the editor and the prompt alone; the wait only keeps a test's first stroke from racing
    them. It is bounded, not a failure: the page sometimes does not go quiet for far longer (30 s
    in a CI run; here, once under load, Gradio's ``queue/data`` stream was still open after 90 s),
    and every test then waits for what it needs with its own expectations.
    """
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
    from playwright.sync_api import expect

    response = page.goto(url)
    expect(page.locator("#sketch-editor svg.ls-canvas")).to_be_visible(timeout=30_000)
    try:
        page.wait_for_load_state("networkidle", timeout=15_000)
    except PlaywrightTimeout:
        pass
    return response


def main() -> None:
    """``python tests/serving.py RESULTS_DIR PORT [SETTING=VALUE ...]``: the app with the tiny
    settings as a process of its own (the restart tests kill it), e.g. ``checkpoint_every=5``."""
    import sys

    import uvicorn

    results_dir, port, *pairs = sys.argv[1:]
    settings = {**TINY_RUNS, "prior": "tiny"}
    for pair in pairs:
        name, value = pair.split("=", 1)
        settings[name] = int(value) if value.isdigit() else value
    os.environ["GRADIO_TEMP_DIR"] = str(Path(results_dir) / "uploads")
    app, _ = create_app(AppConfig(results_dir=Path(results_dir), **settings))
    uvicorn.run(app, host="127.0.0.1", port=int(port), log_level="warning", proxy_headers=False)


if __name__ == "__main__":
    main()
