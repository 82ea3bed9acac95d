"""The page in Debian's chromium: a sketch's own size and name survive, a phone run, a dense
sketch's edit mode and zoom, fit's frames from the reference, and an axe-core check of the
project's own markup.

One server for the module (the tiny prior, tiny settings), as in test_app_browser.py.
"""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import pytest
from lxml import etree
from playwright.sync_api import expect
from serving import one_torch_thread, open_editor, serve  # noqa: F401  (the fixture: one torch thread for the module)

from livesketch.webapp.config import TINY

pytestmark = pytest.mark.browser

SVG_NS = "{http://www.w3.org/2000/svg}"
WAIT = 20_000
RUN_WAIT = 90_000
# 224 px, its own viewBox, widths 3.5 and 6 in its units
SKETCH_224 = """<svg xmlns="http://www.w3.org/2000/svg" width="224" height="224" viewBox="0 0 224 224">
<path d="M 30 40 C 70 20 120 70 190 50" fill="none" stroke="#000" stroke-width="3.5"/>
<path d="M 40 150 C 80 120 140 190 180 160" fill="none" stroke="#123456" stroke-width="6"/>
</svg>"""
#: more than the text encoder's 77 tokens (the tiny prior's small vocabulary spends a token on a few letters)
LONG_PROMPT = "The lines are moving gently in the wind " + "and they sway back and forth " * 12 + "until it sleeps."
#: gr.HTML containers whose content the project writes (views.py, editor.js), and Gradio components
#: the project styles or labels itself (the Run button's colours, the copy buttons)
OWN_CONTENT = (
    "#sketch-editor",
    "#sketch-info",
    "#upload-info",
    "#reference-info",
    "#progress",
    "#preview",
    "#result",
    "#downloads",
    "#motion-view",
    "#prior-status",
    "#toy-vocabulary",
)
OWN_ELEMENTS = ("#run", ".ls-copy")


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with serve(tmp_path_factory.mktemp("results"), TINY, max_upload_bytes=100_000) as running:
        yield running


def open_page(browser, url: str, **context):
    ctx = browser.new_context(accept_downloads=True, **({"viewport": {"width": 1280, "height": 1000}} | context))
    page = ctx.new_page()
    open_editor(page, url)
    return ctx, page


def upload(page, path: Path, strokes: int) -> None:
    page.locator("#upload input[type=file]").set_input_files(str(path))
    expect(page.locator("#sketch-info .ls-message")).to_contain_text(f"{strokes} stroke", timeout=WAIT)


def wait_result(page) -> None:
    expect(page.locator("#result img")).to_be_visible(timeout=RUN_WAIT)
    expect(page.locator("#share-link textarea, #share-link input").first).to_have_value(
        re.compile(r"/a/[A-Za-z0-9_-]{22}\.svg$"), timeout=WAIT
    )


def result_svg(page) -> etree._Element:
    src = page.locator("#result img").get_attribute("src")
    return etree.fromstring(base64.b64decode(src.split(",", 1)[1]))


def test_a_224_px_sketch_comes_back_224_px_with_its_widths_and_its_name(browser, server, tmp_path):
    ctx, page = open_page(browser, server[0])
    ctx.grant_permissions(["clipboard-read", "clipboard-write"], origin=server[0])
    path = tmp_path / "Fish 224.svg"
    path.write_text(SKETCH_224, encoding="utf-8")
    upload(page, path, 2)
    expect(page.locator("#sketch-info .ls-message")).to_contain_text(
        "width 4.0 to 6.9", timeout=WAIT
    )  # 3.5 and 6 units, 256 px per 224
    page.locator("#prompt textarea").fill(LONG_PROMPT)
    page.locator("#prompt textarea").press("Enter")  # Enter in the prompt runs
    wait_result(page)
    note = page.locator("#progress").inner_text()  # the part the text encoder read, kept beside the progress
    assert "the text encoder reads 77" in note and "moving" in note and "sleeps" not in note

    for svg in (result_svg(page),):
        assert (svg.get("width"), svg.get("height"), svg.get("viewBox")) == ("224", "224", "0 0 224 224")
        assert [p.get("stroke-width") for p in svg.iter(f"{SVG_NS}path")] == ["3.5", "6"]
    links = page.locator("#downloads a")
    names = [links.nth(i).get_attribute("download") for i in range(links.count())]
    assert names == [
        f"fish-224-{n}"
        for n in (
            "animation.svg",
            "animation_css.svg",
            "animation.json",
            "animation.lottie",
            "animation.mp4",
            "animation.gif",
            "frames.zip",
        )
    ]
    assert page.locator("#downloads button").count() == 0  # a list of links: nothing to remove
    with page.expect_download() as info:
        links.first.click()
    assert info.value.suggested_filename == "fish-224-animation.svg"
    saved = etree.fromstring(Path(info.value.path()).read_bytes())
    assert (saved.get("width"), saved.get("viewBox")) == ("224", "0 0 224 224")
    with page.expect_download() as info:
        page.locator('#downloads a[download$="-animation.json"]').click()
    lottie = json.loads(Path(info.value.path()).read_text())
    assert (lottie["w"], lottie["h"]) == (224, 224)
    embed = page.locator("#embed textarea, #embed input").first.input_value()
    assert 'width="224" height="224"' in embed

    page.locator("#copy-share-link").click()  # the copy buttons say what they copy, and copy it
    share = page.locator("#share-link textarea, #share-link input").first.input_value()
    page.wait_for_function("(v) => navigator.clipboard.readText().then((t) => t === v)", arg=share, timeout=WAIT)
    page.locator("#copy-embed").click()
    page.wait_for_function("(v) => navigator.clipboard.readText().then((t) => t === v)", arg=embed, timeout=WAIT)
    assert (
        page.locator("#copy-share-link").inner_text() == "Copy share link"
        and page.locator("#copy-embed").inner_text() == "Copy embed code"
    )
    ctx.close()


def test_a_phone_shows_the_examples_prompts_and_the_result_under_run(browser, server):
    ctx, page = open_page(
        browser,
        server[0],
        viewport={"width": 390, "height": 844},
        is_mobile=True,
        has_touch=True,
        device_scale_factor=2,
    )
    assert page.evaluate("document.documentElement.scrollWidth") <= 390  # nothing wider than the phone
    row = page.locator("#examples tbody tr").filter(has_text="A fish swimming").first
    expect(row).to_be_visible(timeout=WAIT)
    cell = row.locator("td").filter(has_text="A fish swimming").first
    box = cell.bounding_box()
    assert box["x"] >= 0 and box["x"] + box["width"] <= 390  # the prompt is on screen, not cut off
    cell.tap()
    expect(page.locator("#prompt textarea")).to_have_value(re.compile("fish", re.I), timeout=WAIT)
    expect(page.locator("#sketch-editor .ls-status")).not_to_have_text(re.compile(r"^0 strokes"), timeout=WAIT)
    page.locator("#run").tap()
    wait_result(page)
    run, result = page.locator("#run").bounding_box(), page.locator("#result img").bounding_box()
    progress, estimate = page.locator("#progress").bounding_box(), page.locator("#expected-time").bounding_box()
    between = progress["height"] + (estimate["height"] if estimate else 0) + 160
    assert 0 <= result["y"] - (run["y"] + run["height"]) <= between  # Run, its estimate and progress, then the result
    assert result["width"] >= 300  # the phone's width, not a thumbnail
    assert result["y"] < page.locator("#examples").bounding_box()["y"]
    ctx.close()


def dense_svg(count: int = 270) -> str:
    """``count`` short strokes on a grid, one cubic each: 4 control points, so 4 * count handles."""
    paths = []
    for k in range(count):
        x, y = 8 + 14 * (k % 18), 8 + 16 * (k // 18)
        paths.append(
            f'<path d="M {x} {y} C {x + 3} {y + 1} {x + 6} {y + 7} {x + 9} {y + 9}" '
            'stroke="black" stroke-width="1.5" fill="none"/>'
        )
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256" viewBox="0 0 256 256">{"".join(paths)}</svg>'
    )


def screen(page, point) -> tuple[float, float]:
    """Where canvas point (x, y) is on screen under the canvas's current view."""
    return tuple(
        page.evaluate(
            """([x, y]) => { const svg = document.querySelector('#sketch-editor svg.ls-canvas');
        const p = new DOMPoint(x, y).matrixTransform(svg.getScreenCTM()); return [p.x, p.y]; }""",
            list(point),
        )
    )


def test_a_dense_sketch_edits_one_strokes_points_and_zooms(browser, server, tmp_path):
    ctx, page = open_page(browser, server[0])
    path = tmp_path / "dense.svg"
    path.write_text(dense_svg(), encoding="utf-8")
    upload(page, path, 270)
    editor = page.locator("#sketch-editor")
    editor.locator('[data-action="edit"]').click()
    expect(editor.locator(".ls-status")).to_contain_text("click a stroke to edit its points", timeout=WAIT)
    assert editor.locator(".ls-point").count() == 0  # not 1080 handles

    stroke = 269  # the last, bottom right: canvas (246, 232) to (255, 241)
    page.mouse.click(*screen(page, (250.5, 236.5)))
    expect(editor.locator(".ls-point")).to_have_count(4, timeout=WAIT)
    assert {editor.locator(".ls-point").nth(i).get_attribute("data-stroke") for i in range(4)} == {str(stroke)}
    size_before = editor.locator(".ls-anchor").first.bounding_box()["width"]

    for _ in range(3):
        editor.locator('[data-action="zoom-in"]').click()
    view = [float(v) for v in editor.locator("svg.ls-canvas").get_attribute("viewBox").split()]
    assert (
        view[2] == pytest.approx(256 / 1.5**3)
        and view[0] < 250.5 < view[0] + view[2]
        and view[1] < 236.5 < view[1] + view[3]
    )
    assert editor.locator(".ls-anchor").first.bounding_box()["width"] == pytest.approx(
        size_before, rel=0.05
    )  # handles keep their size
    before = page.locator("#sketch-info .ls-message").inner_text()
    end = editor.locator(".ls-anchor").last.bounding_box()
    page.mouse.move(end["x"] + end["width"] / 2, end["y"] + end["height"] / 2)
    page.mouse.down()
    page.mouse.move(*screen(page, (250, 250)), steps=5)  # 9 canvas px down, some 60 screen px at 3.4x
    page.mouse.up()
    expect(page.locator("#sketch-info .ls-message")).to_contain_text("y 8.0 to 250.0", timeout=WAIT)  # Python has it
    assert before != page.locator("#sketch-info .ls-message").inner_text()

    editor.locator('[data-action="zoom-fit"]').click()
    assert editor.locator("svg.ls-canvas").get_attribute("viewBox") == "0 0 256 256"
    ctx.close()


def test_axe_finds_no_serious_violation_in_the_projects_markup(browser, server, npm_file):
    """axe-core (npm, .ci/run) in the page after a run, so every pane holds content.

    A violation is the project's when its element lies inside one of the gr.HTML panes whose content
    the project writes (OWN_CONTENT: the editor, messages, progress, previews, result, downloads,
    banner), or is a Gradio component the project styles or labels itself (OWN_ELEMENTS). The rest
    of the page is Gradio's markup: its findings are printed, not failed on.
    """
    axe = npm_file("axe-core/axe.min.js")
    ctx, page = open_page(browser, server[0])
    page.locator("#examples tbody tr").filter(has_text="A fish swimming").first.click()
    expect(page.locator("#sketch-editor .ls-status")).not_to_have_text(re.compile(r"^0 strokes"), timeout=WAIT)
    page.locator("#run").click()
    wait_result(page)
    page.add_script_tag(path=str(axe))
    found = page.evaluate(
        """async ([own, elements]) => {
        const result = await axe.run(document, {resultTypes: ['violations']});
        const owner = (el) => {
          if (!el) return 'gradio';
          if (elements.some((s) => el.closest(s))) return 'project';
          return own.some((s) => { const box = document.querySelector(s); return box && box !== el && box.contains(el)
            && !el.closest('.wrap, .status-tracker, label, .block-label'); }) ? 'project' : 'gradio';
        };
        return result.violations.flatMap((v) => v.nodes.map((n) => ({
          id: v.id, impact: n.impact || v.impact, target: n.target.join(' '),
          owner: owner(document.querySelector(n.target[n.target.length - 1])), summary: n.failureSummary })));
      }""",
        [list(OWN_CONTENT), list(OWN_ELEMENTS)],
    )
    serious = [f for f in found if f["impact"] in ("serious", "critical")]
    print(
        json.dumps(
            {
                "axe_serious_project": sum(f["owner"] == "project" for f in serious),
                "axe_serious_gradio": sum(f["owner"] == "gradio" for f in serious),
                "gradio_rules": sorted({f["id"] for f in serious if f["owner"] == "gradio"}),
            }
        )
    )
    ours = [f for f in serious if f["owner"] == "project"]
    assert ours == [], json.dumps(ours, indent=1)
    assert page.evaluate("typeof axe.version") == "string"  # the check ran
    ctx.close()


def test_a_reference_video_sets_frames_to_its_own_count(browser, server, tmp_path):
    import imageio.v3 as iio
    import numpy as np

    gif = tmp_path / "twelve.gif"
    frames = np.full((12, 16, 16, 3), 255, np.uint8)
    for k in range(12):
        frames[k, 4:8, k : k + 2] = 0
    iio.imwrite(gif, frames, duration=100, loop=0)
    ctx, page = open_page(browser, server[0])
    page.locator("#prior input[value=fit]").check()
    page.locator("#reference input[type=file]").set_input_files(str(gif))
    expect(page.locator("#reference-info")).to_contain_text("has 12 frames", timeout=WAIT)
    page.locator("#run-settings .label-wrap").click()
    expect(page.locator("#frames input[type=number]")).to_have_value("12", timeout=WAIT)
    ctx.close()
