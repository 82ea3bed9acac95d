"""The server's front door: body-size caps, the upload store's cap, forwarded headers, security headers.

One ASGI middleware around the whole app (page, API, uploads, share links):

- Bodies: a request whose Content-Length is over its route's cap is refused before it is read; a
  body streamed past the cap (no or a false Content-Length) is cut off there and answered 413.
  Uploads may be as large as a reference video; every other request as large as an SVG sent
  as JSON text (escaping at most doubles it).
- The upload store: while Gradio's upload folder holds ``max_upload_store_bytes``, further
  uploads are refused (507) until old ones expire (``upload_ttl_s``). The folder is recounted
  at most once a second, so a burst may overshoot by a second's worth of uploads.
- Forwarded headers (X-Forwarded-Host/Proto/For, Forwarded) are dropped unless the peer is a
  configured proxy; from a proxy, the last X-Forwarded-For address becomes the client's.
- Slow bodies: a body may pause at most ``request_timeout_s`` and must average MIN_BODY_RATE bytes
  a second beyond its first ``request_timeout_s``; a slower one is cut off, answered 408 and its
  connection closed (the headers' deadline is the server's: launch.py).
- The request's head: a query string over MAX_QUERY_BYTES keeps its names with empty values (so
  ``/?run=<junk>`` reads as an unknown run, as a short junk id does), and a head over
  MAX_HEAD_BYTES is refused (431): Gradio builds a URL of the whole request and fails on a long
  one with a traceback.
- Security headers on every response: nosniff, no framing, and a Content-Security-Policy: the
  page's allows what Gradio needs (its own scripts, inline styles and the eval its gr.HTML
  ``js_on_load`` uses), files of Gradio's file routes (``file=`` and the older ``file/``, however
  many slashes) get the share route's locked-down policy.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Awaitable, Callable, MutableMapping
from pathlib import Path
from typing import Any

import anyio
from gradio.utils import get_upload_folder

from livesketch.webapp.config import AppConfig
from livesketch.webapp.priors import folder_bytes
from livesketch.webapp.share import LOCKED_DOWN

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]

FORWARDED = (b"x-forwarded-host", b"x-forwarded-proto", b"x-forwarded-for", b"x-forwarded-port", b"forwarded")
#: what the Gradio page needs: its scripts (with eval, for gr.HTML's js_on_load), inline styles,
#: data:/blob: images and media, its API on the same origin; never framed, no plugins
PAGE_CSP = (
    "default-src 'self'; script-src 'self' 'unsafe-inline' 'unsafe-eval'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; media-src 'self' data: blob:; font-src 'self' data:; connect-src 'self'; "
    "worker-src 'self' blob:; object-src 'none'; base-uri 'self'; form-action 'self'; frame-ancestors 'none'"
)
ALWAYS = {b"x-content-type-options": b"nosniff", b"x-frame-options": b"DENY", b"referrer-policy": b"same-origin"}
#: files from Gradio's file route (uploads sent back): the share route's policy, and sandboxed
FILE_HEADERS = {k.lower().encode(): v.encode() for k, v in LOCKED_DOWN.items()}
FILE_HEADERS[b"content-security-policy"] += b"; sandbox"
#: multipart framing around an uploaded file
UPLOAD_OVERHEAD = 1_000_000
#: seconds between walks of the upload folder (a walk of many files must not run per request)
STORE_RECOUNT_S = 1.0
#: bytes a second a body must average once its first request_timeout_s are over (Apache's MinRate)
MIN_BODY_RATE = 500
#: a run id is 22 characters; no query the page makes comes near this
MAX_QUERY_BYTES = 2048
#: h11's own cap on a request head that arrives in pieces, applied to one that arrives whole
MAX_HEAD_BYTES = 16 * 1024
#: Gradio's routes that serve files: ``file=PATH`` and the older ``file/PATH`` (slashes collapsed first)
FILE_ROUTE = re.compile(r"/gradio_api/file[=/]")


class _TooLarge(Exception):
    pass


class _TooSlow(Exception):
    pass


class _Body:
    """A request's body as the app reads it: counted against ``cap`` (_TooLarge past it) and timed
    (_TooSlow when it pauses over ``idle_s``, or averages under MIN_BODY_RATE after its first ``idle_s``)."""

    def __init__(self, receive: Receive, cap: int, idle_s: float) -> None:
        self._receive, self.cap, self.idle_s = receive, cap, idle_s
        self.opened = time.monotonic()
        self.received = 0
        self.over = self.slow = self.done = False

    async def receive(self) -> Message:
        if self.slow:
            raise _TooSlow
        if self.done:  # the app waits for the client to go (a stream): no deadline
            return await self._receive()
        wait = min(self.idle_s, self.opened + self.idle_s + self.received / MIN_BODY_RATE - time.monotonic())
        with anyio.move_on_after(max(wait, 0.0)) as timer:
            message = await self._receive()
        if timer.cancelled_caught:
            self.slow = True
            raise _TooSlow
        if message["type"] == "http.request":
            self.received += len(message.get("body", b""))
            self.done = not message.get("more_body", False)
            if self.received > self.cap:
                self.over = True
                raise _TooLarge
        return message


class Guard:
    """The middleware (``app.add_middleware(Guard, config=...)``)."""

    def __init__(self, app: Callable, config: AppConfig) -> None:
        self.app = app
        self.config = config
        self.upload_cap = config.max_video_bytes + UPLOAD_OVERHEAD
        self.body_cap = 2 * config.max_upload_bytes + UPLOAD_OVERHEAD
        self._stored, self._counted_at = 0, -math.inf

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        scope = _short_query(self._forwarded(scope))
        if scope["type"] == "websocket":
            return await self.app(scope, receive, send)
        if _head_bytes(scope) > MAX_HEAD_BYTES:
            return await _refuse(send, 431, "The request's address or headers are too long: send a shorter one.")
        upload = scope["path"].endswith("/gradio_api/upload")
        cap = self.upload_cap if upload else self.body_cap
        length = _header(scope, b"content-length")
        if length is not None and (not length.isdigit() or int(length) > cap):
            return await _refuse(send, 413, f"The request is over the {cap / 1e6:.0f} MB limit: send a smaller file.")
        if upload and await self._stored_bytes() >= self.config.max_upload_store_bytes:
            return await _refuse(send, 507, "The server's upload space is full: try again in a few minutes.")

        body = _Body(receive, cap, self.config.request_timeout_s)
        started = False

        async def secured(message: Message) -> None:
            nonlocal started
            if body.over or body.slow:  # whatever the app answers to the cut-off body, the client hears 413 or 408
                return
            if message["type"] == "http.response.start":
                started = True
                message["headers"] = self._headers(scope, list(message.get("headers", [])))
            await send(message)

        try:
            await self.app(scope, body.receive, secured)
        except (_TooLarge, _TooSlow):
            pass
        if body.over and not started:
            await _refuse(send, 413, f"The request is over the {cap / 1e6:.0f} MB limit: send a smaller file.")
        elif body.slow and not started:
            await _refuse(send, 408, "The request's body came too slowly: send it again.", close=True)

    async def _stored_bytes(self) -> int:
        """Bytes in the upload folder, walked in a worker thread at most once per STORE_RECOUNT_S."""
        now = time.monotonic()
        if now - self._counted_at > STORE_RECOUNT_S:
            self._stored = await anyio.to_thread.run_sync(folder_bytes, Path(get_upload_folder()))
            self._counted_at = now
        return self._stored

    def _forwarded(self, scope: Scope) -> Scope:
        client = scope.get("client") or ("", 0)
        headers = scope.get("headers", [])
        if client[0] in self.config.trusted_proxies:
            chain = _header(scope, b"x-forwarded-for")
            if chain:
                return {**scope, "client": (chain.split(",")[-1].strip(), 0)}
            return scope
        kept = [(k, v) for k, v in headers if k.lower() not in FORWARDED]
        return scope if len(kept) == len(headers) else {**scope, "headers": kept}

    def _headers(self, scope: Scope, headers: list[tuple[bytes, bytes]]) -> list[tuple[bytes, bytes]]:
        extra = dict(ALWAYS)
        if FILE_ROUTE.search(re.sub(r"/{2,}", "/", scope["path"])):
            extra.update(FILE_HEADERS)
            headers = [(k, v) for k, v in headers if k.lower() not in extra]  # ours replace Gradio's
        elif b"text/html" in dict((k.lower(), v) for k, v in headers).get(b"content-type", b""):
            extra[b"content-security-policy"] = PAGE_CSP.encode()
        present = {k.lower() for k, _ in headers}
        return headers + [(k, v) for k, v in extra.items() if k not in present]


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", []):
        if key.lower() == name:
            return value.decode("latin-1")
    return None


def _short_query(scope: Scope) -> Scope:
    """``scope`` with a query string over MAX_QUERY_BYTES cut to its names with empty values (to
    nothing when even those are too long): the app answers as it does to values it does not know."""
    query = scope.get("query_string", b"")
    if len(query) <= MAX_QUERY_BYTES:
        return scope
    names = b"&".join(part.split(b"=", 1)[0] + b"=" for part in query.split(b"&"))
    return {**scope, "query_string": names if len(names) <= MAX_QUERY_BYTES else b""}


def _head_bytes(scope: Scope) -> int:
    """The size of the request's head as the app sees it: path, query and headers."""
    headers = sum(len(k) + len(v) for k, v in scope.get("headers", []))
    return len(scope.get("raw_path") or scope["path"].encode()) + len(scope.get("query_string", b"")) + headers


async def _refuse(send: Send, status: int, text: str, close: bool = False) -> None:
    """Answer ``status`` with one line of text (``close``: and end the connection after it)."""
    body = text.encode("utf-8")
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"text/plain; charset=utf-8"),
                (b"content-length", str(len(body)).encode()),
                *ALWAYS.items(),
                *([(b"connection", b"close")] if close else []),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})
