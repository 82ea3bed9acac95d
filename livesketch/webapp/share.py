"""Share links and downloads: the only routes that serve results, locked down.

``GET /a/<id>.svg`` serves a stored animation as an image; ``GET /a/<id>/<stem>-<name>`` serves one
of the downloads (results.DOWNLOADS) as an attachment named after the sketch (``fish-animation.svg``):
the stem is the link's own, from :func:`file_stem`, and any other shape is a 404, so no user text ever
reaches a header. Both answer HEAD like GET (link checkers and previews ask with HEAD). The SVGs are the
project's own output, but they are served as if they were hostile anyway: no script, no external loads,
no sniffing.
Embedded with ``<img>``, SMIL plays and nothing else runs.
"""

from __future__ import annotations

import re
import unicodedata

from fastapi import APIRouter
from fastapi.responses import FileResponse, PlainTextResponse, Response

from livesketch.webapp.results import DOWNLOADS, ResultStore

LOCKED_DOWN = {
    "X-Content-Type-Options": "nosniff",
    "Content-Security-Policy": "default-src 'none'; style-src 'unsafe-inline'",
    "Referrer-Policy": "no-referrer",
}
#: a result never changes once written; its id is its version
SVG_HEADERS = {**LOCKED_DOWN, "Cache-Control": "public, max-age=31536000, immutable"}
#: a download's file-name stem: lower-case ASCII words joined by single hyphens
STEM = re.compile(r"[a-z0-9]+(?:-[a-z0-9]+)*")
STEM_CHARS = 40
DEFAULT_STEM = "sketch"


def file_stem(name: object) -> str:
    """A safe file-name stem for a sketch called ``name`` (an upload's file name, say).

    Accents are dropped (NFKD), every other run of characters outside [a-z0-9] becomes one hyphen,
    and the result is cut to STEM_CHARS; nothing usable gives DEFAULT_STEM.
    """
    if not isinstance(name, str):
        return DEFAULT_STEM
    stem = name.rsplit("/", 1)[-1].rsplit("\\", 1)[-1]
    stem = stem[: -len(".svg")] if stem.lower().endswith(".svg") else stem
    ascii_text = unicodedata.normalize("NFKD", stem).encode("ascii", "ignore").decode("ascii").lower()
    stem = re.sub(r"[^a-z0-9]+", "-", ascii_text).strip("-")[:STEM_CHARS].strip("-")
    return stem or DEFAULT_STEM


def download_name(stem: str, name: str) -> str:
    """The file name a download is offered under: ``<stem>-<name>``."""
    return f"{file_stem(stem)}-{name}"


def _download_file(requested: str) -> str | None:
    """The stored download a requested file name stands for (results.DOWNLOADS), or None.

    The bare names (``animation.svg``) are links of the page before downloads were named.
    """
    if requested in DOWNLOADS:
        return requested
    for name in DOWNLOADS:
        stem = requested[: -len(name) - 1]
        if requested.endswith("-" + name) and len(stem) <= STEM_CHARS and STEM.fullmatch(stem):
            return name
    return None


def share_path(result_id: str) -> str:
    """The server-relative URL of a result's animated SVG."""
    return f"/a/{result_id}.svg"


def download_path(result_id: str, name: str, stem: str = DEFAULT_STEM) -> str:
    """The server-relative URL of one download of a result, named after its sketch."""
    return f"/a/{result_id}/{download_name(stem, name)}"


def _not_found() -> Response:
    return PlainTextResponse("No such animation.", status_code=404, headers={"X-Content-Type-Options": "nosniff"})


def share_router(store: ResultStore) -> APIRouter:
    """Routes that serve the results in ``store``."""
    router = APIRouter()

    @router.api_route("/a/{name}", methods=["GET", "HEAD"])
    def shared_svg(name: str) -> Response:
        result_id, dot, ext = name.rpartition(".")
        path = store.file(result_id) if dot and ext == "svg" else None
        if path is None:
            return _not_found()
        return FileResponse(path, media_type="image/svg+xml", headers=SVG_HEADERS)

    @router.api_route("/a/{result_id}/{requested}", methods=["GET", "HEAD"])
    def download(result_id: str, requested: str) -> Response:
        name = _download_file(requested)
        path = store.file(result_id, name) if name else None
        if path is None:
            return _not_found()
        return FileResponse(path, media_type=DOWNLOADS[name], filename=requested, headers=SVG_HEADERS)

    return router
