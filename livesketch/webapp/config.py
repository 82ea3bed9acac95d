"""Settings of the web app: one dataclass, filled from app.py's flags or by tests."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from livesketch.errors import LiveSketchError
from livesketch.limits import LIMITS

# The default prior (``$LIVESKETCH_PRIOR``, else ModelScope) is the library's own rule.
from livesketch.prior.checkpoint import default_prior

#: name of the tiny random test prior, made on demand in the cache folder (tests only: never offered)
TINY = "tiny"
#: the toy prior shipped with livesketch: offered next to the configured prior, the fallback offline
TOY = "toy"
#: the radio value of the Wan 2.1 prior, offered beside the configured one (it stands for WAN_PRIOR)
WAN = "wan"
#: environment variables read when the flags are not given
ENV_PUBLIC_URL = "LIVESKETCH_PUBLIC_URL"
ENV_TRUSTED_PROXIES = "LIVESKETCH_TRUSTED_PROXIES"
#: a host name or address with an optional port (what a share link may be built on)
HOST = r"(?:[A-Za-z0-9](?:[A-Za-z0-9.-]{0,252})|\[[0-9A-Fa-f:.]+\])(?::[0-9]{1,5})?"
PUBLIC_URL = re.compile(rf"https?://{HOST}(?:/[A-Za-z0-9._~/-]*)?")


@dataclass(frozen=True)
class DeviceLimits:
    """The largest run one kind of device takes from the page (and its API)."""

    steps: int
    frames: int
    size: int


class SetupError(LiveSketchError):
    """The server cannot start with these settings (e.g. an unusable results folder)."""


def env_proxies() -> tuple[str, ...]:
    """The proxies named in ``$LIVESKETCH_TRUSTED_PROXIES`` (comma-separated addresses)."""
    return tuple(p.strip() for p in os.environ.get(ENV_TRUSTED_PROXIES, "").split(",") if p.strip())


@dataclass
class AppConfig:
    """Everything the page and its server need to know.

    Attributes:
        prior: hub id, local diffusers folder, ``"toy"`` (the shipped toy prior) or ``"tiny"`` (the
            random test prior, for tests).
        host, port: where uvicorn listens.
        results_dir: results and caches; kept across restarts (share links stay valid).
        public_url: the address visitors reach the server at (``https://host/``); share links
            are built on it. Empty: from the request's Host (or a trusted proxy's forwarded host).
        trusted_proxies: client addresses whose X-Forwarded-Host/Proto/For headers are believed;
            from anyone else those headers are dropped before the app sees them.
        device: ``"auto"``, ``"cpu"`` or ``"cuda"``; one job runs at a time on it.
        max_upload_bytes: largest SVG accepted from an upload or the editor.
        max_video_bytes: largest reference video accepted for ``fit`` (also the largest upload).
        max_upload_store_bytes: all uploads kept at once; further uploads wait until old ones expire.
        upload_ttl_s: seconds an upload is kept (Gradio's cache expiry).
        max_prompt_chars: longest prompt (the text encoder reads 77 tokens, a few hundred characters).
        queue_size: jobs that may wait behind the running one before "queue full".
        runs_per_visitor: runs one visitor (client address) may have running or waiting at once.
        parse_concurrency: SVG parses (uploads, editor, Run) that may run at once; others wait
            (one visitor parses one sketch at a time: livesketch.webapp.parsing).
        parse_budget_s: seconds one SVG may take to read (parse and edge cut); longer ones are refused.
        request_timeout_s: seconds a client has to send a request's headers, and the longest pause
            in its body (which must also average guard.MIN_BODY_RATE bytes a second after that
            long); a slower client is cut off, so trickling connections cannot pile up.
        preview_every: steps between streamed previews (the bar moves at every step).
        stall_s: seconds without a step (or a status line) after which the page says the run
            has not advanced and the server is busy (the run goes on).
        checkpoint_every: steps between a run's checkpoints (what a restart resumes from).
        steps, frames, fps: the page's defaults for those controls.
        max_steps, max_frames, max_fps: the largest values the page (and its API) accepts (a
            public server's policy; steps and frames within livesketch.limits.LIMITS).
        size: side in pixels the frames are rendered at for the prior (the GIF and MP4 are the
            sketch's own size or the Video size picked, results.export_side).
        cpu_limits: the limits (steps, frames, render size) on a server without a GPU, in place
            of max_steps, max_frames and size (see livesketch.webapp.capacity).
        ray: None runs on this machine; ``auto`` or a Ray cluster address sends runs to a pool of
            Ray actors (one per GPU; see livesketch.webapp.ray_runner).
    """

    prior: str = field(default_factory=default_prior)
    host: str = "127.0.0.1"
    port: int = 7860
    results_dir: Path = Path("results")
    public_url: str = field(default_factory=lambda: os.environ.get(ENV_PUBLIC_URL, ""))
    trusted_proxies: tuple[str, ...] = field(default_factory=env_proxies)
    device: str = "auto"
    max_upload_bytes: int = 5_000_000
    max_video_bytes: int = 50_000_000
    max_upload_store_bytes: int = 1_000_000_000
    upload_ttl_s: int = 1800
    max_prompt_chars: int = 2000
    queue_size: int = 8
    runs_per_visitor: int = 2
    parse_concurrency: int = 2
    parse_budget_s: float = 10.0
    request_timeout_s: float = 20.0
    preview_every: int = 10
    stall_s: float = 40.0
    checkpoint_every: int = 100
    steps: int = 500
    frames: int = 24
    fps: float = 8.0
    max_steps: int = 2000
    max_frames: int = 48
    max_fps: float = 30.0
    size: int = 256
    cpu_limits: DeviceLimits = DeviceLimits(steps=1000, frames=24, size=128)
    ray: str | None = None

    def __post_init__(self) -> None:
        self.results_dir = Path(self.results_dir).resolve()
        self.trusted_proxies = tuple(self.trusted_proxies)
        url = self.public_url.strip().rstrip("/")
        if url and not PUBLIC_URL.fullmatch(url):
            raise SetupError(
                f"the public URL {url!r} is not an http(s)://host[:port][/path] address; "
                f"fix --public-url or ${ENV_PUBLIC_URL}"
            )
        self.public_url = url
        if not self.stall_s > 0:
            raise SetupError(f"stall_s must be a positive number of seconds, not {self.stall_s!r}")
        cpu = self.cpu_limits
        if not all(
            s <= LIMITS.steps and f <= LIMITS.frames and 8 <= z <= LIMITS.size
            for s, f, z in ((self.max_steps, self.max_frames, self.size), (cpu.steps, cpu.frames, cpu.size))
        ):
            raise SetupError(
                f"the page's limits must stay within the library's: steps <= {LIMITS.steps}, "
                f"frames <= {LIMITS.frames}, size 8 to {LIMITS.size}"
            )
