"""Outputs keep a scene's groups: <g id> in the SMIL, CSS and per-frame SVGs, one Lottie layer per
group, each group's motion in the evaluation; nothing of a hostile id reaches an output raw."""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import pytest
from lxml import etree
from test_lottie_render import check_all_frames, rlottie_frames

import livesketch
from livesketch.bench.scenes import compose
from livesketch.cli import main
from livesketch.metrics import evaluate

EXAMPLES = Path(__file__).resolve().parents[1] / "livesketch" / "examples"
SVG = "{http://www.w3.org/2000/svg}"
HOSTILE = '"><script>alert(1)</script>'


@pytest.fixture(scope="module")
def scene() -> livesketch.Sketch:
    cat, fish = (livesketch.load_svg(EXAMPLES / f"{n}.svg") for n in ("cat", "fish"))
    return compose(cat, fish, ("cat", "fish"))


def moving(scene: livesketch.Sketch, frames: int = 4) -> livesketch.Animation:
    """The cat moving right 6 px a frame, the fish growing about its centre."""
    out = np.repeat(scene.points[None], frames, axis=0)
    groups = dict(scene.groups())
    cat, fish = scene.point_index(groups["cat"]), scene.point_index(groups["fish"])
    out[:, cat, 0] += 6.0 * np.arange(frames)[:, None]
    centre = scene.points[fish].mean(axis=0)
    out[:, fish] = centre + (scene.points[fish] - centre) * (1 + 0.1 * np.arange(frames))[:, None, None]
    return livesketch.Animation(scene, out, fps=4.0)


def paths_by_group(text: str) -> dict[str | None, int]:
    root = etree.fromstring(text.encode())
    counts: dict[str | None, int] = {}
    for path in root.iter(f"{SVG}path"):
        named = [g.get("id") for g in path.iterancestors(f"{SVG}g") if g.get("id")]
        key = named[-1] if named else None
        counts[key] = counts.get(key, 0) + 1
    return counts


@pytest.mark.parametrize("writer", ["to_svg", "to_css_svg", "frame"])
def test_every_svg_writes_each_groups_paths_inside_its_g(scene, writer):
    animation = moving(scene)
    text = animation.frame_svg(1) if writer == "frame" else getattr(animation, writer)()
    assert paths_by_group(text) == {"cat": 19, "fish": 7}
    back = livesketch.load_svg(text) if writer == "frame" else livesketch.load_animation(text).sketch
    assert back.group_names == ("cat", "fish")


def test_an_animated_scene_reads_back_with_its_groups_and_frames(scene):
    animation = moving(scene)
    back = livesketch.load_animation(animation.to_svg())
    assert np.array_equal(back.sketch.stroke_groups, scene.stroke_groups)
    assert np.abs(back.frames - animation.frames).max() < 0.01


def test_strokes_in_no_group_stay_outside_any_named_g():
    svg = (
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><path d="M 1 1 L 9 9" stroke="black"/>'
        '<g id="a"><path d="M 20 1 L 29 9" stroke="black"/></g><path d="M 40 1 L 49 9" stroke="black"/></svg>'
    )
    text = livesketch.static_animation(livesketch.load_svg(svg), 2).to_svg()
    assert paths_by_group(text) == {None: 2, "a": 1}
    assert text.index("M 1") < text.index('<g id="a">') < text.index("M 40")  # the drawing order is kept


def test_an_ungrouped_sketch_writes_no_group():
    animation = livesketch.static_animation(livesketch.load_svg(EXAMPLES / "cat.svg"), 2)
    assert "<g id" not in animation.to_svg() and "<g id" not in animation.frame_svg(0)
    assert [layer["nm"] for layer in animation.to_lottie()["layers"]] == ["sketch"]


def test_the_lottie_has_one_layer_per_group_that_plays_like_the_svg(scene):
    animation = moving(scene)
    data = animation.to_lottie()
    assert [(layer["nm"], len(layer["shapes"]), layer["ind"]) for layer in data["layers"]] == [
        ("fish", 7, 1),
        ("cat", 19, 2),
    ]
    check_all_frames(animation, rlottie_frames(animation), "grouped scene")


def hostile_scene() -> livesketch.Sketch:
    ids = [HOSTILE, 'it\'s "quoted"', "<b>", "cat", "cat"]
    body = "".join(
        f'<g id="{html.escape(name)}"><path d="M {10 + 15 * k} 10 L {15 + 15 * k} 60" stroke="black"/></g>'
        for k, name in enumerate(ids)
    )
    return livesketch.load_svg(f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">{body}</svg>')


def test_hostile_ids_reach_no_output_raw(tmp_path):
    sketch = hostile_scene()
    assert sketch.group_names == ("script-alert-1-script", "it-s-quoted", "b", "cat", "cat-2")
    frames = np.repeat(sketch.points[None], 3, axis=0) + np.arange(3)[:, None, None]
    written = livesketch.Animation(sketch, frames).save(tmp_path, css=True, dotlottie=True, gif=False, mp4=False)
    texts = [p.read_text() for key, p in written.items() if key in ("svg", "css", "lottie")]
    texts += [p.read_text() for p in sorted(written["frames"].glob("*.svg"))]
    for text in texts:
        assert "<script" not in text and "alert(1)" not in text and "it's" not in text and "<b>" not in text
    layers = json.loads(written["lottie"].read_text())["layers"]
    assert sorted(layer["nm"] for layer in layers) == sorted(sketch.group_names)


def test_eval_reports_each_groups_motion(scene, tmp_path, capsys):
    animation = moving(scene, 6)
    row = evaluate(animation)
    assert [(g["id"], g["motion"]) for g in row["groups"]] == [("cat", "right"), ("fish", "growing")]
    assert "moves" in row["groups"][0]["summary"] and "grows" in row["groups"][1]["summary"]
    assert "cat: moves" in livesketch.metrics.describe_motion(animation)
    path = animation.write_svg(tmp_path / "animation.svg")
    assert main(["eval", str(path), "--no-models"]) == 0
    out = capsys.readouterr().out
    assert "group cat: moving to the right;" in out and "group fish: growing;" in out


def test_the_page_takes_a_grouped_sketch_as_one_drawing(scene, tmp_path):
    from livesketch.webapp.sketches import describe, editor_payload, read_upload

    path = tmp_path / "scene.svg"
    path.write_text(livesketch.static_animation(scene, 1).frame_svg(0))
    uploaded = read_upload(path, 5_000_000)
    assert uploaded.group_names == ("cat", "fish")
    payload = json.loads(editor_payload(uploaded))
    assert len(payload["strokes"]) == 26 and "cat" not in json.dumps(payload)  # the editor gets strokes only
    assert "26 strokes" in describe(uploaded)
