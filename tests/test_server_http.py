"""The served app over HTTP (in-process uvicorn, tiny prior): API inputs of the wrong type, forged
forwarded headers, what Gradio's file route may serve, downloads' headers, the page's headers.
"""

from __future__ import annotations

import re

import httpx
import pytest
import torch
from serving import RUN_FORM, serve

from livesketch.limits import LIMITS
from livesketch.webapp.config import TINY
from livesketch.webapp.results import DOWNLOADS
from livesketch.webapp.ui import EXAMPLES

FORGED = 'javascript://evil.example"><script>alert(1)</script>'
GOOD = {**RUN_FORM, "prompt": "A fish swimming.", "seed": 1}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The app with the tiny prior and small caps."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with serve(
            tmp_path_factory.mktemp("served") / "results", TINY, max_upload_bytes=100_000, max_video_bytes=300_000
        ) as running:
            yield running
    finally:
        torch.set_num_threads(threads)


def run(url: str, headers: dict | None = None, **changes):
    from gradio_client import Client

    client = Client(url, verbose=False, headers=headers)
    inputs = {**GOOD, "svg": (EXAMPLES / "fish.svg").read_text(encoding="utf-8"), **changes}
    return client.predict(*inputs.values(), api_name="/run")


@pytest.mark.parametrize(
    "changes,message",
    [
        (dict(seed=1e308), f"Seed must be a whole number from 0 to {LIMITS.seed}."),
        (dict(prior=None), "Pick a prior"),
        (dict(svg=5), "The sketch must be the editor&#x27;s SVG text"),
        (dict(svg={"svg": "<svg/>"}), "The sketch must be the editor&#x27;s SVG text"),
        (dict(steps=10**9), "Steps must be a whole number from 1 to 1000."),
        (dict(prompt="x" * 5000), "over the 2000 limit"),
        (dict(video_size="4096"), "Video size must be the sketch&#x27;s size or one of 512, 1024 px."),
    ],
)
def test_api_inputs_of_any_type_get_the_page_messages(server, changes, message):
    progress = run(server[0], **changes)[0]
    assert 'data-kind="error"' in progress and message in progress, progress
    assert "unexpectedly" not in progress and "attribute" not in progress


def test_a_forged_forwarded_host_makes_no_link_and_results_are_served_only_by_the_share_route(server):
    url, services = server
    final = run(url, headers={"X-Forwarded-Host": FORGED, "X-Forwarded-Proto": "javascript"})
    share, downloads, embed = final[4], final[3], final[5]
    assert re.fullmatch(re.escape(url) + r"/a/[A-Za-z0-9_-]{22}\.svg", share), (
        share
    )  # built on the Host the client used
    for text in (share, downloads, embed):
        assert "evil" not in text and "javascript" not in text and "<script" not in text
    result_id = share.rsplit("/", 1)[1][: -len(".svg")]

    links = re.findall(r'href="([^"]+)"', downloads)
    assert len(links) == len(DOWNLOADS)
    for link in links:
        r = httpx.get(url + link)
        assert r.status_code == 200 and r.headers["content-disposition"].startswith("attachment")
        assert r.headers["x-content-type-options"] == "nosniff"
        assert r.headers["content-security-policy"] == "default-src 'none'; style-src 'unsafe-inline'"

    folder = services.store.root / result_id
    (folder / "planted.html").write_text("<script>alert(1)</script>", encoding="utf-8")
    (services.config.results_dir / "notes.txt").write_text("private", encoding="utf-8")
    for path in (folder / "animation.svg", folder / "planted.html", services.config.results_dir / "notes.txt"):
        assert httpx.get(f"{url}/gradio_api/file={path}").status_code == 403, path
    assert httpx.get(f"{url}/a/{result_id}/planted.html").status_code == 404

    # The same headers from a configured proxy do reach the link (so the check above is not vacuous).
    services.config.trusted_proxies = ("127.0.0.1",)
    try:
        proxied = run(url, headers={"X-Forwarded-Host": "sketch.example:8443", "X-Forwarded-Proto": "https"})[4]
    finally:
        services.config.trusted_proxies = ()
    assert re.fullmatch(r"https://sketch\.example:8443/a/[A-Za-z0-9_-]{22}\.svg", proxied), proxied


def test_uploads_are_capped_and_served_back_locked_down(server):
    url = server[0]
    svg = b'<svg xmlns="http://www.w3.org/2000/svg"><script>alert(1)</script></svg>'
    r = httpx.post(f"{url}/gradio_api/upload", files={"files": ("x.svg", svg, "image/svg+xml")})
    assert r.status_code == 200, r.text
    (path,) = r.json()
    assert path.startswith(str(server[1].config.results_dir / "uploads"))  # the server's own upload folder
    back = httpx.get(f"{url}/gradio_api/file={path}")
    assert back.status_code == 200 and back.content == svg
    assert back.headers["x-content-type-options"] == "nosniff"
    assert back.headers["content-security-policy"].endswith("sandbox")
    big = httpx.post(f"{url}/gradio_api/upload", files={"files": ("v.gif", b"x" * 1_400_000, "image/gif")})
    assert big.status_code == 413 and "limit" in big.text


def test_the_page_is_sent_with_csp_no_framing_and_nosniff(server):
    r = httpx.get(server[0] + "/")
    assert r.status_code == 200 and "text/html" in r.headers["content-type"]
    assert "frame-ancestors 'none'" in r.headers["content-security-policy"]
    assert r.headers["x-frame-options"] == "DENY" and r.headers["x-content-type-options"] == "nosniff"
