"""Run the livesketch web app: ``python app.py [--prior ID|PATH|toy] [--host H] [--port P] [--results-dir DIR] [--ray auto|ADDRESS] [--public-url URL]``."""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
from pathlib import Path

if os.environ.get("SPACES_ZERO_GPU"):  # a ZeroGPU Space: spaces must be imported before torch touches CUDA
    import spaces  # noqa: F401

import uvicorn

from livesketch.errors import LiveSketchError
from livesketch.prior.checkpoint import ENV_PRIOR
from livesketch.webapp.config import ENV_PUBLIC_URL, ENV_TRUSTED_PROXIES, AppConfig

log = logging.getLogger("livesketch.app")
#: seconds open connections (a run's event stream) get to close after SIGTERM or Ctrl-C
GRACEFUL_S = 5


def parse_args(argv: list[str] | None = None) -> AppConfig:
    """The server's settings from the command line (prior, public URL and proxies also from the environment)."""
    defaults = AppConfig()  # its prior defaults to $LIVESKETCH_PRIOR, else ModelScope
    parser = argparse.ArgumentParser(description="The livesketch web app: draw or upload a sketch, animate it, share the animated SVG.")
    parser.add_argument("--prior", default=defaults.prior, help=f"hub id, local diffusers folder, or 'tiny' (default: ${ENV_PRIOR} or {defaults.prior})")
    # A Hugging Face Space names the address and port in Gradio's variables.
    host = os.environ.get("GRADIO_SERVER_NAME", defaults.host)
    port = int(os.environ.get("GRADIO_SERVER_PORT", defaults.port))
    parser.add_argument("--host", default=host, help="address to listen on (0.0.0.0 for every interface; default: $GRADIO_SERVER_NAME or 127.0.0.1)")
    parser.add_argument("--port", type=int, default=port, help="port to listen on (default: $GRADIO_SERVER_PORT or 7860)")
    parser.add_argument("--results-dir", default=str(defaults.results_dir), help="where results, share links, uploads and caches are kept")
    parser.add_argument("--ray", default=None, metavar="auto|ADDRESS", help="run on a pool of Ray workers, one per GPU of that cluster")
    parser.add_argument(
        "--public-url", default=defaults.public_url,
        help=f"the address visitors use, e.g. https://sketch.example.org; share links are built on it (default: ${ENV_PUBLIC_URL}, else the request's host)",
    )
    parser.add_argument(
        "--trusted-proxy", action="append", default=None, metavar="ADDRESS",
        help=f"a reverse proxy whose X-Forwarded-* headers are believed (repeatable; default: ${ENV_TRUSTED_PROXIES}, comma-separated)",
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


class _Server(uvicorn.Server):
    """uvicorn, but a stop signal first cancels every job, so open event streams end and the run checkpoints."""

    def __init__(self, config: uvicorn.Config, stop_jobs) -> None:
        super().__init__(config)
        self._stop_jobs = stop_jobs

    def handle_exit(self, sig: int, frame) -> None:
        log.info("stopping: cancelling the runs (the running one writes its checkpoint)")
        self._stop_jobs()
        super().handle_exit(sig, frame)


def main(argv: list[str] | None = None) -> None:
    """Start the server and serve until SIGTERM or Ctrl-C; exit 2 with one line when it cannot start."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    try:
        config = parse_args(argv)
        # Gradio keeps uploads in $GRADIO_TEMP_DIR: this server's own, under its results folder.
        os.environ.setdefault("GRADIO_TEMP_DIR", str(Path(config.results_dir) / "uploads"))
        from livesketch.webapp.server import create_app

        app, services = create_app(config)
    except LiveSketchError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    server = _Server(
        uvicorn.Config(app, host=config.host, port=config.port, proxy_headers=False, timeout_graceful_shutdown=GRACEFUL_S),
        services.runner.stop,
    )
    # uvicorn re-raises the stop signal once it has shut down; by then it only has to end main().
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: None)
    server.run()
    services.runner.shutdown(timeout_s=GRACEFUL_S)  # the running job writes its checkpoint on the way out
    log.info("stopped")
    # Everything is written. The event loop's idle worker threads (not daemons) would otherwise
    # hold the process up to their idle timeout, long after the server has closed.
    logging.shutdown()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":
    main()
