"""The page in Debian's chromium tells the user what happened where they look: the GIF and MP4 at
the sketch's size and the CSS-animated SVG among the downloads, copy buttons that confirm, a refused
upload beside its (emptied) box at desktop and phone sizes, a picked example with the editor and Run
in view, the empty-prompt error gone once a prompt is typed.

One server for the module (the tiny prior, the tiny settings of tests/serving.py).
"""

from __future__ import annotations

import re
from pathlib import Path

import imageio.v3 as iio
import pytest
from lxml import etree
from playwright.sync_api import expect
from serving import one_torch_thread, open_editor, serve  # noqa: F401  (the fixture: one torch thread for the module)

from livesketch.webapp.config import TINY

pytestmark = pytest.mark.browser

SVG_NS = "{http://www.w3.org/2000/svg}"
MAX_UPLOAD = 100_000
#: ms to wait for the page or the server (a loaded 2-core box is slow; passing tests do not wait)
WAIT = 20_000
DESKTOP = {"width": 1280, "height": 800}
PHONE = {"width": 390, "height": 844}
#: a 224 px drawing of three strokes, as a user's file
HORSE = """<svg xmlns="http://www.w3.org/2000/svg" width="224" height="224" viewBox="0 0 224 224">
<path d="M 30 150 C 60 100 120 90 180 110" stroke="black" fill="none" stroke-width="3"/>
<path d="M 60 140 C 62 170 58 190 60 210" stroke="black" fill="none" stroke-width="3"/>
<path d="M 150 120 C 152 160 148 190 150 210" stroke="black" fill="none" stroke-width="3"/>
</svg>"""


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with serve(tmp_path_factory.mktemp("results"), TINY, max_upload_bytes=MAX_UPLOAD) as running:
        yield running


def new_page(browser, server, viewport):
    context = browser.new_context(accept_downloads=True, viewport=viewport)
    context.grant_permissions(["clipboard-read", "clipboard-write"], origin=server[0])
    page = context.new_page()
    open_editor(page, server[0])
    return page


@pytest.fixture
def page(browser, server):
    page = new_page(browser, server, DESKTOP)
    yield page
    page.context.close()


def in_view(page, selector: str) -> bool:
    """Whether the element is wholly inside the window as it is scrolled now (within a pixel's rounding)."""
    box = page.locator(selector).first.bounding_box()
    height = page.viewport_size["height"]
    return box is not None and box["height"] > 0 and box["y"] >= -1 and box["y"] + box["height"] <= height + 1


def download(page, name: str, folder: Path) -> tuple[str, Path]:
    """(offered file name, where it was saved under that name in ``folder``) of the download whose
    name ends in ``-<name>``."""
    with page.expect_download() as info:
        page.locator(f'#downloads a[download$="-{name}"]').click()
    offered = info.value.suggested_filename
    info.value.save_as(folder / offered)
    return offered, folder / offered


def test_downloads_are_the_sketch_size_with_a_css_svg_and_copy_buttons_confirm(page, tmp_path):
    path = tmp_path / "horse.svg"
    path.write_text(HORSE, encoding="utf-8")
    page.locator("#upload input[type=file]").set_input_files(str(path))
    expect(page.locator("#upload-info")).to_contain_text("Loaded into the editor", timeout=WAIT)
    page.locator("#prompt textarea").fill("A horse moving to the right.")
    page.locator("#run").click()
    expect(page.locator("#result img")).to_be_visible(timeout=90_000)
    share = page.locator("#share-link textarea, #share-link input").first
    expect(share).to_have_value(re.compile(r"/a/[A-Za-z0-9_-]{22}\.svg$"), timeout=WAIT)

    for name in ("animation.gif", "animation.mp4"):
        offered, file = download(page, name, tmp_path)
        assert offered == f"horse-{name}"
        frames = iio.imread(file, index=None)
        assert frames.shape[1:3] == (224, 224), (name, frames.shape)  # the sketch's 224 px, not 512
    offered, file = download(page, "animation_css.svg", tmp_path)
    assert offered == "horse-animation_css.svg"
    css = etree.fromstring(file.read_bytes())
    assert css.tag == f"{SVG_NS}svg" and css.get("width") == "224"
    paths = css.findall(f".//{SVG_NS}path")
    style = css.find(f"{SVG_NS}style").text
    assert len(paths) == 3 and style.count("@keyframes") == 3 and css.findall(f".//{SVG_NS}animate") == []

    button = page.locator("#copy-share-link")
    button.click()
    expect(page.locator("#copy-share-link + .ls-copy-note")).to_have_text("Copied", timeout=WAIT)
    assert page.evaluate("navigator.clipboard.readText()") == share.input_value()
    expect(page.locator("#copy-share-link + .ls-copy-note")).to_have_count(0, timeout=WAIT)  # for a moment
    page.evaluate(  # a browser that refuses the clipboard (and the old copy command)
        """() => { navigator.clipboard.writeText = () => Promise.reject(new Error('denied'));
        document.execCommand = () => false; }"""
    )
    page.locator("#copy-embed").click()
    expect(page.locator("#copy-embed + .ls-copy-note")).to_contain_text("refused the clipboard", timeout=WAIT)


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["1280x800", "390x844"])
def test_a_refused_upload_is_shown_beside_its_box_which_is_emptied(browser, server, tmp_path, viewport):
    page = new_page(browser, server, viewport)
    big = tmp_path / "big.svg"
    body = "".join(f'<path d="M {i % 200} 10 L 20 {i % 200}" stroke="black"/>' for i in range(4000))
    big.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 256 256">{body}</svg>', encoding="utf-8")
    assert big.stat().st_size > MAX_UPLOAD
    # scrolled as little as a user must to see the whole upload box
    page.evaluate(
        """() => { const r = document.querySelector('#upload').getBoundingClientRect();
        window.scrollBy(0, r.bottom - window.innerHeight); }"""
    )
    assert in_view(page, "#upload")
    page.locator("#upload input[type=file]").set_input_files(str(big))
    refusal = page.locator("#upload-info .ls-error")
    expect(refusal).to_contain_text("Upload refused", timeout=WAIT)
    expect(page.locator("#upload")).not_to_contain_text("big", timeout=WAIT)  # the box no longer names it
    page.wait_for_timeout(300)  # the page has settled after the refusal
    assert in_view(page, "#upload-info .ls-error"), page.locator("#upload-info .ls-error").bounding_box()
    # one size, in one unit: the message's (the emptied box shows none)
    assert re.search(r"\d\s*[kKMG]i?B", page.locator("#upload").inner_text()) is None
    assert re.search(r"The file is \d+\.\d MB, over the \d+\.\d MB limit", refusal.inner_text())
    page.context.close()


def test_an_example_click_brings_the_editor_and_run_into_view(page):
    rows = page.locator("#examples tbody tr")
    expect(rows.first).to_be_visible(timeout=WAIT)
    row = rows.filter(has_text="A fish swimming").first
    row.scroll_into_view_if_needed()  # the examples are below the fold: the user scrolled there
    assert not in_view(page, "#sketch-editor")
    row.click()
    expect(page.locator("#sketch-editor .ls-status")).not_to_have_text(re.compile(r"^0 strokes"), timeout=WAIT)
    expect(page.locator("#upload-info")).to_contain_text("Loaded into the editor", timeout=WAIT)
    page.wait_for_timeout(300)
    assert in_view(page, "#sketch-editor") and in_view(page, "#run")


def test_on_a_phone_an_example_click_brings_the_editor_into_view(browser, server):
    page = new_page(browser, server, PHONE)
    row = page.locator("#examples tbody tr").filter(has_text="A fish swimming").first
    row.scroll_into_view_if_needed()
    row.click()
    expect(page.locator("#upload-info")).to_contain_text("Loaded into the editor", timeout=WAIT)
    page.wait_for_timeout(300)
    assert in_view(page, "#sketch-editor")  # one column: the editor and Run are 1.6 windows apart
    page.context.close()


def test_the_empty_prompt_error_clears_once_a_prompt_is_typed(page):
    page.locator("#run").click()
    progress = page.locator("#progress")
    expect(progress).to_contain_text("The prompt is empty", timeout=WAIT)
    page.locator("#prompt textarea").press_sequentially("   ")
    page.wait_for_timeout(300)
    expect(progress).to_contain_text("The prompt is empty")  # blanks are no prompt
    page.locator("#prompt textarea").press_sequentially("waving")
    expect(progress).not_to_contain_text("The prompt is empty", timeout=WAIT)
