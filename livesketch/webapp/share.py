"""Share links: ``GET /a/<id>.svg`` serves a stored animation as an image, locked down.

The SVG is the project's own output, but it is served as if it were hostile anyway: no script, no
external loads, no sniffing. Embedded with ``<img>``, SMIL plays and nothing else runs.
"""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import FileResponse, PlainTextResponse, Response

from livesketch.webapp.results import ResultStore

SVG_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "Content-Security-Policy": "default-src 'none'; style-src 'unsafe-inline'",
    # A result never changes once written; its id is its version.
    "Cache-Control": "public, max-age=31536000, immutable",
    "Referrer-Policy": "no-referrer",
}


def share_path(result_id: str) -> str:
    """The server-relative URL of a result's animated SVG."""
    return f"/a/{result_id}.svg"


def share_router(store: ResultStore) -> APIRouter:
    """Routes that serve the results in ``store``."""
    router = APIRouter()

    @router.get("/a/{name}")
    def shared_svg(name: str) -> Response:
        result_id, dot, ext = name.rpartition(".")
        path = store.svg_path(result_id) if dot and ext == "svg" else None
        if path is None:
            return PlainTextResponse("No such animation.", status_code=404, headers={"X-Content-Type-Options": "nosniff"})
        return FileResponse(path, media_type="image/svg+xml", headers=SVG_HEADERS)

    return router
