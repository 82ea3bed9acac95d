"""Hostile and broken SVGs: each is refused with a SketchError or loads with the hostile parts gone.

No output may carry script or input text. The size caps are checked by the work done (elements
read, segments built), not by the clock; how long a refusal takes is `livesketch bench io`'s.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from lxml import etree

from livesketch import SketchError, load_svg, static_animation
from livesketch.svg.path import MAX_SEGMENTS, PathBuilder

SVG_OPEN = (
    '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="256" height="256">'
)
STROKE = '<path d="M 10 10 C 50 50 90 10 130 60" stroke="black" fill="none"/>'
ALLOWED_TAGS = {"svg", "g", "path", "animate"}
ALLOWED_ATTRS = {
    "version",
    "width",
    "height",
    "viewBox",
    "preserveAspectRatio",
    "fill",
    "stroke",
    "stroke-width",
    "stroke-opacity",
    "fill-opacity",
    "stroke-linecap",
    "stroke-linejoin",
    "d",
    "attributeName",
    "dur",
    "repeatCount",
    "calcMode",
    "values",
}
MARKERS = (
    "alert",
    "evil",
    "passwd",
    "javascript",
    "script",
    "foreignObject",
    "href",
    "url(",
    "onload",
    "onbegin",
    "@import",
)


# Strings that only the hostile inputs contain: never echoed, even in warnings.
INPUT_TEXT = ("alert", "evil", "passwd", "javascript", "url(", "@import", "onerror")


def svg(body: str) -> str:
    return f"{SVG_OPEN}{body}</svg>"


def assert_clean(sketch) -> None:
    """The outputs are written from the template only: allowed tags and attributes, no markers."""
    animation = static_animation(sketch, 2)
    for text in (animation.to_svg(), animation.frame_svg(0)):
        for marker in MARKERS:
            assert marker.lower() not in text.lower(), marker
    warnings = " ".join(sketch.warnings).lower()
    for marker in INPUT_TEXT:
        assert marker not in warnings, marker
    root = etree.fromstring(animation.to_svg().encode())
    for element in root.iter():
        assert etree.QName(element).localname in ALLOWED_TAGS
        assert set(element.attrib) <= ALLOWED_ATTRS


CLEANED = {
    "script element": STROKE + "<script>alert('evil')</script>",
    "script in other namespace": STROKE
    + '<html:script xmlns:html="http://www.w3.org/1999/xhtml">alert(1)</html:script>',
    "on* handlers": '<g onload="alert(1)" onclick="alert(2)">'
    + STROKE.replace("<path", '<path onmouseover="alert(3)"')
    + '</g><animate attributeName="d" onbegin="alert(4)" dur="1s"/>',
    "foreignObject": STROKE + '<foreignObject width="100" height="100"><div xmlns="http://www.w3.org/1999/xhtml">'
    '<img src="x" onerror="alert(1)"/></div></foreignObject>',
    "javascript href": '<a href="javascript:alert(1)" xlink:href="javascript:alert(2)">' + STROKE + "</a>",
    "external use": STROKE + '<use href="http://evil.example/x.svg#a" xlink:href="http://evil.example/y.svg#b"/>',
    "external image": STROKE + '<image href="file:///etc/passwd" width="10" height="10"/>',
    "css url and import": "<style>@import url(http://evil.example/a.css); "
    "path { stroke: url(http://evil.example/b) }</style>"
    + STROKE.replace('stroke="black"', 'style="stroke:url(http://evil.example/c); fill:none"'),
    "animate and set retargeting href": STROKE + '<set attributeName="href" to="javascript:alert(1)"/>'
    '<animate attributeName="xlink:href" values="javascript:alert(2)"/>',
    "evil ids and classes": STROKE.replace("<path", '<path id="evil" class="javascript:alert(1)"'),
}


@pytest.mark.parametrize("body", list(CLEANED.values()), ids=list(CLEANED))
def test_hostile_parts_are_dropped(body: str) -> None:
    sketch = load_svg(svg(body))
    assert sketch.num_strokes == 1
    np.testing.assert_allclose(sketch.points[0], [10, 10])
    assert_clean(sketch)


def test_removed_script_is_reported() -> None:
    sketch = load_svg(svg(CLEANED["script element"]))
    assert any("script" in w for w in sketch.warnings)


XXE = (
    """<?xml version="1.0"?>
<!DOCTYPE svg [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>
<svg xmlns="http://www.w3.org/2000/svg"><text>&xxe;</text>"""
    + STROKE
    + "</svg>"
)
LAUGHS = (
    '<?xml version="1.0"?>\n<!DOCTYPE svg [\n<!ENTITY lol "lol">\n'
    + "\n".join(f'<!ENTITY lol{i} "{("&lol" + (str(i - 1) if i > 1 else "") + ";") * 10}">' for i in range(1, 10))
    + ']>\n<svg xmlns="http://www.w3.org/2000/svg"><text>&lol9;</text>'
    + STROKE
    + "</svg>"
)
REFUSED = {
    "XXE": XXE,
    "billion laughs": LAUGHS,
    "plain doctype": '<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" "http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">'
    + svg(STROKE),
    "malformed XML": SVG_OPEN + STROKE + "<g>",
    "not XML at all": "<<<<>>>>",
    "empty string": "",
    "whitespace only": "   \n",
    "empty svg": svg(""),
    "no strokes": svg('<g><text>only text</text><path d="M 1 1"/></g>'),
    "invisible shapes": svg('<path d="M 0 0 L 9 9" fill="none"/>'),
    "not svg root": '<html xmlns="http://www.w3.org/1999/xhtml"><body/></html>',
    "NaN coordinates": svg('<path d="M nan 0 L 10 10" stroke="black"/>'),
    "inf coordinates": svg('<path d="M inf 0 L 10 10" stroke="black"/>'),
    "overflowing number": svg('<path d="M 1e999 0 L 10 10" stroke="black"/>'),
    "1e300 coordinates": svg('<path d="M 1e300 0 L 10 10" stroke="black"/>'),
    "1e300 via transform": svg('<g transform="scale(1e300)">' + STROKE + "</g>"),
    "NaN transform": svg('<g transform="scale(nan)">' + STROKE + "</g>"),
    "1e400 circle radius": svg('<circle cx="0" cy="0" r="1e400" stroke="black"/>'),
    "absurd viewBox": '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1e300 1e300">' + STROKE + "</svg>",
    "zero viewBox": '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 0 10">' + STROKE + "</svg>",
}


@pytest.mark.parametrize("text", list(REFUSED.values()), ids=list(REFUSED))
def test_refused_with_a_one_line_sketch_error(text: str) -> None:
    with pytest.raises(SketchError) as info:
        load_svg(text)
    message = str(info.value)
    assert "\n" not in message and message
    for marker in ("passwd", "lol", "nan", "only text"):
        assert marker not in message


def test_doctype_hidden_by_utf16_encoding_is_refused() -> None:
    text = '<?xml version="1.0" encoding="UTF-16"?>\n<!DOCTYPE svg [<!ENTITY a "b">]>' + svg(STROKE)
    with pytest.raises(SketchError, match="DOCTYPE"):
        load_svg(text.encode("utf-16"))


def test_hundred_thousand_elements_are_refused_at_the_element_cap(monkeypatch) -> None:
    text = svg(STROKE + "<g/>" * 100_000)
    read: list[int] = []
    original = etree.iterparse

    def counted(*args, **kwargs):
        for event in original(*args, **kwargs):
            read.append(1)
            yield event

    monkeypatch.setattr(etree, "iterparse", counted)
    with pytest.raises(SketchError, match="elements"):
        load_svg(text)
    assert len(read) == 20_001  # it stops at the first element over the default cap of 20,000
    monkeypatch.undo()
    # the cap is the caller's to raise
    assert load_svg(svg(STROKE + "<g/>" * 100_000), max_elements=200_000).num_strokes == 1


def test_oversized_input_is_refused(tmp_path) -> None:
    text = svg(STROKE + " " * 2000)
    with pytest.raises(SketchError, match="larger"):
        load_svg(text, max_bytes=1000)
    path = tmp_path / "big.svg"
    path.write_text(text)
    with pytest.raises(SketchError, match="larger"):
        load_svg(path, max_bytes=1000)


def test_deep_nesting_is_refused_without_recursion_error() -> None:
    text = svg("<g>" * 5000 + STROKE + "</g>" * 5000)
    with pytest.raises(SketchError):
        load_svg(text)


def test_huge_path_is_refused_at_the_segment_cap(monkeypatch) -> None:
    text = svg('<path stroke="black" d="M 0 0' + " l 1 1" * 210_000 + '"/>')
    built: list[int] = []
    original = PathBuilder.cubic

    def counted(self, *args):
        built.append(1)
        return original(self, *args)

    monkeypatch.setattr(PathBuilder, "cubic", counted)
    with pytest.raises(SketchError, match="segments"):
        load_svg(text)
    assert len(built) == MAX_SEGMENTS + 1  # it stops at the first segment over the cap


def test_missing_file_is_a_sketch_error(tmp_path) -> None:
    with pytest.raises(SketchError, match="no such file"):
        load_svg(tmp_path / "absent.svg")


def test_error_messages_do_not_echo_markup() -> None:
    text = SVG_OPEN + "<evilTag><path d='M 0 0'/></wrongTag></svg>"
    with pytest.raises(SketchError) as info:
        load_svg(text)
    assert "evil" not in str(info.value) and "wrong" not in str(info.value)
    assert re.search(r"line \d+", str(info.value))
