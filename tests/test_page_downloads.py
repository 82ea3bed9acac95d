"""What a result offers and the page's small signals, without a browser: the GIF and MP4 at the
sketch's own size (or the size picked), the CSS-animated SVG beside the SMIL one, a result stored
before that existed kept, the Video size choice checked, the prompt error marked for clearing."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest
from lxml import etree
from PIL import Image
from serving import RUN_FORM

import livesketch
from livesketch.webapp import views
from livesketch.webapp.config import TINY, AppConfig
from livesketch.webapp.forms import FormError, RunForm
from livesketch.webapp.results import ResultStore, export_side

SVG_NS = "{http://www.w3.org/2000/svg}"


def drawing(width: float, height: float) -> livesketch.Sketch:
    """Two strokes in a ``width`` x ``height`` document."""
    strokes = "".join(
        f'<path d="M {width * a} {height * 0.2} C {width * 0.4} {height * 0.3} {width * 0.6} {height * 0.7} '
        f'{width * 0.8} {height * b}" stroke="black" fill="none" stroke-width="2"/>'
        for a, b in ((0.1, 0.9), (0.3, 0.6))
    )
    return livesketch.load_svg(
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}">{strokes}</svg>'
    )


def moving(sketch: livesketch.Sketch, frames: int = 3) -> livesketch.Animation:
    still = livesketch.static_animation(sketch, frames)
    shift = np.arange(frames, dtype=float)[:, None, None] * np.array([4.0, 0.0])
    return livesketch.Animation(sketch, still.frames + shift, fps=8)


def video_sizes(stored) -> tuple[tuple[int, int], tuple[int, int]]:
    """(width, height) of the stored GIF and of the stored MP4's first frame."""
    gif = Image.open(stored.directory / "animation.gif").size
    height, width = iio.imread(stored.directory / "animation.mp4", index=0).shape[:2]
    return gif, (width, height)


@pytest.mark.parametrize(
    "doc, picked, expected",
    [
        ((224, 224), None, (224, 224)),  # the sketch's own size, as its SVG, Lottie and embed code have it
        ((224, 224), 512, (512, 512)),  # the size picked
        ((300, 150), None, (300, 150)),
        ((3000, 3000), None, (1024, 1024)),  # the largest the page offers caps the sketch's own
        ((8, 8), None, (16, 16)),  # the smallest a video may be
    ],
)
def test_the_gif_and_mp4_are_the_sketch_size_unless_another_is_picked(tmp_path, doc, picked, expected):
    stored = ResultStore(tmp_path).save(moving(drawing(*doc)), export_size=picked)
    assert video_sizes(stored) == (expected, expected)
    assert export_side(moving(drawing(*doc)), picked) == max(expected)


def test_a_result_offers_the_css_animated_svg_beside_the_smil_one(tmp_path):
    animation = moving(drawing(224, 224))
    stored = ResultStore(tmp_path).save(animation)
    names = [path.name for path in stored.downloads()]
    assert names[:2] == ["animation.svg", "animation_css.svg"]
    css = etree.fromstring((stored.directory / "animation_css.svg").read_bytes())
    assert css.get("width") == "224" and css.findall(f".//{SVG_NS}animate") == []
    style = css.find(f"{SVG_NS}style").text
    paths = css.findall(f".//{SVG_NS}path")
    assert len(paths) == 2 and style.count("@keyframes") == 2
    assert all(f"#{p.get('id')}{{animation:" in style for p in paths)
    assert (stored.directory / "animation_css.svg").read_text() == animation.to_css_svg()
    html = views.download_links(stored.id, "horse", names)
    assert f'href="/a/{stored.id}/horse-animation_css.svg" download="horse-animation_css.svg"' in html


def test_a_result_stored_before_the_css_svg_is_kept_and_lists_what_it_has(tmp_path):
    stored = ResultStore(tmp_path).save(moving(drawing(224, 224)))
    (stored.directory / "animation_css.svg").unlink()
    (tmp_path / "a" / ("C" * 22)).mkdir()  # a folder missing what every result has: debris
    again = ResultStore(tmp_path)  # a restart
    kept = again.get(stored.id)
    assert kept is not None and not (tmp_path / "a" / ("C" * 22)).exists()
    names = [path.name for path in kept.downloads()]
    assert "animation_css.svg" not in names and "animation.svg" in names
    assert "animation_css" not in views.download_links(kept.id, "sketch", names)


def form(**changed) -> RunForm:
    return RunForm(**{**RUN_FORM, "svg": "<svg/>", **changed})


def test_the_video_size_choice_is_the_sketch_size_or_one_offered(tmp_path):
    config = AppConfig(prior=TINY, results_dir=tmp_path, device="cpu")
    assert form().request(config, None).export_size is None  # the default: the sketch's own
    assert form(video_size="sketch").request(config, None).export_size is None
    assert form(video_size="1024").request(config, None).export_size == 1024
    for wrong in ("2048", 512, None, "16"):
        with pytest.raises(FormError, match="Video size must be"):
            form(video_size=wrong).request(config, None)


def test_the_empty_prompt_message_names_its_control(tmp_path):
    config = AppConfig(prior=TINY, results_dir=tmp_path, device="cpu")
    with pytest.raises(FormError) as refused:
        form(prompt="  ").request(config, None)
    assert refused.value.field == "prompt"
    assert 'data-field="prompt"' in views.message(str(refused.value), "error", field=refused.value.field)
    assert "data-field" not in views.message("x", "error", field="<b>")  # only the page's own control names
