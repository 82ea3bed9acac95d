"""The Lottie plays what the SVG plays: every frame of the Lottie, drawn by an independent Lottie
renderer, against cairosvg's drawing of the same frame's SVG.

Renderers: rlottie (Samsung's C++ player, PyPI ``rlottie-python``) for the project's examples and
the paper's 20 sketches, and lottie-web's canvas renderer in Chromium (npm ``lottie-web``,
installed by .ci/run) for the examples; one browser page draws all frames of all cases.

Motion: a known transform per frame (rotation, scaling, translation) plus a travelling wave that
moves every point differently, so each vertex and tangent is keyframed. Variants add colours,
opacities and fills (closed and open strokes), and one document whose viewBox is letterboxed by
its preserveAspectRatio. Bounds (the issue's): mean absolute error over the inked pixels (dark in
either image) <= 0.05 and fewer than 1 % of the frame's pixels off by more than 0.25 (values in
[0, 1], RGB on white). What remains is anti-aliasing along stroke edges: measured worst frames are
listed in docs/benchmarks.md ("Lottie checks").
"""

from __future__ import annotations

import base64
import io
from dataclasses import replace
from pathlib import Path

import cairosvg
import numpy as np
import pytest
from conftest import shared_sketch_paths
from PIL import Image

import livesketch
from livesketch import Animation, Sketch, load_svg
from livesketch.export import svg

EXAMPLES = sorted((Path(livesketch.__file__).parent / "examples").glob("*.svg"))
FRAMES = 8
MAE_BOUND = 0.05
OFF_BOUND = 0.01


def known_motion(sketch: Sketch, count: int = FRAMES) -> Animation:
    """Rotation up to 0.2 rad, scaling by 1 +- 0.1, a 10 px circle, and a 4 px travelling wave."""
    centre = sketch.points.mean(axis=0)
    frames = []
    for k in range(count):
        phase = 2 * np.pi * k / count
        angle, scale = 0.2 * np.sin(phase), 1 + 0.1 * np.cos(phase)
        rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        points = (sketch.points - centre) @ rot.T * scale + centre + [10 * np.sin(phase), 5 * np.cos(phase)]
        points[:, 0] += 4 * np.sin(phase + sketch.points[:, 1] / 30)
        frames.append(points)
    return Animation(sketch, np.stack(frames), fps=8)


def coloured(sketch: Sketch) -> Sketch:
    """Every stroke its own hue, width and opacity."""
    s = np.arange(sketch.num_strokes)
    hue = s / max(1, sketch.num_strokes) * 2 * np.pi
    colors = 0.5 + 0.45 * np.stack([np.cos(hue), np.cos(hue + 2.1), np.cos(hue + 4.2)], axis=1)
    return replace(sketch, colors=colors, widths=sketch.widths * (1 + s % 3 * 0.5), opacities=np.where(s % 2, 0.6, 1.0))


def filled(sketch: Sketch) -> Sketch:
    """Every other stroke filled (open strokes fill as if closed, as SVG does), some half-transparent."""
    s = np.arange(sketch.num_strokes)
    fills = np.stack([0.9 - 0.5 * (s % 3 == 0), 0.6 + 0.3 * (s % 2), 0.2 + 0.6 * (s % 3 == 1)], axis=1)
    return replace(sketch, fills=fills, fill_opacities=np.where(s % 2 == 0, np.where(s % 4 == 0, 1.0, 0.5), 0.0))


def letterboxed() -> Sketch:
    return load_svg(
        '<svg xmlns="http://www.w3.org/2000/svg" width="300" height="200" viewBox="20 10 100 100" '
        'preserveAspectRatio="xMinYMid meet">'
        '<path d="M 30 30 C 60 0 90 60 110 30" stroke="#336699" stroke-width="4" fill="none"/>'
        '<path d="M 40 60 L 100 60 L 70 100 Z" stroke="#000" stroke-width="2" fill="#ffcc00"/></svg>'
    )


def cases(paths: list[Path]) -> dict[str, Animation]:
    out = {p.stem: known_motion(load_svg(p)) for p in paths}
    if paths:
        first = load_svg(paths[0])
        out[f"{paths[0].stem}+colours"] = known_motion(coloured(first))
        out[f"{paths[0].stem}+fills"] = known_motion(filled(coloured(first)))
    return out


def size_of(animation: Animation, longest: int = 256) -> tuple[int, int]:
    vb = animation.sketch.viewbox
    scale = longest / max(vb.doc_width, vb.doc_height)
    return round(vb.doc_width * scale), round(vb.doc_height * scale)


def on_white(image: Image.Image) -> np.ndarray:
    rgba = image.convert("RGBA")
    canvas = Image.new("RGBA", rgba.size, "white")
    canvas.alpha_composite(rgba)
    return np.asarray(canvas.convert("RGB"), dtype=np.float64) / 255


def premultiplied_on_white(image: Image.Image) -> np.ndarray:
    """rlottie hands back premultiplied RGBA (colour already scaled by alpha): over white that is
    ``colour + (1 - alpha)``."""
    rgba = np.asarray(image, dtype=np.float64) / 255
    return rgba[..., :3] + (1 - rgba[..., 3:])


def cairo_frame(animation: Animation, k: int, width: int, height: int) -> np.ndarray:
    text = svg.frame_svg(animation.sketch, animation.frames[k])
    png = cairosvg.svg2png(bytestring=text.encode(), output_width=width, output_height=height, background_color="white")
    return on_white(Image.open(io.BytesIO(png)))


def difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(mean absolute error over the pixels inked in either image, fraction of all pixels off by > 0.25)."""
    error = np.abs(a - b).mean(axis=-1)
    inked = (a.min(axis=-1) < 0.98) | (b.min(axis=-1) < 0.98)
    assert inked.sum() > 100, "nothing drawn"
    return float(error[inked].mean()), float((error > 0.25).mean())


def check_all_frames(animation: Animation, frames: list[np.ndarray], label: str) -> float:
    """Assert both bounds on every frame; return the worst MAE."""
    assert len(frames) == animation.num_frames
    worst = 0.0
    for k, image in enumerate(frames):
        mae, off = difference(image, cairo_frame(animation, k, image.shape[1], image.shape[0]))
        assert mae <= MAE_BOUND and off < OFF_BOUND, (
            f"{label} frame {k}: MAE {mae:.4f}, {off:.2%} of pixels off by > 0.25"
        )
        worst = max(worst, mae)
    return worst


def rlottie_frames(animation: Animation) -> list[np.ndarray]:
    rlottie = pytest.importorskip(
        "rlottie_python", reason="rlottie-python is not installed (pip install -r requirements.txt)"
    )
    width, height = size_of(animation)
    player = rlottie.LottieAnimation.from_data(livesketch.export.lottie.to_json(animation))
    return [
        premultiplied_on_white(player.render_pillow_frame(frame_num=k, width=width, height=height))
        for k in range(animation.num_frames)
    ]


def test_moving_frames_really_differ() -> None:
    """The comparison is not vacuous: one frame against the next is far outside the bounds."""
    animation = known_motion(load_svg(EXAMPLES[0]))
    a, b = (cairo_frame(animation, k, 256, 256) for k in (0, 2))
    assert difference(a, b)[0] > 3 * MAE_BOUND


@pytest.mark.parametrize(
    "name, animation", list(cases(EXAMPLES).items()) + [("letterboxed", known_motion(letterboxed()))]
)
def test_rlottie_draws_the_examples_like_cairosvg(name: str, animation: Animation) -> None:
    check_all_frames(animation, rlottie_frames(animation), name)


def test_rlottie_draws_the_papers_sketches_like_cairosvg() -> None:
    paths = shared_sketch_paths()
    if not paths:
        pytest.skip("the paper's sketches (../shared/sketches/livesketch) are not here")
    worst = {
        name: check_all_frames(animation, rlottie_frames(animation), name) for name, animation in cases(paths).items()
    }
    assert len(worst) == len(paths) + 2


LOTTIE_WEB_FRAMES = """async ([data, width, height, times]) => {
  const box = document.getElementById('box');
  box.style.width = width + 'px';
  box.style.height = height + 'px';
  const anim = lottie.loadAnimation({container: box, renderer: 'canvas', loop: true, \
autoplay: false, animationData: data});
  if (!anim.isLoaded) await new Promise(done => anim.addEventListener('DOMLoaded', done));
  const frames = [];
  for (const t of times ?? Array.from({length: anim.totalFrames}, (_, k) => k)) {
    anim.goToAndStop(t, true);
    frames.push(box.querySelector('canvas').toDataURL('image/png'));
  }
  anim.destroy();
  return frames;
}"""


def lottie_web_frames(page, data: dict, width: int, height: int, times: list[float] | None = None) -> list[np.ndarray]:
    """lottie-web's canvas at each frame time (every whole frame by default), over white."""
    urls = page.evaluate(LOTTIE_WEB_FRAMES, [data, width, height, times])
    return [on_white(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1])))) for url in urls]


@pytest.fixture(scope="module")
def lottie_page(browser, npm_file):
    """One page with lottie-web (canvas renderer) loaded; console errors are collected."""
    page = browser.new_page(device_scale_factor=1)
    page.errors = []
    page.on("console", lambda msg: page.errors.append(msg.text) if msg.type == "error" else None)
    page.on("pageerror", lambda exc: page.errors.append(str(exc)))
    page.set_content('<!doctype html><html><body style="margin:0"><div id="box"></div></body></html>')
    page.add_script_tag(path=str(npm_file("lottie-web/build/player/lottie_canvas.min.js")))
    yield page
    page.close()


@pytest.mark.browser
def test_lottie_web_draws_the_examples_like_cairosvg(lottie_page) -> None:
    all_cases = cases(EXAMPLES) | {"letterboxed": known_motion(letterboxed())}
    for name, animation in all_cases.items():
        width, height = size_of(animation, 384)  # lottie-web anti-aliases edges a little differently: not too small
        frames = lottie_web_frames(lottie_page, animation.to_lottie(), width, height)
        assert frames[0].shape[:2] == (height, width)
        check_all_frames(animation, frames, f"lottie-web {name}")
    assert lottie_page.errors == []


@pytest.mark.browser
def test_lottie_web_holds_discrete_frames_and_interpolates_linear_ones(lottie_page) -> None:
    """Half-way between frames, the discrete (hold) Lottie still shows frame k, as the SMIL flipbook;
    the linear one has moved on (and closes the loop from the last frame back to frame 0)."""
    animation = known_motion(load_svg(EXAMPLES[0]))
    halfway = [k + 0.5 for k in range(animation.num_frames)]
    held = lottie_web_frames(lottie_page, animation.to_lottie(calc_mode="discrete"), 384, 384, halfway)
    check_all_frames(animation, held, "lottie-web discrete")
    moving = lottie_web_frames(lottie_page, animation.to_lottie(), 384, 384, halfway)
    between = Animation(animation.sketch, (animation.frames + np.roll(animation.frames, -1, axis=0)) / 2, fps=8)
    assert (
        difference(cairo_frame(animation, 0, 384, 384), cairo_frame(between, 0, 384, 384))[0] > 3 * MAE_BOUND
    )  # it tells them apart
    check_all_frames(between, moving, "lottie-web linear, half-way")  # the mean of two frames' points
    assert lottie_page.errors == []


PLAYING = """async (data) => {
  const box = document.getElementById('box');
  box.style.width = '256px';
  box.style.height = '256px';
  const anim = lottie.loadAnimation({container: box, renderer: 'canvas', loop: true, \
autoplay: true, animationData: data});
  if (!anim.isLoaded) await new Promise(done => anim.addEventListener('DOMLoaded', done));
  const canvas = box.querySelector('canvas');
  const seen = [];
  for (let i = 0; i < 2; i++) {
    await new Promise(done => setTimeout(done, 300));
    seen.push([anim.currentFrame, canvas.toDataURL('image/png')]);
  }
  anim.destroy();
  return seen;
}"""


@pytest.mark.browser
def test_lottie_web_plays_it(lottie_page) -> None:
    """Played on its own clock (autoplay), two moments show different frames, without an error."""
    (t0, first), (t1, second) = lottie_page.evaluate(PLAYING, known_motion(load_svg(EXAMPLES[0])).to_lottie())
    assert t1 != t0 and first != second
    assert lottie_page.errors == []
