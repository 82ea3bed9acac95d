"""``livesketch eval`` on files and OUT_DIRs, the pictures animate writes, and the paper suite (tiny prior)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import SHARED_SKETCHES
from lxml import etree

import livesketch
from livesketch.cli import main
from livesketch.metrics.pictures import motion_chart_svg, onion_svg
from livesketch.metrics.suite import Suite, paper_animate, paper_sketches

FISH = "livesketch/examples/fish.svg"


def sliding(dx: float, frames: int = 8) -> livesketch.Animation:
    sketch = livesketch.load_svg(FISH)
    return livesketch.Animation(sketch, sketch.points[None] + np.arange(frames)[:, None, None] * np.array([dx, 0.0]))


def test_table_json_and_plot_for_many_files(tmp_path, capsys):
    paths = [sliding(dx).write_svg(tmp_path / f"a{i}.svg") for i, dx in enumerate((-1.0, -3.0))]
    assert main(["eval", *map(str, paths), "--no-models", "--plot"]) == 0
    out = capsys.readouterr().out
    assert "still" in out and "mean" in out and "± s.e." in out
    assert "moves 3% of the canvas to the left, jitter low" in out  # 7 px of 256
    for name in ("a0.motion.svg", "a0.onion.svg", "a1.motion.svg", "a1.onion.svg"):
        assert etree.fromstring((tmp_path / name).read_bytes()).tag.endswith("svg")
    assert main(["eval", *map(str, paths), "--no-models", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["count"] == 2 and result["mean"]["translation_px"] == pytest.approx([-14.0, 0.0], abs=0.02)
    assert result["stderr"]["translation_max_px"] == pytest.approx(7.0, abs=0.02)  # sd of (7, 21) / sqrt(2)


def test_errors_are_one_line(tmp_path, capsys):
    assert main(["eval", str(tmp_path / "nothing.svg"), "--no-models"]) == 2
    assert main(["eval", "--no-models"]) == 2
    assert main(["eval", "--suite", "paper", "--sketches", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("livesketch: error:") for line in err)


def test_pictures_are_our_own_svg():
    animation = sliding(2.0)
    chart = motion_chart_svg(animation.frames, {"local": [3.0, 2.0, 1.0], "<script>": [1.0, 2.0]})
    root = etree.fromstring(chart.encode())
    assert len(root.findall(".//{http://www.w3.org/2000/svg}polyline")) == 2 + 1 + 1 + 2
    assert "script" not in chart and "loss 2 over steps" in chart
    onion = etree.fromstring(onion_svg(animation.sketch, animation.frames).encode())
    layers = onion.findall(".//{http://www.w3.org/2000/svg}g[@opacity]")
    assert len(layers) == 8 and [float(g.get("opacity")) for g in layers] == sorted(
        float(g.get("opacity")) for g in layers
    )
    assert float(layers[-1].get("opacity")) == 1.0


@pytest.mark.skipif(not SHARED_SKETCHES.is_dir(), reason=f"the paper's sketches are not at {SHARED_SKETCHES}")
def test_paper_suite_with_the_tiny_prior_is_resumable(tmp_path, capsys):
    from livesketch.prior import make_tiny

    shared_sketch_dir = SHARED_SKETCHES
    pairs = paper_sketches(shared_sketch_dir)
    assert len(pairs) == 20 and all(isinstance(prompt, str) and prompt for _, prompt in pairs)
    pairs = paper_sketches(shared_sketch_dir, ["cat2_16_scaled1"])
    assert [(p.name, prompt) for p, prompt in pairs] == [("cat2_16_scaled1.svg", "The cat is playing.")]
    calls = []
    animate = paper_animate(str(make_tiny(tmp_path / "tiny")), 1, "cpu", frames=8, size=64)

    def counted(sketch, prompt, folder):
        calls.append(sketch.stem)
        return animate(sketch, prompt, folder)

    out = tmp_path / "suite"
    first = Suite(out, counted).run(pairs)
    assert calls == ["cat2_16_scaled1"] and first["count"] == 1
    for name in ("animation.svg", "run.json", "motion.svg", "onion.svg", "eval.json"):
        assert (out / "cat2_16_scaled1" / name).is_file(), name
    assert "loss, local pass" in (out / "cat2_16_scaled1" / "motion.svg").read_text()  # animate drew the pictures
    assert "still" in (out / "results.txt").read_text() and json.loads((out / "results.json").read_text())["count"] == 1
    again = Suite(out, counted).run(pairs)  # resumed: nothing is animated again
    assert calls == ["cat2_16_scaled1"] and again["rows"] == first["rows"]
    # an OUT_DIR evaluates with the prompt from its run.json
    assert main(["eval", str(out / "cat2_16_scaled1"), "--no-models", "--json"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["prompt"] == "The cat is playing." and row["frames"] == 8


def test_web_result_keeps_the_pictures_and_says_the_motion(tmp_path):
    from livesketch.metrics import describe_motion
    from livesketch.webapp import views
    from livesketch.webapp.results import ResultStore

    animation = sliding(-4.0)
    stored = ResultStore(tmp_path).save(animation, export_size=32)
    assert stored.motion.name == "motion.svg" and stored.onion.name == "onion.svg"
    panel = views.motion_panel(describe_motion(animation), stored.motion.read_text(), stored.onion.read_text())
    assert "Motion: moves 11% of the canvas to the left, jitter low." in panel and panel.count("<img ") == 2


def swaying(frames: int = 8) -> livesketch.Animation:
    """fish.svg swaying: each point moved sideways by 7.5 % of the side x sin(2 pi f / frames) x v^2
    (v the height above the drawing's lowest point, 0 to 1)."""
    sketch = livesketch.load_svg(FISH)
    y = sketch.points[:, 1]
    v = (y.max() - y) / (y.max() - y.min())
    shift = 0.075 * sketch.canvas * np.sin(2 * np.pi * np.arange(frames) / frames)[:, None] * v**2
    return livesketch.Animation(sketch, sketch.points[None] + np.stack([shift, 0 * shift], axis=-1))


def test_eval_and_the_page_name_the_motion_with_its_phrase(tmp_path, capsys):
    """The row's ``motion`` is the motion classes' name, the text names it with its phrase, and
    the page's motion summary says it; a slide of 11 % is still named "moving to the left"."""
    from livesketch.metrics import name_motion
    from livesketch.webapp import views

    sway, slide = swaying().write_svg(tmp_path / "sway.svg"), sliding(-4.0).write_svg(tmp_path / "slide.svg")
    assert main(["eval", str(sway), str(slide), "--no-models"]) == 0
    out = capsys.readouterr().out
    assert "sway.svg: swaying from side to side; " in out and "slide.svg: moving to the left; moves 11%" in out
    assert main(["eval", str(sway), "--no-models", "--json"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["motion"] == "swaying" and row["still"]["motion"] == "still"
    panel = views.motion_panel("stays in place", "<svg/>", "<svg/>", name_motion(swaying()))
    assert "Named motion: <q>swaying from side to side</q>." in panel
