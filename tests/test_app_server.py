"""The web app without a browser: share route, results store, job layer, prior failure, app.py flags.

The 20-run memory test drives the page's own Run handler (run_page) through the job layer with the
tiny prior, as the server does, but in-process.
"""

from __future__ import annotations

import gc
import importlib.util
import json
import re
import threading
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from fastapi import FastAPI
from fastapi.testclient import TestClient
from lxml import etree

import livesketch
from livesketch.errors import AnimationError
from livesketch.sketch import FILL_RULES, LINECAPS, LINEJOINS
from livesketch.svg.viewbox import parse_preserve_aspect_ratio
from livesketch.webapp import views
from livesketch.webapp.config import TINY, TOY, AppConfig
from livesketch.webapp.forms import DEFAULT_CHOICE, RunForm
from livesketch.webapp.handlers import cancel_run, page_state, prior_banner, prior_settings, run_page, watch_run
from livesketch.webapp.jobs import JobRunner, QueueFullError
from livesketch.webapp.priors import PriorProvider, watch_download
from livesketch.webapp.results import ResultStore
from livesketch.webapp.runs import FIT
from livesketch.webapp.services import Services
from livesketch.webapp.share import STEM, share_router
from livesketch.webapp.sketches import editor_payload, read_upload

SVG_NS = "{http://www.w3.org/2000/svg}"
HOSTILE_SVG = """\
<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="100" height="100"
  onload="window.__pwned = 1">
  <script>window.__pwned = 2</script>
  <style>@import url(http://127.0.0.1:9/EVILMARKER.css); path { stroke: url(http://127.0.0.1:9/x) }</style>
  <path id="EVILMARKER" d="M 10 10 C 20 20 30 30 40 40" stroke="black" onclick="window.__pwned = 3"/>
  <foreignObject width="50" height="50"><div xmlns="http://www.w3.org/1999/xhtml">\
<img src="x" onerror="window.__pwned = 4"/></div></foreignObject>
  <use href="http://127.0.0.1:9/EVILMARKER.svg#p" xlink:href="http://127.0.0.1:9/EVILMARKER.svg#p"/>
  <image href="http://127.0.0.1:9/EVILMARKER.png" width="10" height="10"/>
  <a href="javascript:window.__pwned = 5"><path d="M 60 60 L 90 90" stroke="red" stroke-width="2"/></a>
  <path d="M 10 90 L 50 60">\
<animate attributeName="href" to="javascript:window.__pwned = 6" begin="0s" onbegin="window.__pwned = 7"/></path>
</svg>"""
HOSTILE_WORDS = (
    "script",
    "foreignobject",
    "onload",
    "onclick",
    "onerror",
    "onbegin",
    "javascript",
    "evilmarker",
    "href",
    "@import",
    "url(",
)


@pytest.fixture(autouse=True)
def one_thread():
    """Two cores shared by five test runs: one torch thread avoids oversubscription stalls."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def two_strokes() -> livesketch.Sketch:
    return livesketch.Sketch.from_strokes(
        [
            np.array([[20, 20], [60, 30], [90, 70], [120, 110]], float),
            np.array([[140, 30], [170, 60], [200, 90], [230, 120]], float),
        ]
    )


def test_share_route_serves_locked_down_svg_and_404s(tmp_path):
    store = ResultStore(tmp_path)
    stored = store.save(livesketch.static_animation(two_strokes(), 3))
    assert len(stored.id) == 22 and all(path.is_file() for path in stored.downloads())
    assert sorted(p.name for p in stored.directory.iterdir()) == [
        "animation.gif",
        "animation.json",
        "animation.lottie",
        "animation.mp4",
        "animation.svg",
        "animation_css.svg",
        "frames",
        "frames.zip",
        "motion.svg",
        "onion.svg",
    ]
    assert (stored.directory / "animation.lottie").read_bytes()[:2] == b"PK"
    assert [p.name for p in stored.downloads()][:3] == ["animation.svg", "animation_css.svg", "animation.json"]
    with zipfile.ZipFile(stored.directory / "frames.zip") as zf:
        assert sorted(zf.namelist()) == ["frames/frame_000.svg", "frames/frame_001.svg", "frames/frame_002.svg"]

    app = FastAPI()
    # A fresh store on the same folder: results survive a restart of the server.
    app.include_router(share_router(ResultStore(tmp_path)))
    client = TestClient(app)
    r = client.get(f"/a/{stored.id}.svg")
    assert r.status_code == 200
    assert r.headers["content-type"] == "image/svg+xml"
    assert r.headers["x-content-type-options"] == "nosniff"
    assert r.headers["content-security-policy"] == "default-src 'none'; style-src 'unsafe-inline'"
    assert etree.fromstring(r.content).tag == f"{SVG_NS}svg"
    assert r.content == stored.svg.read_bytes()

    unknown = "A" * 22
    for path in (
        f"/a/{unknown}.svg",
        f"/a/{stored.id}.png",
        f"/a/{stored.id}",
        "/a/..%2F..%2Fetc%2Fpasswd.svg",
        f"/a/{stored.id[:-1]}.svg",
        "/a/.svg",
    ):
        assert client.get(path).status_code == 404, path


def test_ids_are_random_and_unguessable(tmp_path):
    store = ResultStore(tmp_path)
    anim = livesketch.static_animation(two_strokes(), 2)
    ids = {store.save(anim).id for _ in range(3)}
    assert len(ids) == 3
    assert all(store.file(i) is not None for i in ids)
    assert store.file("../../etc/passwd") is None


def test_hostile_upload_reaches_the_editor_as_numbers_only(tmp_path):
    path = tmp_path / "hostile.svg"
    path.write_text(HOSTILE_SVG, encoding="utf-8")
    sketch = read_upload(path, max_bytes=100_000)
    assert sketch.num_strokes >= 1
    payload = editor_payload(sketch)
    assert not any(word in payload.lower() for word in HOSTILE_WORDS)
    data = json.loads(payload)

    def strings(value):
        if isinstance(value, str):
            yield value
        elif isinstance(value, dict):
            for v in value.values():
                yield from strings(v)
        elif isinstance(value, list):
            for v in value:
                yield from strings(v)

    # keys aside, nothing but numbers, booleans and null, and strings of the project's own making:
    # the viewBox alignment (one of a fixed set of keywords), the file-name stem (a-z, 0-9, -) and
    # the strokes' caps, joins and fill rules (SVG's keywords)
    texts = list(strings(data))
    assert texts[:2] == [data["document"]["align"], data["name"]]
    assert set(texts[2:]) <= {*LINECAPS, *LINEJOINS, *FILL_RULES}
    assert data["document"]["align"] == parse_preserve_aspect_ratio(data["document"]["align"]) and STEM.fullmatch(
        data["name"]
    )
    assert {"points", "closed", "width", "color", "opacity", "fill", "fill_opacity"} <= set(data["strokes"][0])


def test_oversized_upload_is_refused_before_parsing(tmp_path):
    path = tmp_path / "big.svg"
    path.write_text(
        "<svg xmlns='http://www.w3.org/2000/svg'>" + "<!-- padding -->" * 10_000 + "</svg>", encoding="utf-8"
    )
    with pytest.raises(livesketch.SketchError, match="over the 0.1 MB limit"):
        read_upload(path, max_bytes=100_000)


def test_queue_full_message_and_a_failing_job_frees_the_slot():
    runner = JobRunner(max_waiting=1)
    release = threading.Event()
    started = threading.Event()

    def blocking(ctx):
        started.set()
        release.wait(10)
        return livesketch.static_animation(two_strokes(), 2)

    first = runner.submit(blocking, owner="a")
    assert started.wait(5)
    second = runner.submit(lambda ctx: (_ for _ in ()).throw(AnimationError("the run broke; try again")), owner="b")
    with pytest.raises(QueueFullError, match="queue is full"):
        runner.submit(blocking, owner="c")
    assert second.position == 1
    release.set()
    assert [e.kind for e in first.stream()][-1] == "done"
    final = list(second.stream())[-1]
    assert (final.kind, final.message) == ("failed", "the run broke; try again")

    def crash(ctx):
        raise RuntimeError("internal detail")

    final = list(runner.submit(crash).stream())[-1]
    assert final.kind == "failed" and "internal detail" not in final.message and "unexpectedly" in final.message
    after = list(runner.submit(lambda ctx: livesketch.static_animation(two_strokes(), 2)).stream())
    assert after[-1].kind == "done"  # the slot was freed by both failures
    assert runner.busy() == 0
    runner.shutdown()


def test_cancel_by_owner_stops_a_waiting_and_a_running_job():
    runner = JobRunner(max_waiting=4)
    started = threading.Event()

    def until_cancelled(ctx):
        started.set()
        ctx.cancel.wait(10)
        anim = livesketch.static_animation(two_strokes(), 2)
        anim.info["cancelled"] = ctx.cancel.is_set()
        return anim

    running = runner.submit(until_cancelled, owner="me")
    waiting = runner.submit(until_cancelled, owner="me")
    other = runner.submit(lambda ctx: livesketch.static_animation(two_strokes(), 2), owner="you")
    assert started.wait(5)
    assert runner.cancel("me")
    assert list(running.stream())[-1].kind == "cancelled"
    assert list(waiting.stream())[-1].kind == "cancelled"
    assert list(other.stream())[-1].kind == "done"
    runner.shutdown()


def test_a_cancelled_running_job_is_announced_before_its_task_returns():
    runner = JobRunner(max_waiting=2)
    started, release = threading.Event(), threading.Event()

    def slow_to_stop(ctx):  # e.g. a step, a checkpoint and the outputs still to write
        started.set()
        release.wait(10)
        return livesketch.static_animation(two_strokes(), 2)

    job = runner.submit(slow_to_stop, owner="me")
    assert started.wait(5)
    runner.cancel("me")
    assert [e.kind for e in job.stream()] == ["cancelled"]  # the page hears it now
    assert runner.busy() == 1  # the device is still busy until the task returns
    release.set()
    deadline = time.monotonic() + 10
    while runner.busy() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert runner.busy() == 0 and job.events.empty()  # the task's own final event was not sent twice
    runner.shutdown()


def _services(tmp_path: Path, prior: str, **overrides) -> Services:
    config = AppConfig(
        prior=prior, results_dir=tmp_path, steps=2, frames=2, size=32, preview_every=1, device="cpu", **overrides
    )
    return Services(
        config,
        JobRunner(config.queue_size),
        PriorProvider(config.results_dir / "cache", "cpu"),
        ResultStore(config.results_dir),
    )


def _form(sketch_svg: str, services: Services, **changes) -> RunForm:
    c = services.config
    form = RunForm(
        sketch_svg,
        "a thing waving",
        DEFAULT_CHOICE,
        None,
        0.5,
        1.0,
        0.01,
        0.05,
        0.1,
        c.steps,
        c.frames,
        c.fps,
        7,
        False,
    )
    for name, value in changes.items():
        setattr(form, name, value)
    return form


def test_unavailable_prior_is_explained_and_the_page_keeps_working(tmp_path):
    services = _services(tmp_path, prior=str(tmp_path / "no-such-prior"))
    svg = livesketch.static_animation(two_strokes(), 1).frame_svg(0)
    updates = list(run_page(services, _form(svg, services)))
    progress, banner = updates[-1][0], updates[-1][6]
    assert "does not exist" in progress and 'data-kind="error"' in progress
    assert "could not be loaded" in banner and "toy prior" in banner and "reference video" in banner
    assert page_state(services)[1] == TOY  # the page preselects the prior that works offline
    assert prior_banner(services) == banner
    # choosing the toy prior shows its vocabulary and applies its recommended settings
    from livesketch.prior.recommended import recommended

    shown, steps, frames, _, translation, rotation, scale, shear = prior_settings(services, TOY)
    assert shown["visible"] is True
    own = recommended(TOY)["animate"]
    assert (steps, frames, translation) == (own["steps"], own["frames"], own["translation"])
    shown, steps, frames, _, *weights = prior_settings(services, DEFAULT_CHOICE)
    assert shown["visible"] is False and (steps, frames) == (services.config.steps, services.config.frames)
    assert weights == [1.0, 0.01, 0.05, 0.1]  # the paper's weights come back when the toy prior is left
    assert services.runner.busy() == 0
    services.runner.shutdown()


def test_fit_to_a_reference_video_needs_no_prior(tmp_path):
    services = _services(tmp_path, prior=str(tmp_path / "no-such-prior"))
    sketch = two_strokes()
    frames = np.stack([sketch.points + [3.0 * k, 0.0] for k in range(4)])
    reference = livesketch.Animation(sketch, frames).write_gif(tmp_path / "reference.gif", size=32)
    svg = livesketch.static_animation(sketch, 1).frame_svg(0)
    updates = list(run_page(services, _form(svg, services, prompt="", prior=FIT)))  # fit needs no prompt
    assert "needs a reference video" in updates[-1][0]
    updates = list(run_page(services, _form(svg, services, prompt="", prior=FIT, reference=str(reference))))
    assert updates[-1][4].startswith("/a/"), updates[-1][0]
    assert services.priors.failure(services.config.prior) is None  # no prior was touched
    services.runner.shutdown()


def test_leaving_the_page_keeps_the_run_another_page_reattaches_and_cancel_keeps_a_partial_result(tmp_path):
    services = _services(tmp_path, prior=TINY)
    svg = livesketch.static_animation(two_strokes(), 1).frame_svg(0)
    updates = run_page(services, _form(svg, services, steps=1000))  # far more steps than the test waits for
    run_id = ""
    for update in updates:
        run_id = update[8] if isinstance(update[8], str) and update[8] else run_id
        if re.search(r'<progress max="\d+" value="[1-9]', str(update[0])):  # a step done (the bar shows from 0)
            break
    updates.close()  # what Gradio does with the generator of a page that went away
    time.sleep(0.5)
    assert services.runner.busy() == 1  # the run goes on without its page
    assert services.records.request(run_id)["svg"] == svg  # the record keeps what was asked

    again = watch_run(services, run_id, poll_s=0.05)  # a reloaded page, knowing only the id
    first = next(again)
    assert "<progress" in first[0] and "busy" in first[9]["value"]  # Run says why it is disabled
    assert any('<img alt="preview' in str(u[1]) for u in [first, next(again)])
    cancel_run(services, "A" * 22)  # an unknown id cancels nothing
    assert services.runner.busy() == 1
    cancel_run(services, run_id)
    final = list(again)[-1]
    status = services.records.status(run_id)
    assert status.state == "cancelled" and status.partial and 0 < status.step < 1000
    assert f"cancelled at step {status.step} of 1000" in final[0] and "partial" in final[0]
    assert final[4].startswith("/a/") and services.store.get(final[4][3:-4]) is not None  # downloadable and shared
    assert final[9]["interactive"] is True
    assert services.runner.busy() == 0
    services.runner.shutdown()


def test_a_restarted_server_resumes_an_unfinished_run_from_its_checkpoint(tmp_path):
    # the server is stopped mid-run (as by SIGTERM): the run keeps its checkpoint and its record
    services = _services(tmp_path, prior=TINY, checkpoint_every=2)
    svg = livesketch.static_animation(two_strokes(), 1).frame_svg(0)
    updates = run_page(services, _form(svg, services, steps=400))
    run_id = next(updates)[8]
    deadline = time.monotonic() + 60
    while (services.records.status(run_id).step or 0) < 4:
        assert time.monotonic() < deadline
        time.sleep(0.05)
    updates.close()
    services.runner.stop()
    services.runner.shutdown()
    deadline = time.monotonic() + 10
    while services.records.status(run_id).state != "interrupted":
        assert time.monotonic() < deadline, services.records.status(run_id)
        time.sleep(0.05)
    assert (services.store.runs / run_id / "checkpoint.pt").is_file()

    restarted = _services(tmp_path, prior=TINY, checkpoint_every=2)
    from livesketch.webapp.tracking import resume_unfinished

    # the request's steps are the record's: make the rest short by editing what was asked
    data = restarted.records.request(run_id)
    data["steps"] = 12
    (restarted.records.root / run_id / "request.json").write_text(json.dumps(data))
    assert resume_unfinished(restarted) == 1
    final = list(watch_run(restarted, run_id, poll_s=0.05))[-1]
    status = restarted.records.status(run_id)
    assert status.state == "done" and status.resumed_from >= 4, status
    assert f"resumed from step {status.resumed_from}" in final[0] and final[4].startswith("/a/")
    restarted.runner.shutdown()


def test_download_progress_is_reported_as_the_cache_grows(tmp_path):
    folder = tmp_path / "models--org--model"
    messages: list[str] = []
    stop = threading.Event()
    watcher = threading.Thread(target=watch_download, args=(folder, messages.append, stop, 0.02))
    watcher.start()
    time.sleep(0.1)
    assert messages == []  # nothing arrived, nothing said
    (folder / "blobs").mkdir(parents=True)
    (folder / "blobs" / "a.incomplete").write_bytes(b"x" * 30_000_000)
    deadline = time.monotonic() + 5
    # the watcher may see the file half-written and report the growth in steps: wait for the end
    while not (messages and "0.03 GB so far" in messages[-1]) and time.monotonic() < deadline:
        time.sleep(0.02)
    stop.set()
    watcher.join()
    assert messages and "0.03 GB so far" in messages[-1]


def _live(kind: type) -> int:
    gc.collect()
    return sum(1 for o in gc.get_objects() if isinstance(o, kind))


def test_eight_runs_through_the_page_handler_keep_nothing_alive(tmp_path):
    # What a run makes dies with it: after the first two runs (one-off caches: the prior, the
    # prompt's embedding) no Animation or tensor piles up. The memory itself: `livesketch bench webapp`.
    services = _services(tmp_path, prior=TINY)
    svg = livesketch.static_animation(two_strokes(), 1).frame_svg(0)
    live = {}
    for i in range(8):
        updates = list(run_page(services, _form(svg, services)))
        share = updates[-1][4]
        assert share.startswith("/a/") and share.endswith(".svg"), (i, updates[-1][0])
        assert any('<img alt="preview' in str(u[1]) for u in updates)
        if i in (1, 7):
            live[i] = (_live(livesketch.Animation), _live(torch.Tensor))
    assert live[7][0] <= live[1][0] and live[7][1] <= live[1][1], live
    assert len(list((tmp_path / "a").iterdir())) == 8
    services.runner.shutdown()


def test_views_escape_text_and_build_numbers_only_markup():
    assert "<b>" not in views.message("<b>x</b>")
    bar = views.progress_bar(3, 10, 75.0)
    assert 'value="3"' in bar and "step 3 / 10" in bar and "ETA 1 min 15 s" in bar
    img = views.animation_img(livesketch.static_animation(two_strokes(), 2).to_svg(), "preview")
    assert img.startswith('<img alt="preview" src="data:image/svg+xml;base64,')
    assert views.embed_snippet('http://h/a/x.svg"><script>', 256).count("<") == 1


def _app_module():
    spec = importlib.util.spec_from_file_location("livesketch_app", Path(__file__).resolve().parents[1] / "app.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_app_flags_and_environment(monkeypatch, tmp_path):
    app = _app_module()

    monkeypatch.setenv("LIVESKETCH_PRIOR", "/models/from-env")
    config = app.parse_args([])
    assert (config.prior, config.host, config.port) == ("/models/from-env", "127.0.0.1", 7860)
    config = app.parse_args(["--prior", "tiny", "--host", "0.0.0.0", "--port", "9000", "--results-dir", str(tmp_path)])
    assert (config.prior, config.host, config.port, config.results_dir) == ("tiny", "0.0.0.0", 9000, tmp_path.resolve())
    monkeypatch.delenv("LIVESKETCH_PRIOR")
    assert app.parse_args([]).prior == "ali-vilab/text-to-video-ms-1.7b"


def test_expected_times_come_from_measured_steps_and_warn_above_ten_minutes(tmp_path):
    from livesketch.webapp.capacity import StepTimes
    from livesketch.webapp.handlers import expected_time

    services = _services(tmp_path, prior=TINY)
    assert "not measured on this server yet" in expected_time(services, DEFAULT_CHOICE, 100, 8)
    services.step_times.record(
        TINY, services.config.size, 8, [4000.0, 400.0, 400.0]
    )  # the first step aside: 0.05 s per frame-step
    shown = expected_time(services, DEFAULT_CHOICE, 100, 8)
    assert "about 40 s (100 steps at 0.40 s per step, a guess" in shown and 'data-kind="info"' in shown  # 2 steps
    slow = expected_time(services, DEFAULT_CHOICE, 1000, 24)  # 1000 x 24 x 0.05 = 20 min
    assert "about 20 min 00 s" in slow and "over 10 minutes" in slow and 'data-kind="error"' in slow
    assert StepTimes(tmp_path).per_frame_step(TINY, services.config.size) == pytest.approx(0.05)  # kept across restarts
    assert expected_time(services, DEFAULT_CHOICE, "12", 8) == "" and expected_time(services, "nope", 1, 1) == ""
    services.runner.shutdown()
