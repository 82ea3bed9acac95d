"""The page's editor keeps each stroke's caps, joins, miter limit, dashes and fill rule.

The editor wrote every path with round caps and joins, solid and by the non-zero rule, so a run
started from the page lost the uploaded file's line styles. Now the server sends them as keywords
of fixed sets and finite numbers (anything else is dropped) and the editor writes them back; a
stroke drawn in the editor stays round, solid and non-zero.
"""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest
from lxml import etree
from playwright.sync_api import expect
from serving import one_torch_thread, open_editor, serve  # noqa: F401  (the fixture: one torch thread for the module)

from livesketch import load_svg
from livesketch.webapp.config import TINY
from livesketch.webapp.sketches import editor_payload

SVG_NS = "{http://www.w3.org/2000/svg}"
WAIT = 20_000
#: user units, half a canvas pixel each: a dashed open outline and an even-odd filled star
STYLED = (
    '<svg xmlns="http://www.w3.org/2000/svg" width="128" height="128" viewBox="0 0 128 128">'
    '<path d="M 20 20 L 100 30 L 30 60" fill="none" stroke="black" stroke-width="3" stroke-linecap="butt" '
    'stroke-linejoin="miter" stroke-miterlimit="10" stroke-dasharray="6 3" stroke-dashoffset="2"/>'
    '<path d="M 64 70 L 80 120 L 40 88 L 90 88 L 50 120 Z" fill="red" stroke="none" fill-rule="evenodd"/>'
    "</svg>"
)
STYLE_KEYS = {"linecap", "linejoin", "miter_limit", "dashes", "dash_offset", "fill_rule"}


def styles_of(stroke: dict) -> dict:
    """The line-style keys of one stroke of the payload (absent: the editor's default)."""
    return {k: v for k, v in stroke.items() if k in STYLE_KEYS}


def test_the_payload_sends_line_styles_as_keywords_and_numbers() -> None:
    outline, star = json.loads(editor_payload(load_svg(STYLED)))["strokes"]
    assert styles_of(outline) == {
        "linecap": "butt",
        "linejoin": "miter",
        "miter_limit": 10.0,
        "dashes": [12.0, 6.0],  # canvas px, as the width
        "dash_offset": 4.0,
    }
    assert styles_of(star) == {"linecap": "butt", "linejoin": "miter", "fill_rule": "evenodd"}  # SVG's defaults
    plain = STYLED.replace('stroke-linecap="butt" stroke-linejoin="miter"', 'stroke-linecap="round"')
    plain = plain.replace('stroke-dasharray="6 3"', 'stroke-linejoin="round"')
    assert styles_of(json.loads(editor_payload(load_svg(plain)))["strokes"][0]) == {"miter_limit": 10.0}


def test_hostile_line_styles_never_reach_the_payload() -> None:
    sketch = load_svg(STYLED)
    hostile = replace(
        sketch,
        linecaps=np.array(['"><script>x()</script>', "ROUND"], dtype=object),
        linejoins=np.array([b"miter", "javascript:x()"], dtype=object),
        fill_rules=np.array(["evenodd ", 1], dtype=object),
        miter_limits=np.array([10**400, 0.5], dtype=object),
        dashes=((1.0, np.inf, np.nan, 2.0), ("1", "<b>")),
        dash_offsets=np.array([np.inf, 1.0]),
    )
    payload = editor_payload(hostile)
    assert not any(word in payload.lower() for word in ("script", "javascript", "<b>", "nan", "infinity", "round"))
    assert all(not STYLE_KEYS & set(s) for s in json.loads(payload)["strokes"])
    odd = replace(sketch, dashes=((1.0, 2.0, 3.0) * 22, ()), dash_offsets=np.array([-1.0, 0.0]))
    strokes = json.loads(editor_payload(odd))["strokes"]  # 33 values the loader doubled: sent once, as written
    assert strokes[0]["dashes"] == [1.0, 2.0, 3.0] * 11 and strokes[0]["dash_offset"] == -1.0


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The app with the tiny prior and the tiny settings (64 px, 4 frames, 6 steps)."""
    with serve(tmp_path_factory.mktemp("results"), TINY) as running:
        yield running


@pytest.mark.browser
def test_an_uploaded_sketchs_line_styles_survive_the_editor_and_the_run(browser, server, tmp_path) -> None:
    page = browser.new_page(viewport={"width": 1280, "height": 1000})
    open_editor(page, server[0])
    path = tmp_path / "styled.svg"
    path.write_text(STYLED, encoding="utf-8")
    page.locator("#upload input[type=file]").set_input_files(str(path))
    expect(page.locator("#sketch-info .ls-message")).to_contain_text("2 strokes", timeout=WAIT)
    box = page.locator("#sketch-editor svg.ls-canvas").bounding_box()  # one stroke drawn here: round, solid
    page.mouse.move(box["x"] + box["width"] * 0.8, box["y"] + box["height"] * 0.6)
    page.mouse.down()
    for i in range(1, 8):
        page.mouse.move(box["x"] + box["width"] * 0.8, box["y"] + box["height"] * (0.6 + 0.04 * i))
    page.mouse.up()
    expect(page.locator("#sketch-info .ls-message")).to_contain_text("3 strokes", timeout=WAIT)
    page.locator("#prompt textarea").fill("It moves.")
    page.locator("#run").click()
    link = page.locator("#share-link textarea, #share-link input").first
    expect(link).to_have_value(re.compile(r"/a/[A-Za-z0-9_-]{22}\.svg$"), timeout=90_000)
    result_id = link.input_value().rsplit("/", 1)[1][: -len(".svg")]
    page.close()
    svg = etree.parse(server[1].store.root / result_id / "animation.svg").getroot()
    styles = [
        {k: v for k, v in p.attrib.items() if k not in ("d", "stroke", "fill")} for p in svg.iter(f"{SVG_NS}path")
    ]
    assert styles[0] == {
        "stroke-width": "3",
        "stroke-linecap": "butt",
        "stroke-linejoin": "miter",
        "stroke-miterlimit": "10",
        "stroke-dasharray": "6 3",
        "stroke-dashoffset": "2",
    }
    assert styles[1] == {"fill-rule": "evenodd"}
    assert set(styles[2]) == {"stroke-width"}  # the group's round caps and joins, solid, non-zero
