"""The share route as the real app serves it: every header of a 200 and a 404, the ids' entropy,
and the route's place before Gradio's catch-all ``/`` mount, through ``create_app``."""

from __future__ import annotations

import base64
import re

import numpy as np
import pytest
from fastapi.testclient import TestClient

import livesketch
from livesketch.webapp import results, views
from livesketch.webapp.config import AppConfig
from livesketch.webapp.results import ResultStore, new_id
from livesketch.webapp.server import create_app
from livesketch.webapp.share import file_stem

#: what a share link must answer with, written out here rather than taken from share.py
SHARED_SVG_HEADERS = {
    "content-type": "image/svg+xml",
    "x-content-type-options": "nosniff",
    "content-security-policy": "default-src 'none'; style-src 'unsafe-inline'",
    "cache-control": "public, max-age=31536000, immutable",
    "referrer-policy": "no-referrer",
    "accept-ranges": "bytes",  # FileResponse's
    "x-frame-options": "DENY",  # the guard middleware's, on every response
}
NOT_FOUND_HEADERS = {
    "content-type": "text/plain; charset=utf-8",
    "x-content-type-options": "nosniff",
    "x-frame-options": "DENY",  # the guard's, on every response
    "referrer-policy": "same-origin",  # the guard's default where a route sets none
}
#: headers whose values depend on the file or the clock; their presence is still checked
VARIABLE = {"content-length", "etag", "last-modified", "date"}


def two_strokes() -> livesketch.Sketch:
    return livesketch.Sketch.from_strokes(
        [
            np.array([[20, 20], [60, 30], [90, 70], [120, 110]], float),
            np.array([[140, 30], [170, 60], [200, 90], [230, 120]], float),
        ]
    )


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    """The real app (page, mounts and all); its prior is absent, so nothing heavy loads."""
    root = tmp_path_factory.mktemp("app")
    app, services = create_app(AppConfig(prior=str(root / "no-prior"), results_dir=root, device="cpu"))
    stored = services.store.save(livesketch.static_animation(two_strokes(), 2), export_size=16)
    with TestClient(app) as client:
        yield client, stored
    services.runner.shutdown()


def fixed(headers) -> dict[str, str]:
    return {k: v for k, v in headers.items() if k not in VARIABLE}


def test_a_share_link_answers_with_exactly_the_locked_down_headers(app):
    client, stored = app
    r = client.get(f"/a/{stored.id}.svg")
    assert r.status_code == 200 and r.content == stored.svg.read_bytes()  # the router, not Gradio's "/"
    assert fixed(r.headers) == SHARED_SVG_HEADERS
    assert int(r.headers["content-length"]) == len(r.content) and "etag" in r.headers


@pytest.mark.parametrize("path", ["/a/AAAAAAAAAAAAAAAAAAAAAA.svg", "/a/{id}.png", "/a/{id}", "/a/.svg", "/a/{id}x.svg"])
def test_unknown_links_404_with_nosniff_and_nothing_else(app, path):
    client, stored = app
    r = client.get(path.format(id=stored.id))
    assert r.status_code == 404 and r.text == "No such animation."
    assert fixed(r.headers) == NOT_FOUND_HEADERS and int(r.headers["content-length"]) == len(r.content)


def test_the_page_is_still_served_at_the_root(app):
    client, _ = app
    r = client.get("/")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html") and "gradio" in r.text.lower()


def test_ids_carry_128_random_bits():
    ids = [new_id() for _ in range(2000)]
    assert all(results.ID_PATTERN.fullmatch(i) for i in ids)
    raw = np.array([list(base64.urlsafe_b64decode(i + "==")) for i in ids], dtype=np.uint8)
    assert raw.shape == (2000, 16)  # 16 bytes each, nothing padded on
    # A generator of b random bits repeats within 2000 draws with probability 1 - exp(-2000**2 / 2**(b+1)):
    # certain for 16 bits, about 1e-32 for 128.
    assert len(set(ids)) == len(ids)
    # every one of the 128 bits varies, half the time on, as independent fair coins do (6 sigma)
    ones = np.unpackbits(raw, axis=1).mean(axis=0)
    assert ones.shape == (128,) and np.all(np.abs(ones - 0.5) < 6 * 0.5 / np.sqrt(2000))


def test_the_store_names_results_with_new_ids(tmp_path, monkeypatch):
    monkeypatch.setattr(results, "new_id", lambda: "B" * 22)
    stored = ResultStore(tmp_path).save(livesketch.static_animation(two_strokes(), 1), export_size=16)
    assert stored.id == "B" * 22 and stored.directory.name == "B" * 22


def test_head_answers_like_get_without_a_body(app):
    client, stored = app
    for path in (f"/a/{stored.id}.svg", f"/a/{stored.id}/fish-animation.svg", f"/a/{stored.id}/animation.json"):
        got, head = client.get(path), client.head(path)
        assert head.status_code == got.status_code == 200 and head.content == b""
        assert (
            fixed(head.headers) == fixed(got.headers)
            and head.headers["content-length"] == got.headers["content-length"]
        )
    missing = client.head("/a/AAAAAAAAAAAAAAAAAAAAAA.svg")
    assert missing.status_code == 404 and fixed(missing.headers) == NOT_FOUND_HEADERS


@pytest.mark.parametrize(
    "upload, offered",
    [
        ("fish.svg", "fish-animation.svg"),
        ("Mon Chât été.SVG", "mon-chat-ete-animation.svg"),
        ('a"; filename=x.exe\r\nSet-Cookie: y.svg', "a-filename-x-exe-set-cookie-y-animation.svg"),
        ("日本.svg", "sketch-animation.svg"),
    ],
)
def test_downloads_are_named_after_the_sketch_with_a_safe_stem(app, upload, offered):
    client, stored = app
    html = views.download_links(stored.id, file_stem(upload))
    link = re.search(r'href="([^"]+animation\.svg)" download="([^"]+)"', html)
    assert link.group(2) == offered and link.group(1) == f"/a/{stored.id}/{offered}"
    r = client.get(link.group(1))
    assert r.status_code == 200 and r.content == stored.svg.read_bytes()
    assert r.headers["content-disposition"] == f'attachment; filename="{offered}"'


@pytest.mark.parametrize(
    "name",
    ["Fish-animation.svg", "fish--animation.svg", "-animation.svg", "fish-planted.html", "a" * 41 + "-animation.svg"],
)
def test_download_names_outside_the_stem_shape_404(app, name):
    client, stored = app
    assert client.get(f"/a/{stored.id}/{name}").status_code == 404


@pytest.mark.parametrize(
    "root, stem",
    [
        ('<svg xmlns="http://www.w3.org/2000/svg" data-sketch="fish-224" width="224">', "fish-224"),
        ('<svg xmlns="http://www.w3.org/2000/svg" data-sketch="../etc" width="1">', "sketch"),
        ('<svg xmlns="http://www.w3.org/2000/svg" data-sketch="a&quot; x" width="1">', "sketch"),
        ('<svg xmlns="http://www.w3.org/2000/svg" data-sketch="' + "a" * 41 + '">', "sketch"),
        ('<svg xmlns="http://www.w3.org/2000/svg" width="1">', "sketch"),
        (None, "sketch"),
    ],
)
def test_the_editor_names_its_sketch_only_with_a_safe_stem(root, stem):
    from livesketch.webapp.sketches import editor_stem

    assert editor_stem(root) == stem
