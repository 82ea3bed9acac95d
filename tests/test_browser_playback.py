"""The animated SVGs play in a real browser (Debian's chromium via Playwright).

The SMIL clock is paused and set with ``svg.pauseAnimations()`` / ``setCurrentTime()``; the CSS
variant's animations are paused and set through ``document.getAnimations()``. The rendered path is
read back from ``getComputedStyle(path).d``, which Chromium reports with the animation applied,
and compared with the keyframes the file was written from.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from livesketch import Animation, load_svg

pytestmark = pytest.mark.browser

READ_AT = """(t) => {
  const svg = document.querySelector('svg');
  svg.pauseAnimations();
  svg.setCurrentTime(t);
  return Array.from(document.querySelectorAll('path'), p => getComputedStyle(p).d);
}"""


CSS_READ_AT = """(t) => {
  for (const a of document.getAnimations()) { a.pause(); a.currentTime = t * 1000; }
  return Array.from(document.querySelectorAll('path'), p => getComputedStyle(p).d);
}"""


def rendered_numbers(d: str) -> np.ndarray:
    return np.array([float(v) for v in re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", d)])


def expected_numbers(animation: Animation, frame: np.ndarray, stroke: int) -> np.ndarray:
    """User-unit numbers of one stroke of a (N, 2) frame, in writing order (closed: first point again)."""
    sketch = animation.sketch
    pts = frame[sketch.offsets[stroke] : sketch.offsets[stroke + 1]]
    if sketch.closed[stroke]:
        pts = np.vstack([pts, pts[:1]])
    return sketch.viewbox.to_user(pts).ravel()


@pytest.fixture()
def animation() -> Animation:
    sketch = load_svg(
        '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256" viewBox="0 0 512 512">'
        '<path d="M 40 40 C 120 0 200 120 280 40" stroke="black" fill="none" stroke-width="6"/>'
        '<path d="M 100 300 L 200 300 L 150 400 Z" stroke="#aa0000" fill="#ffee00"/></svg>'
    )
    shift = np.array([[0, 0], [40, 10], [80, -10], [20, 30]], dtype=float)  # canvas px per frame
    return Animation(sketch, sketch.points[None] + shift[:, None, :], fps=4)


def load_page(browser, svg_text: str):
    page = browser.new_page()
    page.set_content(f"<!doctype html><html><body>{svg_text}</body></html>")
    return page


def test_keyframes_render_at_their_key_times(browser, animation) -> None:
    page = load_page(browser, animation.to_svg())
    try:
        seen = []
        for k in range(animation.num_frames):
            ds = page.evaluate(READ_AT, k / animation.fps)
            for s, d in enumerate(ds):
                np.testing.assert_allclose(
                    rendered_numbers(d), expected_numbers(animation, animation.frames[k], s), atol=0.01
                )
            seen.append(ds)
        assert seen[0] != seen[1]  # the drawing moves
        # Linear interpolation halfway between keyframes 1 and 2 (same command structure in both).
        middle = page.evaluate(READ_AT, 1.5 / animation.fps)
        halfway = (animation.frames[1] + animation.frames[2]) / 2
        np.testing.assert_allclose(rendered_numbers(middle[0]), expected_numbers(animation, halfway, 0), atol=0.02)
        # The loop closes: after the last keyframe the path heads back to the first frame.
        closing = page.evaluate(READ_AT, (animation.num_frames - 0.5) / animation.fps)
        back = (animation.frames[-1] + animation.frames[0]) / 2
        np.testing.assert_allclose(rendered_numbers(closing[1]), expected_numbers(animation, back, 1), atol=0.02)
    finally:
        page.close()


def test_discrete_mode_holds_each_frame(browser, animation) -> None:
    page = load_page(browser, animation.to_svg(calc_mode="discrete"))
    try:
        for k in range(animation.num_frames):
            ds = page.evaluate(READ_AT, (k + 0.5) / animation.fps)
            np.testing.assert_allclose(
                rendered_numbers(ds[0]), expected_numbers(animation, animation.frames[k], 0), atol=0.01
            )
    finally:
        page.close()


@pytest.mark.parametrize("writer", ["to_svg", "to_css_svg"])
def test_animation_plays_without_scripting(browser, animation, writer) -> None:
    """Both the SMIL and the CSS-animated SVG move on their own clock."""
    page = load_page(browser, getattr(animation, writer)())
    try:
        first = page.evaluate("() => getComputedStyle(document.querySelector('path')).d")
        page.wait_for_timeout(300)
        later = page.evaluate("() => getComputedStyle(document.querySelector('path')).d")
        assert first != later
    finally:
        page.close()


@pytest.mark.parametrize("calc_mode", ["linear", "discrete"])
def test_css_keyframes_render_at_their_key_times(browser, animation, calc_mode) -> None:
    page = load_page(browser, animation.to_css_svg(calc_mode=calc_mode))
    try:
        assert page.evaluate("document.getAnimations().length") == animation.sketch.num_strokes
        seen = []
        for k in range(animation.num_frames):
            at = (k + (0.5 if calc_mode == "discrete" else 0.0)) / animation.fps  # discrete: mid-hold
            ds = page.evaluate(CSS_READ_AT, at)
            for s, d in enumerate(ds):
                np.testing.assert_allclose(
                    rendered_numbers(d), expected_numbers(animation, animation.frames[k], s), atol=0.01
                )
            seen.append(ds)
        assert seen[0] != seen[1]  # the drawing moves
        if calc_mode == "linear":  # halfway between keyframes, and the loop closing back to frame 0
            middle = page.evaluate(CSS_READ_AT, 1.5 / animation.fps)
            halfway = (animation.frames[1] + animation.frames[2]) / 2
            np.testing.assert_allclose(rendered_numbers(middle[0]), expected_numbers(animation, halfway, 0), atol=0.02)
            closing = page.evaluate(CSS_READ_AT, (animation.num_frames - 0.5) / animation.fps)
            back = (animation.frames[-1] + animation.frames[0]) / 2
            np.testing.assert_allclose(rendered_numbers(closing[1]), expected_numbers(animation, back, 1), atol=0.02)
    finally:
        page.close()
