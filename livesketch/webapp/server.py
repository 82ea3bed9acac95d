"""The server: FastAPI with the share route, the Gradio page mounted at ``/``, and the job worker.

Gradio's file route serves only its own upload folder: no result folder is in allowed_paths (they
are blocked outright), downloads go through the share route. guard.Guard wraps everything.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import replace

import gradio as gr
from fastapi import FastAPI

from livesketch import animate, load_svg
from livesketch.prior.recommended import recommended
from livesketch.webapp import capacity
from livesketch.webapp.config import TOY, AppConfig
from livesketch.webapp.guard import Guard
from livesketch.webapp.jobs import JobContext
from livesketch.webapp.runs import RunRequest, render_size, settings
from livesketch.webapp.services import Services, create_services
from livesketch.webapp.share import share_router
from livesketch.webapp.tracking import resume_unfinished
from livesketch.webapp.ui import EXAMPLES, STATIC, build_page

log = logging.getLogger(__name__)


#: steps the warm-up times with the page's default settings (when none were measured before)
CALIBRATION_STEPS = 3


def _warm_up(services: Services) -> None:
    """Load the prior the page preselects in the worker before the first run (its failure feeds
    the banner; a prior unavailable on this device is not loaded, the toy prior is), and time a
    few steps of it so the page can say how long a run takes before anyone has run one."""
    config = services.config
    name = config.prior if capacity.unavailable(config, config.prior) is None else TOY

    def task(ctx: JobContext) -> None:
        for choice in dict.fromkeys((name, TOY)):  # the toy prior is what the page falls back to
            count = min(recommended(choice)["animate"].get("frames", config.frames), capacity.limits(config).frames)
            try:
                prior = services.priors.get(choice, count)
            except Exception as exc:  # remembered by the provider (PriorError) or logged; the page says so
                log.warning("prior %s not loaded: %s", choice, exc)
                continue
            if services.step_times.per_frame_step(choice, render_size(choice, config)) is None:
                _calibrate(services, choice, prior, count, ctx)
            return

    services.runner.submit(task)


def _calibrate(services: Services, name: str, prior: object, frames: int, ctx: JobContext) -> None:
    """Time ``CALIBRATION_STEPS`` steps of an example sketch into the measured step times.

    A one-step run goes first, untimed: a process's first run is several times slower per step
    (measured with the toy prior on the CPU: 6.8-10 s against 1.7-2.1 s per step for the next run).
    """
    request = RunRequest(
        sketch=load_svg(EXAMPLES / "fish.svg"), prompt="A fish moving to the left.", prior=name, frames=frames
    )
    try:
        for steps in (1, CALIBRATION_STEPS):
            config = settings(replace(request, steps=steps), services.config)
            animation = animate(request.sketch, request.prompt, prior=prior, config=config, cancel=ctx.cancel)
    except Exception as exc:  # a page without an estimate is still a working page
        log.warning("timing the prior %s failed: %s", name, exc)
        return
    services.step_times.record(name, config.size, frames, animation.info["timings_ms"]["per_step"])


def create_app(config: AppConfig) -> tuple[FastAPI, Services]:
    """Build the FastAPI app serving the page and the share links, and its services.

    Raises SetupError (one line) when the results folder cannot be used.
    """
    services = create_services(config)
    page = build_page(services)
    # Runs queue in the job layer; Gradio's own queue only bounds everything else.
    page.queue(max_size=max(4 * config.queue_size, 16), default_concurrency_limit=4)
    app = FastAPI(title="livesketch", docs_url=None, redoc_url=None, openapi_url=None)
    app.include_router(share_router(services.store))  # before the mount: "/" would catch /a/...
    gr.mount_gradio_app(
        app,
        page,
        path="/",
        blocked_paths=[str(services.store.root), str(services.store.runs), str(config.results_dir / "cache")],
        max_file_size=config.max_video_bytes,
        css_paths=[STATIC / "editor.css"],
        footer_links=[],
        run_history=False,
        mcp_server=False,
    )
    app.add_middleware(Guard, config=config)
    threading.Thread(target=services.parse_gate.workers.warm, name="livesketch-parse-warm", daemon=True).start()
    if config.ray is None:  # a Ray pool warms up its own workers
        _warm_up(services)
    resume_unfinished(services)  # runs a stopped or killed server left: continued from their checkpoints
    return app, services
