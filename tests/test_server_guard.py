"""The server's front door and checks without a real page: guard.Guard around a small FastAPI app,
the Run form's checks, the per-visitor limit, the parse gate, share links, and the result store's
start-up clean-up.
"""

from __future__ import annotations

import html
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from fastapi import FastAPI, Request
from fastapi.responses import HTMLResponse, PlainTextResponse, Response
from fastapi.testclient import TestClient
from serving import RUN_FORM, one_stroke_svg

import livesketch
from livesketch.limits import LIMITS
from livesketch.webapp import guard, handlers
from livesketch.webapp.config import TINY, AppConfig, SetupError
from livesketch.webapp.forms import DEFAULT_CHOICE, RunForm
from livesketch.webapp.guard import PAGE_CSP, Guard
from livesketch.webapp.jobs import JobRunner, QueueFullError
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.results import ResultStore
from livesketch.webapp.runs import FIT
from livesketch.webapp.services import Services

FORGED = 'javascript://evil.example"><script>alert(1)</script>'


def guarded(tmp_path: Path, monkeypatch, **settings) -> TestClient:
    """A small app behind the Guard: an upload route that reads its body, a page, a file, an echo."""
    monkeypatch.setenv("GRADIO_TEMP_DIR", str(tmp_path / "uploads"))
    app = FastAPI()

    @app.post("/gradio_api/upload")
    async def upload(request: Request) -> Response:
        return PlainTextResponse(str(len(await request.body())))

    @app.get("/")
    def page() -> Response:
        return HTMLResponse("<html><body>page</body></html>")

    @app.get("/gradio_api/file=x.svg")
    def file() -> Response:
        return Response("<svg/>", media_type="image/svg+xml", headers={"Content-Security-Policy": "default-src *"})

    @app.get("/echo")
    def echo(request: Request) -> dict:
        return {"host": request.headers.get("x-forwarded-host"), "client": request.client.host}

    app.add_middleware(Guard, config=AppConfig(prior="tiny", results_dir=tmp_path, **settings))
    return TestClient(app)


def test_bodies_over_the_cap_are_refused_declared_or_streamed(tmp_path, monkeypatch):
    client = guarded(tmp_path, monkeypatch, max_video_bytes=200_000, max_upload_bytes=50_000)
    cap = 200_000 + 1_000_000
    assert client.post("/gradio_api/upload", content=b"x" * 1000).text == "1000"
    declared = client.post("/gradio_api/upload", content=b"x" * 10, headers={"Content-Length": str(cap + 1)})
    assert declared.status_code == 413 and "limit" in declared.text and "\n" not in declared.text

    def chunks():  # no Content-Length: the body is cut off where it passes the cap
        for _ in range(cap // 100_000 + 2):
            yield b"x" * 100_000

    streamed = client.post("/gradio_api/upload", content=chunks())
    assert streamed.status_code == 413 and "limit" in streamed.text
    # every other route takes at most an SVG's worth of JSON
    assert client.post("/echo", content=b"x" * (2 * 50_000 + 1_000_001)).status_code == 413


def test_uploads_are_refused_while_the_upload_store_is_full(tmp_path, monkeypatch):
    client = guarded(tmp_path, monkeypatch, max_upload_store_bytes=5_000)
    assert client.post("/gradio_api/upload", content=b"x").status_code == 200
    (tmp_path / "uploads" / "a1").mkdir(parents=True)
    (tmp_path / "uploads" / "a1" / "old.gif").write_bytes(b"x" * 5_000)
    monkeypatch.setattr(guard, "STORE_RECOUNT_S", 0.0)  # recount now, not a second later
    full = client.post("/gradio_api/upload", content=b"x")
    assert full.status_code == 507 and "upload space is full" in full.text
    assert client.get("/").status_code == 200  # only uploads wait


def test_security_headers_on_the_page_and_gradio_files(tmp_path, monkeypatch):
    client = guarded(tmp_path, monkeypatch)
    page = client.get("/")
    assert page.headers["content-security-policy"] == PAGE_CSP and "frame-ancestors 'none'" in PAGE_CSP
    assert page.headers["x-frame-options"] == "DENY" and page.headers["x-content-type-options"] == "nosniff"
    file = client.get("/gradio_api/file=x.svg")
    assert (
        file.headers["content-security-policy"] == "default-src 'none'; style-src 'unsafe-inline'; sandbox"
    )  # replaced
    assert file.headers["x-content-type-options"] == "nosniff"
    assert (
        "content-security-policy" not in client.get("/echo").headers
        and client.get("/echo").headers["x-frame-options"] == "DENY"
    )


def test_forwarded_headers_count_only_from_trusted_proxies(tmp_path, monkeypatch):
    headers = {"X-Forwarded-Host": FORGED, "X-Forwarded-For": "203.0.113.9"}
    anyone = guarded(tmp_path, monkeypatch).get("/echo", headers=headers).json()
    assert anyone == {"host": None, "client": "testclient"}
    proxied = guarded(tmp_path, monkeypatch, trusted_proxies=("testclient",)).get("/echo", headers=headers).json()
    assert proxied == {"host": FORGED, "client": "203.0.113.9"}  # kept for the app, which checks the host itself


def fake_request(headers: dict, host: str = "198.51.100.7", session: str = "s1") -> SimpleNamespace:
    return SimpleNamespace(headers=headers, client=SimpleNamespace(host=host), session_hash=session)


def test_share_links_use_the_public_url_or_a_checked_host():
    config = AppConfig(prior="tiny", results_dir=Path("unused"))
    rid = "A" * 22
    assert (
        handlers.share_url(config, fake_request({"host": "sketch.example:8080"}), rid)
        == f"http://sketch.example:8080/a/{rid}.svg"
    )
    for bad in (
        {"host": FORGED},
        {"x-forwarded-host": FORGED, "host": "ok.example"},
        {"host": "ok.example", "x-forwarded-proto": "javascript"},
    ):
        link = handlers.share_url(config, fake_request(bad), rid)
        assert link == f"/a/{rid}.svg", bad  # relative rather than built on a forged value
    public = AppConfig(prior="tiny", results_dir=Path("unused"), public_url="https://sketch.example.org/app/")
    assert (
        handlers.share_url(public, fake_request({"host": FORGED}), rid) == f"https://sketch.example.org/app/a/{rid}.svg"
    )
    with pytest.raises(SetupError, match="public URL"):
        AppConfig(prior="tiny", results_dir=Path("unused"), public_url=FORGED)


def _services(tmp_path: Path, **settings) -> Services:
    config = AppConfig(prior="tiny", results_dir=tmp_path, device="cpu", steps=2, frames=2, size=32, **settings)
    return Services(
        config,
        JobRunner(config.queue_size, config.runs_per_visitor),
        PriorProvider(tmp_path / "cache", "cpu"),
        ResultStore(tmp_path),
    )


WRONG_INPUTS = [
    (dict(seed=1e308), f"Seed must be a whole number from 0 to {LIMITS.seed}."),
    (dict(seed=None), "Seed must be a whole number"),
    (dict(seed=float("nan")), "Seed must be a whole number"),
    (dict(seed=2.5), "Seed must be a whole number"),
    (dict(prior=None), "Pick a prior"),
    (dict(prior="/etc/passwd"), "Pick a prior"),
    (dict(svg=5), "The sketch must be the editor's SVG text"),
    (dict(svg={"a": 1}), "The sketch must be the editor's SVG text"),
    (dict(steps="500"), "Steps must be a whole number from 1 to 1000."),  # a server without a GPU: its CPU limits
    (dict(steps=10**12), "Steps must be a whole number from 1 to 1000."),
    (dict(frames=1000), "Frames must be a whole number from 2 to 24."),
    (dict(fps=float("inf")), "Frames per second must be a number from 1 to 30."),
    (dict(motion=True), "Motion vs fidelity must be a number"),
    (dict(loop="yes"), "Loop must be true or false."),
    (dict(prompt=["a"]), "The prompt must be text"),
    (dict(prompt="x" * 2001), "The prompt is 2001 characters, over the 2000 limit"),
    (dict(prior=FIT, prompt="", reference=7), "The reference video must be an uploaded file"),
    (dict(prior=FIT, prompt="", reference={"path": "/no/such/upload.gif"}), "no longer on the server"),
]


@pytest.mark.parametrize(
    "changes,message",
    WRONG_INPUTS,
    ids=[next(iter(c)) + "=" + repr(next(iter(c.values())))[:12] for c, _ in WRONG_INPUTS],
)
def test_wrong_inputs_get_one_line_page_messages(tmp_path, changes, message):
    services = _services(tmp_path)
    fields = {**RUN_FORM, "svg": one_stroke_svg(), "prior": DEFAULT_CHOICE}
    updates = list(handlers.run_page(services, RunForm(**{**fields, **changes})))
    assert len(updates) == 1 and 'data-kind="error"' in updates[0][0]
    assert html.escape(message) in updates[0][0], updates[0][0]
    assert services.runner.busy() == 0  # nothing was queued
    services.runner.shutdown()


def test_one_visitor_cannot_fill_the_queue():
    runner = JobRunner(max_waiting=8, per_visitor=2)
    release = threading.Event()
    task = lambda ctx: release.wait(10)  # noqa: E731
    mine = [runner.submit(task, owner=f"tab{i}", visitor="198.51.100.7") for i in range(2)]
    with pytest.raises(QueueFullError, match="You already have 2 run"):
        runner.submit(task, owner="tab3", visitor="198.51.100.7")  # another tab, same address
    other = runner.submit(task, owner="x", visitor="203.0.113.1")
    release.set()
    for job in [*mine, other]:
        list(job.stream())
    runner.submit(lambda ctx: None, visitor="198.51.100.7")  # finished runs free the places
    runner.shutdown()


def test_the_run_handler_counts_runs_by_client_address(tmp_path):
    services = _services(tmp_path, runs_per_visitor=1)
    release = threading.Event()
    services.runner.submit(lambda ctx: release.wait(10), visitor="203.0.113.1")  # keeps the worker busy
    form = RunForm(one_stroke_svg(), "waving", DEFAULT_CHOICE, None, 0.5, 1.0, 0.01, 0.05, 0.1, 2, 2, 8, 7, False)
    first = handlers.run_page(services, form, fake_request({}, session="tab1"))
    assert "Queued." in next(first)[0]
    second = list(handlers.run_page(services, form, fake_request({}, session="tab2")))  # same address, new session
    assert "You already have 1 run(s)" in second[0][0]
    first.close()  # the page went away; its run stays queued until the shutdown below cancels it
    release.set()
    services.runner.shutdown()


def test_svg_parses_wait_at_the_gate(tmp_path, monkeypatch):
    services = _services(tmp_path, parse_concurrency=2)
    load = services.parse_gate.workers.load  # a worker process parses; the gate hands it out
    inside, most = 0, 0
    lock = threading.Lock()

    def counting(*args, **kwargs):
        nonlocal inside, most
        with lock:
            inside += 1
            most = max(most, inside)
        time.sleep(0.05)  # long enough for the other threads to pile up at the gate
        with lock:
            inside -= 1
        return load(*args, **kwargs)

    monkeypatch.setattr(services.parse_gate.workers, "load", counting)
    svg = one_stroke_svg()
    out: list[str] = []
    threads = [threading.Thread(target=lambda: out.append(handlers.describe_editor(services, svg))) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(out) == 6 and all("1 stroke" in o for o in out)
    assert most == 2
    services.parse_gate.close()
    services.runner.shutdown()


def test_a_refused_upload_is_deleted_from_the_upload_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("GRADIO_TEMP_DIR", str(tmp_path / "uploads"))
    services = _services(tmp_path / "results", max_upload_bytes=1_000)
    big = tmp_path / "uploads" / "h" / "big.svg"
    big.parent.mkdir(parents=True)
    big.write_text("<svg xmlns='http://www.w3.org/2000/svg'>" + " " * 2_000 + "</svg>")
    _, message, box = handlers.load_upload(services, str(big))
    assert "Upload refused" in message and "limit" in message and not big.exists()
    assert box is None  # the file box no longer names the refused file
    services.runner.shutdown()


def test_start_up_clears_what_a_killed_server_left(tmp_path):
    store = ResultStore(tmp_path)
    done = store.save(livesketch.static_animation(livesketch.load_svg(one_stroke_svg()), 2))
    half_run = store.runs / "half"
    half_run.mkdir()
    (half_run / "animation.svg").write_text("<svg><path d='M 0 0 L", encoding="utf-8")
    stopped = store.runs / "stopped"
    stopped.mkdir()
    (stopped / "checkpoint.pt").write_bytes(b"state")
    legacy = store.root / ("B" * 22)  # an old-layout result cut off after its SVG
    legacy.mkdir()
    (legacy / "animation.svg").write_text("<svg><path d='M 0", encoding="utf-8")

    ResultStore(tmp_path)  # the next start-up
    assert not half_run.exists() and not legacy.exists()
    assert (stopped / "checkpoint.pt").is_file()  # a run stopped mid-way keeps its checkpoint
    assert sorted(p.name for p in store.root.iterdir()) == [done.id]


def test_an_unusable_results_folder_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(SetupError, match="cannot be used .*pass --results-dir with a writable folder"):
        ResultStore(blocker / "results")


def test_page_limits_stay_within_the_librarys():
    assert AppConfig(prior="tiny", results_dir=Path("unused")).max_frames <= LIMITS.frames
    with pytest.raises(SetupError, match="within the library's"):
        AppConfig(prior="tiny", results_dir=Path("unused"), max_frames=LIMITS.frames + 1)


def test_limits_prior_choice_and_render_size_follow_the_device(tmp_path):
    from livesketch.webapp import capacity
    from livesketch.webapp.config import DeviceLimits
    from livesketch.webapp.forms import FormError, number_fields
    from livesketch.webapp.runs import RunRequest, settings

    hub = "ali-vilab/text-to-video-ms-1.7b"
    cpu = AppConfig(prior=hub, results_dir=tmp_path, device="cpu")
    gpu = AppConfig(prior=hub, results_dir=tmp_path, device="cuda")
    assert capacity.limits(cpu) == cpu.cpu_limits
    assert capacity.limits(gpu) == DeviceLimits(gpu.max_steps, gpu.max_frames, gpu.size)
    assert (number_fields(cpu)["steps"].hi, number_fields(gpu)["steps"].hi) == (cpu.cpu_limits.steps, gpu.max_steps)
    request = RunRequest(sketch=None, prompt="x", prior=TINY, steps=10, frames=4)
    assert (settings(request, cpu).size, settings(request, gpu).size) == (cpu.cpu_limits.size, gpu.size)
    with pytest.raises(SetupError, match="within the library's"):
        AppConfig(prior="tiny", results_dir=tmp_path, cpu_limits=DeviceLimits(LIMITS.steps + 1, 8, 64))
    # a hub model needs a GPU: unavailable on the CPU server, refused in one line there
    assert "no GPU" in capacity.unavailable(cpu, hub) and capacity.unavailable(gpu, hub) is None
    assert capacity.unavailable(cpu, TINY) is None and capacity.unavailable(cpu, str(tmp_path)) is None
    form = RunForm(one_stroke_svg(), "waving", DEFAULT_CHOICE, None, 0.5, 1.0, 0.01, 0.05, 0.1, 2, 2, 8, 7, False)
    with pytest.raises(FormError, match="unavailable: this server has no GPU.*choose the toy prior"):
        form.request(cpu, sketch=None)
    assert form.request(gpu, sketch=None).prior == hub


def test_an_upload_gone_from_the_server_is_a_one_line_message(tmp_path):
    services = _services(tmp_path / "results")
    gone = tmp_path / "uploads" / "h" / "fish.svg"  # what another instance's clean-up leaves behind
    editor, message, box = handlers.load_upload(services, str(gone))
    assert "no longer on the server" in message and "\n" not in message
    assert str(tmp_path) not in message and "Errno" not in message and "fish" not in message
    services.runner.shutdown()


def test_a_reference_video_sets_the_frames_to_its_own_count(tmp_path):
    import imageio.v3 as iio

    services = _services(tmp_path / "results", max_frames=48)
    gif = tmp_path / "twelve.gif"
    iio.imwrite(
        gif,
        np.full((12, 8, 8, 3), 255, np.uint8) - np.arange(12, dtype=np.uint8)[:, None, None, None],
        duration=100,
        loop=0,
    )
    frames, message = handlers.reference_frames(services, str(gif))
    assert frames == 12 and "has 12 frames" in message
    long = tmp_path / "long.gif"
    iio.imwrite(
        long,
        np.full((60, 8, 8, 3), 255, np.uint8) - np.arange(60, dtype=np.uint8)[:, None, None, None],
        duration=100,
        loop=0,
    )
    frames, message = handlers.reference_frames(services, str(long))
    assert frames == 48 and "the most this server makes" in message
    (tmp_path / "broken.gif").write_bytes(b"GIF89a nonsense")
    _, message = handlers.reference_frames(services, str(tmp_path / "broken.gif"))
    assert "cannot be read" in message and "broken" not in message and str(tmp_path) not in message
    services.runner.shutdown()


def test_an_upload_message_names_what_was_dropped_in_the_users_words(tmp_path):
    services = _services(tmp_path / "results")
    svg = tmp_path / "drawing.svg"
    svg.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100"><style>@font-face{font-family:Zq9Secret}'
        '.a{stroke:red}</style><text>Zq9Secret</text><path class="a" d="M 10 10 L 90 90"/></svg>'
    )
    _, message, _ = handlers.load_upload(services, str(svg))
    assert "Loaded into the editor" in message
    assert "the &lt;style&gt; sheet&#x27;s @font-face rule was ignored" in message and "1 text element(s)" in message
    assert "Zq9Secret" not in message and "max_" not in message
    services.runner.shutdown()


def test_choosing_fit_keeps_the_frames_a_reference_set(tmp_path):
    import gradio as gr

    from livesketch.webapp.runs import FIT

    services = _services(tmp_path / "results")
    _, _, frames, *_ = handlers.prior_settings(services, FIT)
    assert frames == gr.skip()  # the slider keeps the reference's count
    services.runner.shutdown()
