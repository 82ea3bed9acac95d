"""The server: FastAPI with the share route, the Gradio page mounted at ``/``, and the job worker.

Gradio's file route serves only its own upload folder: no result folder is in allowed_paths (they
are blocked outright), downloads go through the share route. guard.Guard wraps everything.
"""

from __future__ import annotations

import logging

import gradio as gr
from fastapi import FastAPI

from livesketch.webapp.config import AppConfig
from livesketch.webapp.guard import Guard
from livesketch.webapp.jobs import JobContext
from livesketch.webapp.services import Services, create_services
from livesketch.webapp.share import share_router
from livesketch.webapp.tracking import resume_unfinished
from livesketch.webapp.ui import STATIC, build_page

log = logging.getLogger(__name__)


def _warm_up(services: Services) -> None:
    """Load the configured prior in the worker before the first run (its failure feeds the banner)."""

    def task(ctx: JobContext) -> None:
        try:
            services.priors.get(services.config.prior, services.config.frames)
        except Exception as exc:  # remembered by the provider (PriorError) or logged; the page says so
            log.warning("prior %s not loaded: %s", services.config.prior, exc)

    services.runner.submit(task)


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
    if config.ray is None:  # a Ray pool warms up its own workers
        _warm_up(services)
    resume_unfinished(services)  # runs a stopped or killed server left: continued from their checkpoints
    return app, services
