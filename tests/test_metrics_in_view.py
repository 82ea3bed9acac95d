"""Ink outside the canvas and the margin toward an edge (livesketch.metrics.in_view), on analytic clips,
and the in-view figures bench follow reports and writes (``--summary``)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
from follow_rows import pair

from livesketch import Animation, Sketch
from livesketch.bench import follow
from livesketch.metrics.in_view import ink_outside, margin_pct


def bar(x0: float, x1: float, y: float, pieces: int = 10) -> np.ndarray:
    """An open straight stroke from (x0, y) to (x1, y) of ``pieces`` equal segments, handles at thirds."""
    xs = np.linspace(x0, x1, 3 * pieces + 1)
    return np.stack([xs, np.full_like(xs, y)], axis=1)


def shifted(points: np.ndarray, dx: float, dy: float = 0.0) -> np.ndarray:
    return points + np.array([dx, dy])


def test_a_stroke_half_past_the_edge_has_half_its_ink_outside():
    sketch = Sketch.from_strokes([bar(100, 200, 128)])
    frames = np.stack([shifted(sketch.points, d) for d in (0.0, 106.0, 156.0, -300.0)])
    # inside; x 206..306 (segments past 256 exactly half); x 256..356 (all but the edge); far left
    np.testing.assert_allclose(ink_outside(sketch, frames), [0.0, 0.5, 1.0, 1.0], atol=1e-12)


def test_ink_is_weighted_by_width_and_drawn_strokes_only():
    thin, wide = bar(20, 60, 40), bar(20, 60, 200)
    sketch = Sketch.from_strokes([thin, wide], width=1.0)
    sketch.widths[1] = 3.0
    moved = sketch.points.copy()
    moved[len(thin) :] += [0.0, 100.0]  # the wide stroke leaves through the bottom edge
    assert ink_outside(sketch, moved[None])[0] == pytest.approx(0.75)
    sketch.opacities[1] = 0.0  # an invisible stroke is no ink
    assert ink_outside(sketch, moved[None])[0] == pytest.approx(0.0)


def test_a_longer_stroke_outside_weighs_more():
    short, long = bar(10, 30, 50), bar(10, 90, 150)
    sketch = Sketch.from_strokes([short, long])
    moved = sketch.points.copy()
    moved[: len(short)] -= [100.0, 0.0]  # the short one (20 px of 100 px of ink) leaves left
    assert ink_outside(sketch, moved[None])[0] == pytest.approx(0.2)


def test_margin_along_the_path_of_motion():
    """Room 100 px left, 56 px right, 64 px up, 192 px down: a move ahead and behind (the clip
    passes the drawing halfway) has the less of its two, a turn the least of the four."""
    sketch = Sketch.from_strokes([bar(100, 200, 64)])
    side = 256.0
    assert margin_pct(sketch, sketch.points, "right") == pytest.approx(56 / side * 100)
    assert margin_pct(sketch, sketch.points, "left") == pytest.approx(56 / side * 100)
    assert margin_pct(sketch, sketch.points, "up") == pytest.approx(64 / side * 100)
    assert margin_pct(sketch, sketch.points, "down") == pytest.approx(64 / side * 100)
    assert margin_pct(sketch, sketch.points, "clockwise") == pytest.approx(56 / side * 100)
    # the points given, not the sketch's own: 130 px left, 26 px right
    assert margin_pct(sketch, shifted(sketch.points, 30.0), "left") == pytest.approx(26 / side * 100)
    assert margin_pct(sketch, shifted(sketch.points, -60.0), "right") == pytest.approx(40 / side * 100)


def there_and_back(sketch: Sketch, far: float) -> np.ndarray:
    """Frames that move right to ``far`` px halfway and back to the start at the end."""
    steps = np.concatenate([np.linspace(0, far, 5), np.linspace(far, 0, 5)[1:]])
    return np.stack([shifted(sketch.points, d) for d in steps])


def test_bench_follow_reports_the_worst_frame_from_the_written_animation(tmp_path):
    sketch = Sketch.from_strokes([bar(100, 200, 128)])
    frames = there_and_back(sketch, 106.0)  # half the ink out in the middle frame only
    svg = Animation(sketch, frames).write_svg(tmp_path / "animation.svg")
    got = follow.measure_svg(svg, sketch.points)
    assert got.ink_outside_pct == pytest.approx(50.0, abs=0.5)
    assert got.motion == "still"
    inside = follow.measure_svg(
        Animation(sketch, there_and_back(sketch, 40.0)).write_svg(tmp_path / "in.svg"), sketch.points
    )
    assert inside.ink_outside_pct == pytest.approx(0.0)


def test_distance_and_size_change_of_a_clip():
    sketch = Sketch.from_strokes([bar(40, 100, 128)])
    centre = sketch.points.mean(axis=0)
    last = (sketch.points - centre) * 0.8 + centre + [64.0, -48.0]
    got = follow.measure(np.stack([sketch.points, last]), 256.0)
    assert got.distance_pct == pytest.approx(100 * 80 / 256, abs=0.01)  # 64, 48: 80 px
    assert got.size_change_pct == pytest.approx(-20.0, abs=0.01)


def test_the_summaries_count_only_the_pairs_they_name():
    results = [
        pair("right", distance=20.0, size=-4.0, ink=2.0),
        pair("left", distance=30.0, size=6.0, ink=40.0, margin=5.0),  # no room: its ink does not count
        pair("up", distance=50.0, size=1.0, ink=3.0, margin=20.0),
        pair("growing", distance=90.0, size=45.0, ink=1.0),  # no translation, no rigid size
        pair("clockwise", distance=2.0, size=-8.0, ink=4.5, turn=50.0),
    ]
    got = follow.in_view(results)
    assert got["median_translation_pct"] == pytest.approx(30.0)
    assert got["worst_ink_outside_pct"] == pytest.approx(4.5)
    assert got["roomy_pairs"] == 4
    assert got["size_change_pct"] == {"median": 5.0, "worst": 8.0}  # |4|, |6|, |1|, |8|
    assert follow.in_view([pair("left", margin=19.0, ink=40.0)])["worst_ink_outside_pct"] is None


def test_summary_file_per_motion():
    results = [
        pair("right", distance=28.0, size=-3.0, ink=1.0),
        pair("right", distance=32.0, size=5.0, ink=2.0, measured="up"),
        pair("clockwise", distance=1.0, size=2.0, ink=0.5, turn=48.0),
    ]
    report = {"prior": "toy", "motions": ["right", "clockwise"], "results": results, "pairs": 3, "accuracy": 0.667}
    report |= {"settings": {"steps": 100}} | follow.in_view(results)
    made = follow.summary(report, command="livesketch bench follow", commit="abc", sets=[{"folder": "x"}])
    json.dumps(made)
    right = made["motions"]["right"]
    assert right == {
        "phrase": "moving to the right",
        "pairs": 2,
        "right": 1,
        "median_translation_pct": 30.0,
        "median_size_change_pct": 1.0,
        "median_turn_deg": 0.0,
        "worst_ink_outside_pct": 2.0,
        "mean_look_pct": None,
    }
    assert made["motions"]["clockwise"]["median_turn_deg"] == 48.0
    assert made["overall"]["size_change_pct"] == {"median": 3.0, "worst": 5.0}
    assert (made["command"], made["commit"], made["sets"]) == ("livesketch bench follow", "abc", [{"folder": "x"}])


def test_bench_follow_writes_its_summary(tmp_path, monkeypatch):
    """``run`` with ``--summary``: the file names every folder's sketches and the motions measured."""
    sketches = tmp_path / "set"
    sketches.mkdir()
    for name in ("b.svg", "a.svg"):
        (sketches / name).write_text("<svg/>", encoding="utf-8")
    results = [pair("right")]
    seen = {}

    def fake_follow(paths, motions, **kwargs):
        seen["paths"] = [p.name for p in paths]
        report = {"prior": "toy", "motions": motions, "results": results, "pairs": 1, "accuracy": 1.0}
        return report | {"settings": {}} | follow.in_view(results)

    monkeypatch.setattr(follow, "follow", fake_follow)
    out = tmp_path / "follow.json"
    args = SimpleNamespace(sketches=[sketches], limit=1, motions="right", results=False, summary=out, merge=None)
    monkeypatch.setattr(follow, "overrides", lambda _: {})
    monkeypatch.setattr(follow, "commit", lambda: "abc")
    args.prior, args.out, args.shard = "toy", None, (1, 1)
    assert follow.run(args) == 0
    made = json.loads(out.read_text())
    assert seen["paths"] == ["a.svg"]
    assert made["sets"] == [{"folder": str(sketches), "sketches": ["a.svg"]}]
    assert made["motions"]["right"]["right"] == 1


def report_of(results, sketch, settings=None):
    report = {"prior": "toy", "motions": list(dict.fromkeys(r["prompt"] for r in results)), "results": results}
    report |= {"settings": settings or {"steps": 100}, "command": f"livesketch bench follow {sketch}", "commit": "c1"}
    return report | {"sets": [{"folder": "x", "sketches": [sketch]}]}


def test_merged_reports_are_summarised_as_one_run(tmp_path, capsys):
    from livesketch.cli import main

    a = [pair("right", distance=20.0, size=-4.0), pair("clockwise", distance=1.0, size=9.0, turn=40.0)]
    b = [pair("right", distance=40.0, size=2.0, measured="up"), pair("still", distance=0.5, size=30.0)]
    files = []
    for name, results in (("a.svg", a), ("b.svg", b)):
        files.append(tmp_path / f"{name}.json")
        files[-1].write_text(json.dumps(report_of(results, name)), encoding="utf-8")
    out = tmp_path / "follow.json"
    assert main(["bench", "follow", "--merge", *map(str, files), "--summary", str(out)]) == 0
    made = json.loads(out.read_text())
    assert (
        made["motions"]["right"]["pairs"] == 2
        and made["motions"]["right"]["right"] == 1
        and made["motions"]["right"]["median_translation_pct"] == 30.0
    )
    assert list(made["motions"]) == ["right", "clockwise", "still"]
    assert made["overall"]["pairs"] == 4 and made["overall"]["accuracy"] == 0.75
    assert made["overall"]["size_change_pct"] == {"median": 4.0, "worst": 9.0}  # |-4|, |9|, |2|; not still's
    assert [s["sketches"] for s in made["sets"]] == [["a.svg"], ["b.svg"]]
    assert made["sources"] == [
        {"command": "livesketch bench follow a.svg", "commit": "c1"},
        {"command": "livesketch bench follow b.svg", "commit": "c1"},
    ]
    capsys.readouterr()
    files[1].write_text(json.dumps(report_of(b, "b.svg", {"steps": 50})), encoding="utf-8")
    assert main(["bench", "follow", "--merge", *map(str, files), "--summary", str(out)]) == 2
    assert "other priors or settings" in capsys.readouterr().err
