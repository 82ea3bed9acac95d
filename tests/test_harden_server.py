"""The web server never fails to start and never lets one request stall everyone: damaged run
records and step times at start-up, an overlong run id, every file route's headers, a folder named
as an upload, trickling heads and bodies, one visitor's costly sketches against another's run.
"""

from __future__ import annotations

import html
import json
import logging
import os
import select
import socket
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from types import SimpleNamespace

import anyio
import httpx
import pytest
from fastapi import FastAPI, Request
from fastapi.responses import PlainTextResponse, StreamingResponse
from serving import RUN_FORM, TINY_RUNS, one_stroke_svg, one_torch_thread, running, uploads_in  # noqa: F401  (autouse: one torch thread)

import livesketch
from livesketch.errors import SketchError
from livesketch.webapp import handlers, sketches, tracking
from livesketch.webapp.config import TINY, AppConfig
from livesketch.webapp.forms import NOT_A_FILE, RunForm
from livesketch.webapp.guard import Guard
from livesketch.webapp.jobs import JobRunner
from livesketch.webapp.launch import uvicorn_config
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.records import DAMAGED, DAMAGED_MESSAGE, RunRecords
from livesketch.webapp.results import ResultStore
from livesketch.webapp.server import create_app
from livesketch.webapp.services import Services

LOCKED = "default-src 'none'; style-src 'unsafe-inline'; sandbox"
#: status.json contents a start-up met: too deep for json, not an object, fields of the wrong type
DAMAGED_STATUSES = {
    "deep": "[" * 100_000 + "]" * 100_000,
    "list": "[]",
    "updated": json.dumps({"state": "running", "updated": "y"}),
    "resumes": json.dumps({"state": "interrupted", "resumes": "abc"}),
    "state": json.dumps({"state": 7}),
    "nan": '{"state": "queued", "updated": NaN}',
}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _run_id(n: int) -> str:
    return f"{n:022d}"


def _services(results: Path, **settings) -> Services:
    config = AppConfig(prior=TINY, results_dir=results, **{**TINY_RUNS, "size": 32, **settings})
    runner = JobRunner(config.queue_size, config.runs_per_visitor)
    return Services(config, runner, PriorProvider(results / "cache", "cpu"), ResultStore(results))


def _form(svg: str, **changes) -> RunForm:
    return RunForm(**{**RUN_FORM, "svg": svg, **changes})


def _request(host: str, query: dict | None = None) -> SimpleNamespace:
    return SimpleNamespace(headers={}, client=SimpleNamespace(host=host), session_hash=host, query_params=query or {})


def _circles(count: int) -> str:
    """``count`` circles far larger than the drawing (viewBox 0 0 1 1): each is cut at the edge."""
    body = '<circle cx="0.5" cy="0.5" r="900000" fill="#000" stroke="#000"/>' * count
    return f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1 1">{body}</svg>'


def _damage(results: Path) -> list[str]:
    """Write one record per DAMAGED_STATUSES entry (and a damaged request of a resumable run); their ids."""
    ids = []
    for n, text in enumerate([*DAMAGED_STATUSES.values(), None]):
        folder = results / "jobs" / _run_id(n)
        folder.mkdir(parents=True)
        if text is None:  # a good status whose request is damaged: the resume must fail it, not crash
            text = json.dumps({"state": "interrupted"})
            (folder / "request.json").write_text("[" * 100_000, encoding="utf-8")
        (folder / "status.json").write_text(text, encoding="utf-8")
        ids.append(_run_id(n))
    return ids


# -- 1, 2: damaged records and step times -----------------------------------------------------------


def test_damaged_run_records_are_set_aside_once_and_shown_failed(tmp_path, caplog):
    ids = _damage(tmp_path)[: len(DAMAGED_STATUSES)]
    good = tmp_path / "jobs" / _run_id(99)
    good.mkdir()
    (good / "status.json").write_text(json.dumps({"state": "queued", "updated": 5.0}), encoding="utf-8")
    records = RunRecords(tmp_path)
    with caplog.at_level(logging.WARNING, logger="livesketch.webapp.records"):
        assert _run_id(99) in records.unfinished()  # the start-up's sort meets every record
    assert sorted(r.getMessage().split()[4] for r in caplog.records) == ids  # one line each
    for run_id in ids:
        status = records.status(run_id)
        assert status.state == "failed" and status.message == DAMAGED_MESSAGE
        assert (tmp_path / "jobs" / run_id / DAMAGED).is_file()
    assert len(caplog.records) == len(ids)  # set aside once: the next reads find a failed record


def test_a_damaged_request_fails_its_resume_instead_of_the_start_up(tmp_path):
    services = _services(tmp_path)
    run_id = _damage(tmp_path)[-1]
    try:
        assert tracking.resume_unfinished(services) == 0
        status = services.records.status(run_id)
        assert status.state == "failed" and "\n" not in status.message
    finally:
        services.runner.shutdown()


@pytest.mark.parametrize(
    "text",
    ["[1, 2, 3]", '{"tiny@32": "ab"}', '{"tiny@32": [1]}', '{"tiny@32": [NaN, 1]}', "[" * 100_000],
    ids=["list", "text", "short", "nan", "deep"],
)
def test_damaged_step_times_are_ignored_in_one_line_and_the_run_is_recorded(tmp_path, caplog, text):
    (tmp_path / "step_times.json").write_text(text, encoding="utf-8")
    with caplog.at_level(logging.WARNING):
        services = _services(tmp_path)
    assert ["step times" in r.getMessage() for r in caplog.records] == [True]
    run_id = RunRecords.new_id()
    services.records.create(run_id, {"prior": TINY, "frames": 2})
    finished = SimpleNamespace(info={"timings_ms": {"per_step": [30.0, 10.0, 10.0]}})
    job = services.runner.submit(lambda ctx: finished, owner=run_id)
    follower = threading.Thread(target=tracking.follow, args=(services, run_id, job))
    try:
        follower.start()
        follower.join(timeout=30)
        assert not follower.is_alive()
        assert services.records.status(run_id).state == "done"  # the page hears of the end
        table = json.loads((tmp_path / "step_times.json").read_text(encoding="utf-8"))
        assert table["tiny@32"] == [pytest.approx(0.005), 2.0]  # written anew, with this run's steps
        assert not [r for r in caplog.records if r.levelno >= logging.ERROR]
    finally:
        services.runner.shutdown()


def test_the_follower_outlives_an_event_it_cannot_record(tmp_path):
    services = _services(tmp_path)
    run_id = RunRecords.new_id()
    services.records.create(run_id, {"prior": TINY, "frames": 2})

    def broken_svg():
        raise ValueError("not drawable")

    def task(ctx):  # a preview that cannot be written, then step times that cannot be measured
        ctx.progress(SimpleNamespace(animation=SimpleNamespace(to_svg=broken_svg), step=1, total=2, eta_s=None))
        return SimpleNamespace(info={"timings_ms": {"per_step": ["x", "y"]}})

    job = services.runner.submit(task, owner=run_id)
    follower = threading.Thread(target=tracking.follow, args=(services, run_id, job))
    try:
        follower.start()
        follower.join(timeout=30)
        assert not follower.is_alive() and services.records.status(run_id).state == "done"
    finally:
        services.runner.shutdown()


# -- the served app: start-up, 3 (overlong id, file routes), 4 (a folder as an upload) -------------


@contextmanager
def served(results: Path, **settings):
    """The app as launch.main serves it (uvicorn_config: the head deadline), logs to the root logger."""
    import uvicorn

    with uploads_in(results):
        config = AppConfig(prior=TINY, results_dir=results, port=_free_port(), **{**TINY_RUNS, **settings})
        app, services = create_app(config)
        server = uvicorn.Server(uvicorn_config(app, config, log_level="warning", log_config=None))
        with running(server, services, 60):
            yield f"http://127.0.0.1:{config.port}", app, services


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The app started on a results folder holding damaged records (a measured step time is there,
    so the start-up need not time the tiny prior)."""
    results = tmp_path_factory.mktemp("harden") / "results"
    ids = _damage(results)
    (results / "step_times.json").write_text(json.dumps({"tiny@64": [0.01, 3.0]}), encoding="utf-8")
    with served(results, request_timeout_s=3) as (url, app, services):
        yield SimpleNamespace(url=url, app=app, services=services, damaged=ids)


def _raw(url: str, head: bytes) -> bytes:
    """The response to ``head`` sent in one piece (httpx refuses URLs over 64 KiB)."""
    host, port = url.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port)), timeout=30) as sock:
        sock.sendall(head)
        data = b""
        while chunk := sock.recv(65536):
            data += chunk
    return data


def test_the_server_starts_on_damaged_records_and_fails_them(server):
    for run_id in server.damaged:
        assert server.services.records.status(run_id).state == "failed"


def test_an_overlong_run_id_is_answered_as_an_unknown_run(server, caplog):
    with caplog.at_level(logging.WARNING):
        page = _raw(server.url, b"GET /?run=" + b"A" * 100_000 + b" HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        long_host = _raw(server.url, b"GET / HTTP/1.1\r\nHost: " + b"h" * 70_000 + b"\r\nConnection: close\r\n\r\n")
    assert page.startswith(b"HTTP/1.1 200 "), page[:200]
    assert long_host.startswith(b"HTTP/1.1 431 ") and long_host.count(b"\n") == 10  # one line after the headers
    assert not [r for r in caplog.records if r.exc_info or "Exception" in r.getMessage()]
    # what the page's load event then sees: the value emptied, read as no run
    (progress, *_), *_ = list(handlers.reattach(server.services, _request("198.51.100.7", {"run": ""})))
    assert "There is no run with this id" in progress


def test_the_query_a_long_run_id_leaves_for_the_app(tmp_path, monkeypatch):
    from fastapi.testclient import TestClient

    monkeypatch.setenv("GRADIO_TEMP_DIR", str(tmp_path / "uploads"))
    app = FastAPI()

    @app.get("/echo")
    def echo(request: Request) -> dict:
        return dict(request.query_params)

    app.add_middleware(Guard, config=AppConfig(prior=TINY, results_dir=tmp_path))
    client = TestClient(app)
    assert client.get("/echo", params={"run": "A" * 22}).json() == {"run": "A" * 22}
    assert client.get("/echo", params={"run": "A" * 60_000, "x": "1"}).json() == {"run": "", "x": ""}


def test_every_file_route_gets_the_locked_down_headers(server):
    svg = b'<svg xmlns="http://www.w3.org/2000/svg"><script>alert(1)</script></svg>'
    (path,) = httpx.post(f"{server.url}/gradio_api/upload", files={"files": ("x.svg", svg, "image/svg+xml")}).json()
    served_ok = 0
    for route in ("/gradio_api/file=", "/gradio_api/file/", "/gradio_api/file//", "//gradio_api/file="):
        r = httpx.get(server.url + route + path)
        assert r.status_code in (200, 403, 404), (route, r.status_code)
        if r.status_code == 200:
            served_ok += 1
            assert r.content == svg and r.headers["content-security-policy"] == LOCKED, route
            assert r.headers["x-content-type-options"] == "nosniff"
    assert served_ok >= 2  # file= and the old file/ route (double slash) both serve it


def _call_run(url: str, data: list) -> str:
    """The Run event through Gradio's REST API: the final progress line."""
    event = httpx.post(f"{url}/gradio_api/call/run", json={"data": data}).json()["event_id"]
    last = None
    with httpx.stream("GET", f"{url}/gradio_api/call/run/{event}", timeout=60) as stream:
        for line in stream.iter_lines():
            if line.startswith("data: "):
                last = line[len("data: ") :]
    return json.loads(last)[0]


def _png() -> bytes:
    """A 4 x 4 PNG: the folder holding it would pass for a reference of PNG frames."""
    import io

    from PIL import Image

    out = io.BytesIO()
    Image.new("RGB", (4, 4), "white").save(out, format="PNG")
    return out.getvalue()


def test_a_folder_under_the_uploads_is_refused_as_a_reference_and_never_kept(server):
    (path,) = httpx.post(f"{server.url}/gradio_api/upload", files={"files": ("f.png", _png(), "image/png")}).json()
    folder = str(Path(path).parent)
    reference = {"path": folder, "meta": {"_type": "gradio.FileData"}}
    data = [one_stroke_svg(), "", "fit", reference, 0.5, 1.0, 0.01, 0.05, 0.1, 2, 2, 8, 1, False, "sketch"]
    progress = _call_run(server.url, data)
    assert 'data-kind="error"' in progress and html.escape(NOT_A_FILE) in progress, progress
    blocks = next(r.app.get_blocks() for r in server.app.routes if hasattr(getattr(r, "app", None), "get_blocks"))
    assert not any(folder in files for files in blocks.temp_file_sets)  # Gradio's clean-up would stop there
    assert Path(folder).is_dir()
    # the reference box and the SVG upload refuse it too, in one line, and delete nothing
    _, note = handlers.reference_frames(server.services, folder, _request("198.51.100.7"))
    _, message, box = handlers.load_upload(server.services, folder, _request("198.51.100.7"))
    assert "cannot be read" in note and "no longer on the server" in message and Path(path).is_file()
    assert box is None  # the file box is emptied


def test_a_fifo_named_as_an_upload_is_refused_without_a_hang(tmp_path, monkeypatch):
    monkeypatch.setenv("GRADIO_TEMP_DIR", str(tmp_path / "uploads"))
    services = _services(tmp_path / "results")
    fifo = tmp_path / "uploads" / "f" / "x.svg"
    fifo.parent.mkdir(parents=True)
    os.mkfifo(fifo)
    answers: list[tuple] = []
    calls = [
        lambda: handlers.load_upload(services, str(fifo), _request("198.51.100.7")),
        lambda: handlers.reference_frames(services, str(fifo), _request("198.51.100.7")),
    ]
    threads = [threading.Thread(target=lambda c=c: answers.append(c()), daemon=True) for c in calls]
    try:
        for t in threads:
            t.start()
            t.join(timeout=30)
        assert len(answers) == 2, "a FIFO was opened"
        assert "no longer on the server" in answers[0][1] and "cannot be read" in answers[1][1]
        with pytest.raises(livesketch.LiveSketchError, match="must be an uploaded file"):
            _form(one_stroke_svg(), prior="fit", reference=str(fifo)).reference_path(services.config)
    finally:
        try:  # a reader blocked in the FIFO (the failure above) gets its end of file
            os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass
        services.runner.shutdown()


# -- 5: trickling heads and bodies ------------------------------------------------------------------


@contextmanager
def small_server(tmp_path: Path, timeout_s: float):
    """A small app behind the Guard, served with launch's uvicorn settings and a short deadline."""
    import uvicorn

    app = FastAPI()

    @app.post("/gradio_api/upload")
    async def upload(request: Request) -> PlainTextResponse:
        return PlainTextResponse(str(len(await request.body())))

    @app.get("/stream")
    def stream() -> StreamingResponse:  # an event stream lasting longer than the deadline
        async def events():
            for i in range(4):
                yield f"data: {i}\n\n"
                await anyio.sleep(timeout_s)

        return StreamingResponse(events(), media_type="text/event-stream")

    config = AppConfig(prior=TINY, results_dir=tmp_path, port=_free_port(), request_timeout_s=timeout_s)
    app.add_middleware(Guard, config=config)
    server = uvicorn.Server(uvicorn_config(app, config, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        assert time.monotonic() < deadline and thread.is_alive(), "the server did not start"
        time.sleep(0.02)
    try:
        yield config.port
    finally:
        server.should_exit = True
        thread.join(timeout=10)


def _trickle(port: int, clients: dict[str, tuple[bytes, bytes]], limit_s: float = 30) -> dict[str, bytes | None]:
    """Open one connection per client, send its first bytes, then one drip byte every 0.2 s while
    it stays open; what each received before the server closed it (None: still open at ``limit_s``)."""
    socks = {}
    for name, (first, _) in clients.items():
        socks[name] = socket.create_connection(("127.0.0.1", port))
        socks[name].sendall(first)
    got: dict[str, bytes | None] = {name: b"" for name in clients}
    open_ = set(clients)
    deadline = time.monotonic() + limit_s
    try:
        while open_ and time.monotonic() < deadline:
            readable, _, _ = select.select([socks[n] for n in open_], [], [], 0.2)
            for name in [n for n in open_ if socks[n] in readable]:
                try:
                    chunk = socks[name].recv(65536)
                except ConnectionResetError:
                    chunk = b""
                got[name] += chunk
                if not chunk:
                    open_.discard(name)
            for name in sorted(open_):
                drip = clients[name][1]
                try:
                    if drip:
                        socks[name].sendall(drip)
                except OSError:
                    open_.discard(name)
        return {name: (None if name in open_ else got[name]) for name in clients}
    finally:
        for sock in socks.values():
            sock.close()


def test_trickling_heads_and_bodies_are_cut_off(tmp_path, monkeypatch):
    monkeypatch.setenv("GRADIO_TEMP_DIR", str(tmp_path / "uploads"))
    with small_server(tmp_path, timeout_s=1.0) as port:
        heard = _trickle(
            port,
            {
                "silent": (b"", b""),
                "head": (b"GET /stream HTTP/1.1\r\nHost: x\r\n", b"X"),
                "body": (b"POST /gradio_api/upload HTTP/1.1\r\nHost: x\r\nContent-Length: 1000000\r\n\r\n", b"x"),
            },
        )
        assert heard["silent"] == b"" and heard["head"] == b""  # closed, nothing answered
        assert heard["body"] is not None and heard["body"].startswith(b"HTTP/1.1 408 "), heard["body"]
        # a request sent at once, and an event stream outlasting the deadline, are untouched
        assert httpx.post(f"http://127.0.0.1:{port}/gradio_api/upload", content=b"x" * 5000).text == "5000"
        events = httpx.get(f"http://127.0.0.1:{port}/stream", timeout=30).text
        assert events.count("data:") == 4


def test_the_server_is_run_with_the_head_deadline(tmp_path):
    from uvicorn.protocols.http.h11_impl import H11Protocol

    config = AppConfig(prior=TINY, results_dir=tmp_path, request_timeout_s=7)
    uv = uvicorn_config(FastAPI(), config)
    assert issubclass(uv.http, H11Protocol) and uv.http is not H11Protocol


# -- 6: costly sketches: the parse budget and each visitor's own line -------------------------------


def test_the_parse_budget_refuses_a_costly_file_in_one_line():
    with pytest.raises(SketchError, match=r"takes more than 0.4 s to read; simplify") as cut:
        livesketch.load_svg(_circles(300), time_budget_s=0.4)  # walked at once, its edge cut is the cost
    with pytest.raises(SketchError, match=r"takes more than 0.05 s to read") as walked:
        livesketch.load_svg(_circles(4000), clip_edge=False, time_budget_s=0.05)  # the walk alone
    assert "\n" not in str(cut.value) + str(walked.value)
    assert livesketch.load_svg(one_stroke_svg(), time_budget_s=30).num_strokes == 1


def test_the_run_form_parses_within_the_servers_budget(tmp_path):
    services = _services(tmp_path, parse_budget_s=0.3)
    try:
        updates = list(handlers.run_page(services, _form(_circles(2000)), _request("203.0.113.5")))
        assert len(updates) == 1 and "takes more than 0.3 s to read" in updates[0][0]
        assert services.runner.busy() == 0
    finally:
        services.runner.shutdown()


def test_a_visitor_whose_share_is_full_costs_no_parse(tmp_path, monkeypatch):
    services = _services(tmp_path, runs_per_visitor=1)
    release = threading.Event()
    services.runner.submit(lambda ctx: release.wait(30), visitor="198.51.100.66")  # its one run
    parses = []
    monkeypatch.setattr(services.parse_gate.workers, "load", lambda *a, **k: parses.append(1))
    try:
        updates = list(handlers.run_page(services, _form(_circles(19_900)), _request("198.51.100.66")))
        assert "You already have 1 run(s)" in updates[0][0] and parses == []
    finally:
        release.set()
        services.runner.shutdown()


def test_parses_run_in_a_worker_process_not_the_servers(tmp_path, monkeypatch):
    services = _services(tmp_path)

    def in_the_server(*args, **kwargs):
        raise AssertionError("the server's own process parsed an SVG")

    monkeypatch.setattr(sketches.livesketch, "load_svg", in_the_server)
    path = tmp_path / "one.svg"
    path.write_text(one_stroke_svg(), encoding="utf-8")
    try:
        payload, message, _ = handlers.load_upload(services, str(path), _request("203.0.113.5"))
        assert json.loads(payload)["strokes"] and "Loaded into the editor." in message
        assert "1 stroke" in handlers.describe_editor(services, one_stroke_svg(), _request("203.0.113.5"))
        refused = list(handlers.run_page(services, _form("<svg"), _request("203.0.113.5")))[0][0]
        assert "not well-formed XML" in refused  # the worker's one-line refusal, passed on
    finally:
        services.parse_gate.close()
        services.runner.shutdown()


def _one_long_path(segments: int) -> str:
    """One path element of ``segments`` cubic segments: the loader's budget is checked between
    elements, so reading this one element is a single stretch the loader cannot cut short."""
    d = "M0 0 " + "c1 2 3 4 5 6 " * segments
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><path d="{d}" fill="none" stroke="#000"/></svg>'
    )


def test_a_worker_past_its_budget_is_stopped_and_replaced(monkeypatch):
    from livesketch.webapp import parsing

    gate = parsing.ParseGate(1, wait_s=30)
    try:
        with gate.slot("198.51.100.7") as load:
            assert load(one_stroke_svg(), max_bytes=5_000_000, time_budget_s=30).num_strokes == 1
        first = gate.workers._workers[0]._process
        monkeypatch.setattr(parsing, "GRACE_S", 0.0)
        with pytest.raises(SketchError, match=r"^the SVG takes more than 0.01 s to read; simplify") as cut:
            with gate.slot("198.51.100.7") as load:
                load(_one_long_path(40_000), max_bytes=5_000_000, time_budget_s=0.01)
        assert "\n" not in str(cut.value)
        assert first.poll() is not None, "the overrunning worker still runs"
        with gate.slot("198.51.100.7") as load:  # a fresh worker takes the next file
            assert load(one_stroke_svg(), max_bytes=5_000_000, time_budget_s=30).num_strokes == 1
        assert gate.workers._workers[0]._process.pid != first.pid
    finally:
        gate.close()


def test_a_file_past_a_workers_memory_is_refused_in_one_line(monkeypatch):
    from livesketch.webapp import parsing

    monkeypatch.setattr(parsing, "WORKER_MEMORY_BYTES", 8 << 20)  # read when a worker starts
    gate = parsing.ParseGate(1, wait_s=30)
    try:
        with pytest.raises(SketchError, match="needs more memory to read than this server gives one file"):
            with gate.slot("198.51.100.7") as load:
                load(_one_long_path(200_000), max_bytes=5_000_000, time_budget_s=60)
        monkeypatch.setattr(parsing, "WORKER_MEMORY_BYTES", 1 << 30)
        gate.workers._workers[0].stop()  # the next worker starts with the server's cap
        with gate.slot("198.51.100.7") as load:
            assert load(one_stroke_svg(), max_bytes=5_000_000, time_budget_s=30).num_strokes == 1
    finally:
        gate.close()


def test_one_visitors_heavy_parses_wait_in_their_own_line_not_in_anothers_way(tmp_path):
    """Six Run requests of 19,900 huge circles (1.3 MB, inside every cap: minutes of edge cutting)
    from one visitor: two are read in its line, four turned away, and another visitor's run is
    queued while they are still being read."""
    from livesketch.webapp import parsing

    services = _services(tmp_path, parse_concurrency=2, parse_budget_s=120)
    heavy = _circles(19_900)
    outcomes: list[str] = []

    def submit(svg: str, host: str) -> None:
        outcomes.append(list(handlers.run_page(services, _form(svg), _request(host)))[0][0])

    attacker = [threading.Thread(target=submit, args=(heavy, "198.51.100.66"), daemon=True) for _ in range(6)]
    try:
        services.parse_gate.workers.warm()
        for t in attacker:
            t.start()
        deadline = time.monotonic() + 60
        while len(outcomes) < 4 and time.monotonic() < deadline:  # one parses, one waits, four are turned away
            time.sleep(0.02)
        assert len(outcomes) == 4 and all("faster than they can be read" in o for o in outcomes), outcomes
        first = handlers.run_page(services, _form(one_stroke_svg()), _request("203.0.113.5"))
        assert "Queued." in next(first)[0]
        assert len(outcomes) == 4, "the heavy files were read before the other visitor's run was queued"
        first.close()
    finally:
        services.parse_gate.close()  # the heavy parses end here, refused
        for t in attacker:
            t.join(timeout=30)
        services.runner.stop()  # the queued run need not go on
        services.runner.shutdown()
    assert len(outcomes) == 6 and all(parsing.STOPPING in o for o in outcomes[4:]), outcomes
