"""Run the web app with uvicorn: the flags of ``python -m livesketch.webapp`` and of ``app.py``.

``python -m livesketch.webapp [--prior ID|PATH|toy] [--host H] [--port P] [--results-dir DIR]
[--ray auto|ADDRESS] [--public-url URL] [--trusted-proxy ADDRESS]``. ``app.py`` at the repository
root (what a Hugging Face Space runs) calls :func:`main` after importing ``spaces`` on ZeroGPU.
Gradio (and the uvicorn it brings) is the ``app`` extra and Ray the ``ray`` extra: without them the
server stops with one line naming the ``pip install`` that adds them.
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import os
import signal
import sys
from pathlib import Path

from livesketch.errors import LiveSketchError
from livesketch.prior.checkpoint import ENV_PRIOR
from livesketch.webapp.config import ENV_PUBLIC_URL, ENV_TRUSTED_PROXIES, AppConfig, SetupError

log = logging.getLogger("livesketch.app")
#: seconds open connections (a run's event stream) get to close after SIGTERM or Ctrl-C
GRACEFUL_S = 5
#: why the server cannot start in an install without the ``app`` extra
APP_MISSING = "the web app needs gradio, {what}: pip install livesketch[app]"


def parse_args(argv: list[str] | None = None, prog: str | None = None) -> AppConfig:
    """The server's settings from the command line (prior, public URL and proxies also from the environment)."""
    defaults = AppConfig()  # its prior defaults to $LIVESKETCH_PRIOR, else ModelScope
    parser = argparse.ArgumentParser(
        prog=prog, description="The livesketch web app: draw or upload a sketch, animate it, share the animated SVG."
    )
    parser.add_argument(
        "--prior",
        default=defaults.prior,
        help=f"hub id, local diffusers folder, or 'tiny' (default: ${ENV_PRIOR} or {defaults.prior})",
    )
    # A Hugging Face Space names the address and port in Gradio's variables.
    host = os.environ.get("GRADIO_SERVER_NAME", defaults.host)
    port = int(os.environ.get("GRADIO_SERVER_PORT", defaults.port))
    parser.add_argument(
        "--host",
        default=host,
        help="address to listen on (0.0.0.0 for every interface; default: $GRADIO_SERVER_NAME or 127.0.0.1)",
    )
    parser.add_argument(
        "--port", type=int, default=port, help="port to listen on (default: $GRADIO_SERVER_PORT or 7860)"
    )
    parser.add_argument(
        "--results-dir",
        default=str(defaults.results_dir),
        help="where results, share links, uploads and caches are kept",
    )
    parser.add_argument(
        "--ray", default=None, metavar="auto|ADDRESS", help="run on a pool of Ray workers, one per GPU of that cluster"
    )
    parser.add_argument(
        "--public-url",
        default=defaults.public_url,
        help=(
            "the address visitors use, e.g. https://sketch.example.org; share links are built on it "
            f"(default: ${ENV_PUBLIC_URL}, else the request's host)"
        ),
    )
    parser.add_argument(
        "--trusted-proxy",
        action="append",
        default=None,
        metavar="ADDRESS",
        help=(
            "a reverse proxy whose X-Forwarded-* headers are believed "
            f"(repeatable; default: ${ENV_TRUSTED_PROXIES}, comma-separated)"
        ),
    )
    args = parser.parse_args(argv)
    return AppConfig(
        prior=args.prior,
        host=args.host,
        port=args.port,
        results_dir=args.results_dir,
        ray=args.ray,
        public_url=args.public_url,
        trusted_proxies=tuple(args.trusted_proxy) if args.trusted_proxy else defaults.trusted_proxies,
    )


def _require_extras(config: AppConfig) -> None:
    """SetupError or ClusterError (one line each) when gradio, or Ray for ``--ray``, is not installed."""
    try:
        import gradio  # noqa: F401
        import uvicorn  # noqa: F401
    except ModuleNotFoundError as exc:
        what = "which is not installed" if exc.name in (None, "gradio") else f"and {exc.name} is not installed"
        raise SetupError(APP_MISSING.format(what=what)) from None
    if config.ray is not None:
        from livesketch.batch.cluster import import_ray

        import_ray()


def _timed_protocol(head_s: float) -> type:
    """uvicorn's h11 protocol with a deadline on every request's head (request line and headers):
    ``head_s`` seconds from the connection's start, or from the previous response's end.

    uvicorn has none: a client that connects and sends nothing, or trickles its headers a byte at a
    time, holds its connection (a file descriptor) for as long as it likes, and a few thousand of
    them use up the server. A late head closes the connection; the body's deadline is guard.Guard's.
    """
    from uvicorn.protocols.http.h11_impl import H11Protocol

    class TimedH11Protocol(H11Protocol):
        _head_timer: asyncio.TimerHandle | None = None

        def connection_made(self, transport) -> None:
            super().connection_made(transport)
            self._arm()

        def handle_events(self) -> None:
            super().handle_events()
            if self.cycle is not None and not self.cycle.response_complete:  # a head came in: its request runs
                self._disarm()

        def handle_websocket_upgrade(self, event) -> None:
            self._disarm()  # the connection is the WebSocket protocol's from here
            super().handle_websocket_upgrade(event)

        def on_response_complete(self) -> None:
            self._arm()  # before: a pipelined request the parent starts at once disarms it
            super().on_response_complete()

        def connection_lost(self, exc) -> None:
            self._disarm()
            super().connection_lost(exc)

        def _arm(self) -> None:
            self._disarm()
            self._head_timer = self.loop.call_later(head_s, self._head_late)

        def _disarm(self) -> None:
            if self._head_timer is not None:
                self._head_timer.cancel()
                self._head_timer = None

        def _head_late(self) -> None:
            self._head_timer = None
            if not self.transport.is_closing():
                self.transport.close()

    return TimedH11Protocol


def uvicorn_config(app, config: AppConfig, **options):
    """The uvicorn settings of the app: h11 with the head deadline (``config.request_timeout_s``;
    h11 also caps a head that arrives in pieces at 16 KiB), no forwarded headers (guard.py decides),
    a graceful stop; ``options`` are passed on (tests: the log level)."""
    import uvicorn

    return uvicorn.Config(
        app,
        host=config.host,
        port=config.port,
        http=_timed_protocol(config.request_timeout_s),
        proxy_headers=False,
        timeout_graceful_shutdown=GRACEFUL_S,
        **options,
    )


def _server(config, stop_jobs):
    """uvicorn, but a stop signal first cancels every job, so open event streams end and the run checkpoints."""
    import uvicorn

    class Server(uvicorn.Server):
        def handle_exit(self, sig: int, frame) -> None:
            log.info("stopping: cancelling the runs (the running one writes its checkpoint)")
            stop_jobs()
            super().handle_exit(sig, frame)

    return Server(config)


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """Start the server and serve until SIGTERM or Ctrl-C; exit 2 with one line when it cannot start."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    try:
        config = parse_args(argv, prog)
        _require_extras(config)
        # Gradio keeps uploads in $GRADIO_TEMP_DIR: this server's own, under its results folder.
        os.environ.setdefault("GRADIO_TEMP_DIR", str(Path(config.results_dir) / "uploads"))
        from livesketch.webapp.server import create_app

        app, services = create_app(config)
    except LiveSketchError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    server = _server(uvicorn_config(app, config), services.runner.stop)
    # uvicorn re-raises the stop signal once it has shut down; by then it only has to end main().
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: None)
    server.run()
    services.runner.shutdown(timeout_s=GRACEFUL_S)  # the running job writes its checkpoint on the way out
    services.parse_gate.close()
    log.info("stopped")
    # Everything is written. The event loop's idle worker threads (not daemons) would otherwise
    # hold the process up to their idle timeout, long after the server has closed.
    logging.shutdown()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)
