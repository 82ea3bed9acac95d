"""Read back the CSS-animated SVG livesketch writes (:mod:`livesketch.export.css`).

Its ``<style>`` maps each path id to ``@keyframes`` of ``d: path("...")`` at evenly spaced
offsets, played ``linear`` or ``step-end`` over one duration. :func:`keyframes_as_smil` turns that
into the equivalent SMIL ``<animate>`` on each path (linear: all keyframes, the closing repeat
included; step-end: the keyframes before 100 %, as a discrete flipbook), so
:func:`livesketch.load_animation` reads both kinds of file with one reader. Only this exact shape
of stylesheet is understood: once it animated a path, the ``<style>`` elements are dropped (the
loader would otherwise warn that it ignored them); any other stylesheet is left alone.
"""

from __future__ import annotations

import re

from lxml import etree

from livesketch.errors import SketchError

_SVG = "{http://www.w3.org/2000/svg}"
_NAME = r"ls[0-9a-f]{8}-\d+"
_NUMBER = r"\d+(?:\.\d+)?"
_BLOCK = re.compile(r"@keyframes\s+(" + _NAME + r")\s*\{((?:\s*" + _NUMBER + r"%\s*\{[^{}]*\})*)\s*\}")
_STEP = re.compile(r"(" + _NUMBER + r")%\s*\{\s*d\s*:\s*path\(\s*\"([^\"]*)\"\s*\)\s*\}")
_RULE = re.compile(
    r"#("
    + _NAME
    + r")\s*\{\s*animation\s*:\s*("
    + _NAME
    + r")\s+("
    + _NUMBER
    + r")s\s+(linear|step-end)\s+infinite\s*\}"
)


def keyframes_as_smil(root: etree._Element) -> None:
    """Add an ``<animate attributeName="d">`` to every path the document's CSS keyframes animate."""
    styles = list(root.iter(f"{_SVG}style"))
    text = "".join("".join(style.itertext()) for style in styles)
    if "@keyframes" not in text:
        return
    blocks = {name: _STEP.findall(body) for name, body in _BLOCK.findall(text)}
    rules = {target: (name, dur, timing) for target, name, dur, timing in _RULE.findall(text)}
    converted = False
    for path in root.iter(f"{_SVG}path"):
        rule = rules.get(path.get("id") or "")
        if rule is None or rule[0] not in blocks or any(child.tag == f"{_SVG}animate" for child in path):
            continue
        name, dur, timing = rule
        steps = blocks[name]
        offsets = [float(offset) for offset, _ in steps]
        count = len(steps) - 1
        if count < 1 or any(abs(offset - 100.0 * k / count) > 1e-3 for k, offset in enumerate(offsets)):
            raise SketchError(
                "the SVG's CSS keyframes are not evenly spaced from 0% to 100%; export the animation again"
            )
        values = [d for _, d in steps]
        discrete = timing == "step-end"
        etree.SubElement(
            path,
            f"{_SVG}animate",
            attributeName="d",
            dur=f"{dur}s",
            calcMode="discrete" if discrete else "linear",
            values=";".join(values[:-1] if discrete else values),
        )
        converted = True
    if converted:
        for style in styles:
            style.getparent().remove(style)
