"""The web app in Debian's chromium: draw, run, preview, result, downloads, share, upload, edit, cancel.

One server for the module, started here on a free port with the tiny prior and tiny settings (and
one more without a usable prior).
"""

from __future__ import annotations

import json
import math
import re
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import svgpathtools
from lxml import etree
from playwright.sync_api import expect
from serving import one_torch_thread, open_editor, serve  # noqa: F401  (the fixture: one torch thread for the module)

from livesketch.prior.recommended import recommended
from livesketch.webapp.config import TINY
from livesketch.webapp.ui import EXAMPLES

#: the translation weight the toy prior recommends, as the page's number box shows it
TOY_TRANSLATION = f"{recommended('toy')['animate']['translation']:g}"

pytestmark = pytest.mark.browser

SVG_NS = "{http://www.w3.org/2000/svg}"
MAX_UPLOAD = 100_000
#: ms to wait for the page or the server (a loaded 2-core CI box is slow; passing tests do not wait)
WAIT = 20_000
HOSTILE_SVG = """\
<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="100" height="100"
  onload="window.__pwned = 1">
  <script>window.__pwned = 2</script>
  <path id="EVILMARKER" d="M 10 10 C 20 20 30 30 40 40" stroke="black" onclick="window.__pwned = 3"/>
  <foreignObject width="50" height="50"><div xmlns="http://www.w3.org/1999/xhtml">\
<img src="x" onerror="window.__pwned = 4"/></div></foreignObject>
  <use href="http://127.0.0.1:9/EVILMARKER.svg#p" xlink:href="http://127.0.0.1:9/EVILMARKER.svg#p"/>
  <image href="http://127.0.0.1:9/EVILMARKER.png" width="10" height="10"/>
  <a href="javascript:window.__pwned = 5"><path d="M 60 60 L 90 90" stroke="red" stroke-width="2"/></a>
  <path d="M 10 90 L 50 60">\
<animate attributeName="href" to="javascript:window.__pwned = 6" onbegin="window.__pwned = 7"/></path>
</svg>"""
HOSTILE_WORDS = (
    "<script",
    "foreignobject",
    "onload",
    "onclick",
    "onerror",
    "onbegin",
    "javascript:",
    "evilmarker",
    "127.0.0.1:9",
)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The app with the tiny prior: 64 px, 4 frames, 6 steps, a preview every 2 steps."""
    with serve(tmp_path_factory.mktemp("results"), TINY, max_upload_bytes=MAX_UPLOAD) as running:
        yield running


@pytest.fixture
def page(browser, server):
    """The page in a fresh context; at the end, no Content-Security-Policy violation was reported."""
    context = browser.new_context(accept_downloads=True, viewport={"width": 1280, "height": 1000})
    page = context.new_page()
    violations: list[str] = []
    page.on("console", lambda msg: violations.append(msg.text) if "Content Security Policy" in msg.text else None)
    response = open_editor(page, server[0])
    assert "frame-ancestors 'none'" in response.headers["content-security-policy"]  # the page works under its CSP
    yield page
    context.close()
    assert violations == []


def editor_status(page):
    return page.locator("#sketch-editor .ls-status")


def python_view(page):
    """What Python says about the sketch it received from the editor."""
    return page.locator("#sketch-info .ls-message")


def draw_strokes(page, count: int) -> None:
    """Draw ``count`` strokes as a user does, the editor scrolled into view first (opened settings
    may have pushed it up)."""
    canvas = page.locator("#sketch-editor svg.ls-canvas")
    canvas.scroll_into_view_if_needed()
    box = canvas.bounding_box()
    for k in range(count):
        x0, y0 = box["x"] + box["width"] * (0.2 + 0.25 * k), box["y"] + box["height"] * 0.15
        page.mouse.move(x0, y0)
        page.mouse.down()
        for i in range(1, 16):
            page.mouse.move(x0 + 12 * ((i % 4) - 1.5), y0 + 14 * i)
        page.mouse.up()
        expect(editor_status(page)).to_contain_text(f"{k + 1} stroke", timeout=WAIT)
    expect(python_view(page)).to_contain_text(f"{count} stroke", timeout=WAIT)


def watch_previews(page) -> None:
    page.evaluate(
        """() => {
        window.__previews = new Set();
        const root = document.querySelector('#preview');
        new MutationObserver(() => {
          const img = root.querySelector('img');
          if (img) window.__previews.add(img.getAttribute('src'));
        }).observe(root, {subtree: true, childList: true, attributes: true});
      }"""
    )


def run_and_wait(page, timeout_ms: int = 90_000) -> None:
    page.locator("#run").click()
    expect(page.locator("#result img")).to_be_visible(timeout=timeout_ms)
    expect(page.locator("#share-link textarea, #share-link input").first).to_have_value(
        re.compile(r"/a/[A-Za-z0-9_-]{22}\.svg$"), timeout=WAIT
    )


def share_link(page) -> str:
    return page.locator("#share-link textarea, #share-link input").first.input_value()


def download(page, name: str) -> bytes:
    """The download ``name`` (``animation.svg``), offered as ``<sketch>-animation.svg``."""
    with page.expect_download() as info:
        page.locator(f'#downloads a[download$="-{name}"]').click()
    assert info.value.suggested_filename.endswith(f"-{name}")
    return Path(info.value.path()).read_bytes()


def test_draw_run_preview_result_download_share(page, browser):
    draw_strokes(page, 3)
    page.locator("#prompt textarea").fill("The lines are waving in the wind.")
    watch_previews(page)
    run_and_wait(page)
    assert page.evaluate("window.__previews.size") >= 2
    expect(page.locator("#motion-view")).to_contain_text("Motion: ", timeout=WAIT)  # the summary in words
    expect(page.locator("#motion-view")).to_contain_text("Named motion: ", timeout=WAIT)  # its class's phrase
    expect(page.locator("#motion-view img")).to_have_count(2)  # onion skin and motion chart

    svg = etree.fromstring(download(page, "animation.svg"))
    assert svg.tag == f"{SVG_NS}svg"
    paths = svg.findall(f".//{SVG_NS}path")
    animates = svg.findall(f".//{SVG_NS}animate")
    assert len(paths) == 3 and len(animates) == 3
    assert all(a.getparent() in paths and a.get("attributeName") == "d" for a in animates)
    assert download(page, "animation.mp4")[4:8] == b"ftyp"
    assert len(json.loads(download(page, "animation.json"))["layers"][0]["shapes"]) == 3  # one group per stroke
    assert download(page, "animation.lottie")[:2] == b"PK"
    assert download(page, "animation.gif")[:4] == b"GIF8"
    assert download(page, "frames.zip")[:2] == b"PK"

    url = share_link(page)
    embed = page.locator("#embed textarea, #embed input").first.input_value()
    assert embed.startswith(f'<img src="{url}"')
    with urllib.request.urlopen(url) as r:
        assert r.headers["Content-Type"] == "image/svg+xml"
        assert r.headers["X-Content-Type-Options"] == "nosniff"
        assert r.headers["Content-Security-Policy"] == "default-src 'none'; style-src 'unsafe-inline'"
    shared = browser.new_page()
    shared.goto(url)
    ds = shared.evaluate(
        """() => {
        const svg = document.documentElement;
        svg.pauseAnimations();
        const at = (t) => { svg.setCurrentTime(t); \
return [...document.querySelectorAll('path')].map(p => getComputedStyle(p).d); };
        return [at(0), at(0.2)];
      }"""
    )
    shared.close()
    assert len(ds[0]) == 3 and ds[0] != ds[1]  # the result animates


def test_the_run_api_works_through_gradio_client(server):
    from gradio_client import Client

    client = Client(server[0], verbose=False)
    assert set(client.view_api(return_format="dict")["named_endpoints"]) == {"/run", "/cancel"}
    svg = (EXAMPLES / "fish.svg").read_text(encoding="utf-8")
    job = client.submit(
        svg, "A fish swimming.", "default", None, 0.5, 1.0, 0.01, 0.05, 0.1, 4, 4, 8, 1, False, api_name="/run"
    )
    final = job.result(timeout=90)
    assert re.search(r"/a/[A-Za-z0-9_-]{22}\.svg$", final[4])
    links = re.findall(r'href="(/a/[A-Za-z0-9_-]{22}/[a-z0-9._-]+)"', final[3])
    names = [
        "sketch-animation.gif",
        "sketch-animation.json",
        "sketch-animation.lottie",
        "sketch-animation.mp4",
        "sketch-animation.svg",
        "sketch-animation_css.svg",
        "sketch-frames.zip",
    ]
    assert sorted(link.rsplit("/", 1)[1] for link in links) == names


def test_hostile_upload_yields_a_clean_sketch_and_outputs(page, server, tmp_path):
    path = tmp_path / "hostile.svg"
    path.write_text(HOSTILE_SVG, encoding="utf-8")
    page.locator("#upload input[type=file]").set_input_files(str(path))
    expect(python_view(page)).to_contain_text("stroke", timeout=20_000)
    expect(editor_status(page)).not_to_contain_text("0 strokes", timeout=WAIT)
    page.locator("#prompt textarea").fill("It moves.")
    run_and_wait(page)
    assert page.evaluate("window.__pwned") is None

    def clean(text: str) -> bool:
        low = text.lower()
        return not any(word in low for word in HOSTILE_WORDS)

    for elem in ("#sketch-editor", "#sketch-info", "#upload-info", "#preview", "#result", "#progress", "#downloads"):
        assert clean(page.locator(elem).inner_html()), elem
    body = page.evaluate("document.body.innerHTML").lower()
    assert not any(word in body for word in ("evilmarker", "__pwned", "foreignobject", "127.0.0.1:9"))
    assert clean(download(page, "animation.svg").decode("utf-8"))
    result_id = share_link(page).rsplit("/", 1)[1][: -len(".svg")]
    folder = server[1].store.root / result_id
    for file in [folder / "animation.svg", *sorted((folder / "frames").glob("*.svg"))]:
        assert clean(file.read_text(encoding="utf-8")), file


def test_an_example_opens_in_the_editor_with_its_prompt(page):
    rows = page.locator("#examples tbody tr")
    expect(rows.first).to_be_visible(timeout=WAIT)
    assert rows.count() >= 3
    rows.filter(has_text="A fish swimming").first.click()  # the fish: open and closed strokes
    expect(editor_status(page)).not_to_have_text(re.compile(r"^0 strokes"), timeout=WAIT)
    expect(page.locator("#prompt textarea")).not_to_have_value("", timeout=WAIT)
    # The editor's own SVG reached Python with the same strokes and segments (closed ones included).
    expect(python_view(page)).to_contain_text(editor_status(page).inner_text(), timeout=WAIT)


def test_the_prompt_is_read_against_the_chosen_prior_and_its_examples_follow_it(page):
    reading, prompt = page.locator("#prompt-reading"), page.locator("#prompt textarea")
    toy_rows = page.locator("#examples-toy tbody tr")
    prompt.fill("A horse galloping, its legs stretching.")
    page.locator("#prior input[value=toy]").check()
    expect(reading).to_contain_text("This prior knows none of the phrases in the prompt; it knows: ", timeout=WAIT)
    expect(reading).to_contain_text("moving to the right, moving up, moving down, rotating clockwise")
    expect(prompt).to_have_attribute("placeholder", "A cat moving to the left.", timeout=WAIT)
    expect(toy_rows.first).to_be_visible(timeout=WAIT)
    expect(page.locator("#examples")).to_be_hidden()
    shown = [toy_rows.nth(i).inner_text() for i in range(toy_rows.count())]
    assert len(shown) >= 7 and "A fish moving to the left." in "\n".join(shown), shown
    toy_rows.filter(has_text="A fish moving to the left.").first.click()
    expect(prompt).to_have_value("A fish moving to the left.", timeout=WAIT)
    expect(reading).to_have_text("Understood: moving to the left.", timeout=WAIT)
    prompt.fill("A fish moving up and growing.")
    expect(reading).to_contain_text("Understood two motions: moving up and growing;", timeout=WAIT)
    prompt.fill("")
    page.locator("#run").click()  # the refusal names a prompt the toy prior takes, and goes once one is typed
    expect(page.locator("#progress")).to_contain_text("The prompt is empty: describe the motion, e.g. 'A cat moving")
    prompt.fill("A cat growing.")
    expect(page.locator("#progress")).not_to_contain_text("The prompt is empty", timeout=WAIT)
    # the configured prior (the tiny random one) declares no vocabulary: nothing is said of the prompt
    page.locator("#prior input[value=default]").check()
    expect(reading).to_be_hidden(timeout=WAIT)
    expect(prompt).to_have_attribute("placeholder", "The cat is playing.", timeout=WAIT)
    expect(page.locator("#examples tbody tr").filter(has_text="A fish swimming").first).to_be_visible(timeout=WAIT)
    expect(page.locator("#examples-toy")).to_be_hidden()


def test_oversized_upload_is_refused_with_a_message(page, tmp_path):
    draw_strokes(page, 1)
    path = tmp_path / "big.svg"
    body = "".join(f'<path d="M {i % 200} 10 L 20 {i % 200}" stroke="black"/>' for i in range(4000))
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 256 256">{body}</svg>', encoding="utf-8")
    assert path.stat().st_size > MAX_UPLOAD
    page.locator("#upload input[type=file]").set_input_files(str(path))
    refusal = page.locator("#upload-info .ls-message")
    expect(refusal).to_contain_text("Upload refused", timeout=20_000)
    expect(refusal).to_contain_text("limit", timeout=WAIT)
    expect(editor_status(page)).to_contain_text("1 stroke,")  # the editor keeps what it had


def test_dragging_a_control_point_reaches_python_and_undo_restores_it(page):
    draw_strokes(page, 1)
    before = python_view(page).inner_text()
    page.locator('#sketch-editor [data-action="edit"]').click()
    anchors = page.locator("#sketch-editor .ls-anchor")
    expect(anchors.first).to_be_visible(timeout=WAIT)
    end = anchors.last.bounding_box()
    canvas = page.locator("#sketch-editor svg.ls-canvas").bounding_box()
    page.mouse.move(end["x"] + end["width"] / 2, end["y"] + end["height"] / 2)
    page.mouse.down()
    target = (canvas["x"] + canvas["width"] * 0.9, canvas["y"] + canvas["height"] * 0.95)
    page.mouse.move(*target, steps=8)
    page.mouse.up()
    expect(python_view(page)).not_to_have_text(before, timeout=WAIT)
    moved = python_view(page).inner_text()
    assert re.search(r"x [\d.]+ to 2[0-9]{2}\.\d", moved), moved  # the end point now reaches the far right
    page.locator('#sketch-editor [data-action="undo"]').click()
    expect(python_view(page)).to_have_text(before, timeout=WAIT)
    page.locator('#sketch-editor [data-action="redo"]').click()
    expect(python_view(page)).to_have_text(moved, timeout=WAIT)


def synthetic_stroke(page, pointer_type: str, pointer_id: int, y: float) -> None:
    """A stroke from a pen or a finger, as the pointer events the browser would send."""
    page.evaluate(
        """([type, id, y]) => {
        const svg = document.querySelector('#sketch-editor svg.ls-canvas');
        const r = svg.getBoundingClientRect();
        const send = (kind, fx, fy, buttons) => svg.dispatchEvent(new PointerEvent(kind, {
          pointerId: id, pointerType: type, isPrimary: true, bubbles: true, cancelable: true,
          button: 0, buttons, pressure: buttons ? 0.5 : 0, clientX: r.left + fx * r.width, \
clientY: r.top + fy * r.height}));
        send('pointerdown', 0.2, y, 1);
        for (let i = 1; i <= 12; i++) send('pointermove', 0.2 + 0.05 * i, y + 0.1 * Math.sin(i / 2), 1);
        send('pointerup', 0.8, y + 0.1 * Math.sin(6), 0);
      }""",
        [pointer_type, pointer_id, y],
    )


def test_pen_and_touch_strokes_select_delete_clear_width_undo(page):
    synthetic_stroke(page, "pen", 7, 0.3)
    expect(python_view(page)).to_contain_text("1 stroke,", timeout=WAIT)
    synthetic_stroke(page, "touch", 8, 0.6)
    expect(python_view(page)).to_contain_text("2 strokes", timeout=WAIT)
    two = python_view(page).inner_text()
    assert "width 3.0 (" in two

    page.locator('#sketch-editor [data-action="select"]').click()
    expect(page.locator("#sketch-editor .ls-hit")).to_have_count(2, timeout=WAIT)
    canvas = page.locator("#sketch-editor svg.ls-canvas").bounding_box()
    page.mouse.click(
        canvas["x"] + canvas["width"] * 0.2, canvas["y"] + canvas["height"] * 0.3
    )  # the pen stroke's start
    expect(page.locator("#sketch-editor .ls-selected")).to_have_count(1, timeout=WAIT)
    page.locator('#sketch-editor [data-action="delete"]').click()
    expect(python_view(page)).to_contain_text("1 stroke,", timeout=WAIT)
    page.locator('#sketch-editor [data-action="undo"]').click()
    expect(python_view(page)).to_have_text(two, timeout=WAIT)

    page.locator('#sketch-editor [data-action="clear"]').click()
    expect(python_view(page)).to_contain_text("The editor is empty", timeout=WAIT)
    page.locator('#sketch-editor [data-action="undo"]').click()
    expect(python_view(page)).to_have_text(two, timeout=WAIT)

    page.locator('#sketch-editor [data-action="draw"]').click()
    page.evaluate(
        """() => { const w = document.querySelector('#sketch-editor [data-control="width"]');
        w.value = '8'; w.dispatchEvent(new Event('input')); w.dispatchEvent(new Event('change')); }"""
    )
    synthetic_stroke(page, "mouse", 1, 0.85)
    expect(python_view(page)).to_contain_text("3 strokes", timeout=WAIT)
    expect(python_view(page)).to_contain_text("width 3.0 to 8.0", timeout=WAIT)


def test_freehand_strokes_are_fitted_closely_by_few_cubics(page):
    box = page.locator("#sketch-editor svg.ls-canvas").bounding_box()
    scale = 256 / box["width"]
    samples = [(40 + 4 * i, 128 + 60 * math.sin(i / 6)) for i in range(45)]  # canvas px
    page.mouse.move(box["x"] + samples[0][0] / scale, box["y"] + samples[0][1] / scale)
    page.mouse.down()
    for x, y in samples[1:]:
        page.mouse.move(box["x"] + x / scale, box["y"] + y / scale)
    page.mouse.up()
    expect(python_view(page)).to_contain_text("1 stroke,", timeout=WAIT)
    d = page.locator("#sketch-editor .ls-strokes path").first.get_attribute("d")
    path = svgpathtools.parse_path(d)
    assert all(isinstance(seg, svgpathtools.CubicBezier) for seg in path)
    assert len(path) <= 8  # 45 samples become a handful of cubics
    curve = np.array([[p.real, p.imag] for p in (path.point(t) for t in np.linspace(0, 1, 4000))])
    worst = max(np.min(np.hypot(*(curve - s).T)) for s in np.array(samples))
    assert worst < 2.0, worst  # the fit tolerance is 1.5 canvas px (plus mouse rounding)


def set_steps(page, steps: int) -> None:
    """Type a step count until the slider's state holds it (its range input follows).

    Right after the accordion opens the slider may still be mounting and drop a typed value, so
    the typing is repeated until the state shows it.
    """
    box, state = page.locator("#steps input[type=number]"), page.locator("#steps input[type=range]")
    deadline = time.monotonic() + WAIT / 1000
    while True:
        box.fill(str(steps))
        box.press("Enter")
        try:
            expect(state).to_have_value(str(steps), timeout=1_000)
            return
        except AssertionError:
            if time.monotonic() > deadline:
                raise


def test_cancel_stops_a_run_and_the_next_run_works(page):
    draw_strokes(page, 2)
    page.locator("#prompt textarea").fill("Waving.")
    page.locator("#run-settings .label-wrap").click()
    set_steps(page, 1000)  # this server's most on a CPU
    watch_previews(page)
    page.locator("#run").click()
    expect(page.locator("#progress progress")).to_be_visible(timeout=60_000)
    expect(page.locator("#preview img")).to_be_visible(timeout=WAIT)
    clicked = time.monotonic()
    page.locator("#cancel").click()
    expect(page.locator("#progress")).to_contain_text("ancelled", timeout=5_000)
    assert time.monotonic() - clicked < 5
    expect(page.locator("#preview img")).to_be_visible()  # the last preview stays
    expect(page.locator("#progress")).to_contain_text("(partial)", timeout=WAIT)  # its last state is a result
    expect(page.locator("#result img")).to_be_visible()
    assert download(page, "animation.svg").startswith(b"<")
    expect(page.locator("#run")).to_be_enabled()

    set_steps(page, 4)
    run_and_wait(page)
    expect(page.locator("#progress")).to_contain_text("step 4 / 4", timeout=WAIT)


def start_run(page, steps: int) -> None:
    """Two drawn strokes, a prompt, ``steps`` steps, Run."""
    draw_strokes(page, 2)
    page.locator("#prompt textarea").fill("Waving.")
    page.locator("#run-settings .label-wrap").click()
    set_steps(page, steps)
    page.locator("#run").click()


def test_reloading_mid_run_reattaches_and_the_result_appears(page):
    start_run(page, 60)
    expect(page.locator("#preview img")).to_be_visible(timeout=60_000)
    expect(page.locator("#run")).to_be_disabled()  # Run during a run: disabled, and it says why
    expect(page.locator("#run")).to_contain_text("busy")
    expect(page).to_have_url(re.compile(r"\?run=[A-Za-z0-9_-]{22}$"), timeout=WAIT)
    run_id = page.url.rsplit("=", 1)[1]
    page.reload()  # the run goes on; the page finds it again from its address
    expect(page.locator("#progress progress")).to_be_visible(timeout=WAIT)
    expect(page.locator("#preview img")).to_be_visible(timeout=WAIT)
    expect(page.locator("#prompt textarea")).to_have_value("Waving.", timeout=WAIT)  # what was asked comes back
    expect(editor_status(page)).to_contain_text("2 strokes", timeout=WAIT)
    expect(page.locator("#result img")).to_be_visible(timeout=90_000)
    expect(page.locator("#progress")).to_contain_text("step 60 / 60", timeout=WAIT)
    row = page.locator(f'#my-runs li[data-run="{run_id}"]')  # "Your runs", from this browser's local storage
    expect(row).to_have_attribute("data-state", "done", timeout=WAIT)
    expect(row.locator("img")).to_have_attribute("src", re.compile(r"^/a/[A-Za-z0-9_-]{22}\.svg$"))
    other = page.context.browser.new_context().new_page()  # another browser knows none of these runs
    other.goto(page.url.split("?")[0])
    expect(other.locator("#my-runs")).to_contain_text("Your runs appear here", timeout=WAIT)
    other.context.close()


def test_a_stalled_run_says_so_with_its_bar_at_step_1_and_the_list_agrees(page, server, monkeypatch):
    import threading

    from livesketch.webapp import tracking

    services = server[1]
    release = threading.Event()
    make_task = tracking.make_task

    def stalling(*args, **kwargs):  # the run's first step, then no step until the test lets it go on
        task = make_task(*args, **kwargs)

        def run(ctx):
            report = ctx.progress

            def held(progress):
                report(progress)
                if progress.step == 1:
                    release.wait(60)

            ctx.progress = held
            return task(ctx)

        return run

    monkeypatch.setattr(tracking, "make_task", stalling)
    monkeypatch.setattr(services.config, "stall_s", 2.0)
    try:
        start_run(page, 4)
        bar = page.locator("#progress progress")
        expect(bar).to_be_visible(timeout=60_000)
        expect(bar).to_have_attribute("value", "1", timeout=WAIT)  # a bar at step 1
        expect(page.locator("#progress")).to_contain_text("step 1 / 4", timeout=WAIT)
        expect(page.locator("#progress")).to_contain_text(
            re.compile(r"No step for \d+ s: the server is busy; the run goes on\."), timeout=WAIT
        )
        expect(page.locator("#progress .ls-progress")).to_have_attribute("data-state", "stalled")
        expect(page.locator("#my-runs li").first).to_have_attribute("data-state", "stalled", timeout=WAIT)
        expect(page.locator("#my-runs li").first).to_contain_text("stalled: the server is busy")
    finally:
        release.set()
    expect(page.locator("#result img")).to_be_visible(timeout=90_000)
    expect(page.locator("#progress")).not_to_contain_text("No step for")
    expect(page.locator("#progress")).to_contain_text("step 4 / 4", timeout=WAIT)
    expect(page.locator("#my-runs li").first).to_have_attribute("data-state", "done", timeout=WAIT)


def test_without_its_prior_the_page_says_so_and_runs_with_the_toy_one(browser, tmp_path):
    with serve(tmp_path / "results", str(tmp_path / "missing-prior"), max_upload_bytes=MAX_UPLOAD) as (url, _):
        page = browser.new_page(viewport={"width": 1280, "height": 1000})
        page.goto(url)
        banner = page.locator("#prior-status .ls-notice")
        expect(banner).to_contain_text("could not be loaded", timeout=30_000)
        assert banner.inner_text().count(". ") == 0  # one sentence (the reason is folded away)
        expect(page.locator("#prior input[value=toy]")).to_be_checked(timeout=WAIT)
        expect(page.locator("#toy-vocabulary")).to_contain_text("moving to the left", timeout=WAIT)
        assert page.locator("#prior input[value=tiny]").count() == 0  # the random prior is for tests only
        page.locator("#run-settings .label-wrap").click()
        expect(page.locator("#frames input[type=number]")).to_have_value("8", timeout=WAIT)  # the toy's settings
        page.locator("#motion-settings .label-wrap").click()
        expect(page.locator("#translation input[type=number]")).to_have_value(
            TOY_TRANSLATION, timeout=WAIT
        )  # its translation weight too
        page.locator("#motion-settings .label-wrap").click()  # folded again: the editor back in view
        set_steps(page, 4)
        draw_strokes(page, 1)
        page.locator("#prompt textarea").fill("A line moving to the left.")
        run_and_wait(page)
        page.close()


def test_without_a_gpu_the_page_preselects_the_toy_prior_says_how_long_and_shows_what_runs(browser, tmp_path):
    hub = "ali-vilab/text-to-video-ms-1.7b"  # needs a GPU: unavailable here (device cpu), never loaded
    with serve(tmp_path / "results", hub, steps=500, frames=24, size=256) as (url, services):
        page = browser.new_page(viewport={"width": 1280, "height": 1000})
        page.goto(url)
        expect(page.locator("#prior input[value=toy]")).to_be_checked(timeout=30_000)
        default = page.locator("#prior label").filter(has_text="Text-to-video prior")
        expect(default).to_contain_text("unavailable: this server has no GPU")
        banner = page.locator("#prior-status .ls-notice")
        expect(banner).to_contain_text("unavailable", timeout=WAIT)
        assert "/" not in banner.inner_text().replace(hub, "")  # one line, no server path
        page.locator("#run-settings .label-wrap").click()
        expect(page.locator("#frames input[type=number]")).to_have_value("8", timeout=WAIT)  # the toy's settings
        page.locator("#motion-settings .label-wrap").click()
        expect(page.locator("#translation input[type=number]")).to_have_value(
            TOY_TRANSLATION, timeout=WAIT
        )  # its translation weight too
        page.locator("#motion-settings .label-wrap").click()  # folded again: the editor back in view
        expect(page.locator("#steps input[type=number]")).to_have_value("100", timeout=WAIT)
        # measured by the warm-up: the page says how long before anyone has run
        expect(page.locator("#expected-time")).to_contain_text("Expected time on this server: about", timeout=WAIT)
        for typed, shown in (("1000000", "1000"), ("2.5", "3")):  # the box shows what will run (CPU limit 1000)
            box = page.locator("#steps input[type=number]")
            box.fill(typed)
            box.press("Enter")
            expect(box).to_have_value(shown, timeout=WAIT)
            expect(page.locator("#steps input[type=range]")).to_have_value(shown, timeout=WAIT)
        expect(page.locator("#expected-time")).to_contain_text("3 steps", timeout=WAIT)
        seed = page.locator("#seed input")
        seed.fill("1e30")
        draw_strokes(page, 1)
        page.locator("#prompt textarea").fill("A line moving to the left.")
        page.locator("#run").click()
        expect(page.locator("#progress")).to_contain_text(
            "Seed must be a whole number from 0 to 9223372036854775807.", timeout=WAIT
        )
        page.close()
