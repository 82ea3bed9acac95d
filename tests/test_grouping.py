"""``--groups auto``: a flat scene split into objects by the strokes' layout, and its measure."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import livesketch
from livesketch.bench.scenes import compose, grouped_right, grouping_report
from livesketch.cli import main
from livesketch.grouping import auto_groups, group_automatically

EXAMPLES = Path(__file__).resolve().parents[1] / "livesketch" / "examples"
UNSEEN = Path(__file__).resolve().parents[1] / "livesketch" / "bench" / "unseen"


def flat(scene: livesketch.Sketch) -> livesketch.Sketch:
    return scene.with_groups([], np.full(scene.num_strokes, -1))


@pytest.mark.parametrize(("a", "b"), [("cat", "fish"), ("snail", "sailboat"), ("stick_figure", "flower")])
def test_two_sketches_side_by_side_are_found_as_two_objects(a, b):
    scene = compose(livesketch.load_svg(EXAMPLES / f"{a}.svg"), livesketch.load_svg(EXAMPLES / f"{b}.svg"), (a, b))
    found = auto_groups(flat(scene))
    assert found.max() == 1
    assert grouped_right(scene.stroke_groups, found) == 1.0


def test_one_drawing_stays_one_object():
    for path in sorted(EXAMPLES.glob("*.svg")):
        assert auto_groups(livesketch.load_svg(path)).max() == 0, path.name


def test_the_measure_counts_splits_and_merges_as_wrong():
    truth = np.array([0, 0, 0, 0, 1, 1])
    assert grouped_right(truth, np.array([5, 5, 5, 5, 2, 2])) == 1.0
    assert grouped_right(truth, np.zeros(6)) == 4 / 6  # merged: the smaller object is lost
    assert grouped_right(truth, np.array([0, 0, 0, 3, 1, 1])) == 5 / 6  # one stroke split off
    assert grouped_right(truth, np.arange(6)) == 2 / 6  # every stroke alone


def test_the_grouping_report_on_the_examples_and_unseen_sketches():
    paths = sorted(EXAMPLES.glob("*.svg")) + sorted(UNSEEN.glob("*.svg"))
    report = grouping_report(paths)
    assert report["scenes"] == len(paths) * (len(paths) - 1) // 2
    assert report["grouped_right"] >= 0.95


def test_group_automatically_names_and_orders_the_objects():
    scene = compose(livesketch.load_svg(UNSEEN / "car.svg"), livesketch.load_svg(UNSEEN / "tree.svg"))
    order = np.random.default_rng(0).permutation(scene.num_strokes)
    truth = scene.stroke_groups[order]
    grouped = group_automatically(flat(scene).subsketch(order))
    assert grouped.group_names == ("object-1", "object-2")
    first = truth[0]  # object-1 is the object of the first stroke
    (_, one), (_, two) = grouped.groups()
    assert len(one) == int(np.sum(truth == first)) and len(two) == int(np.sum(truth != first))
    assert list(one) == list(range(len(one)))  # its strokes now come first, consecutive
    grouped.validate()


def test_inspect_lists_the_groups_found_and_the_files(capsys, tmp_path):
    scene = compose(livesketch.load_svg(EXAMPLES / "cat.svg"), livesketch.load_svg(EXAMPLES / "fish.svg"))
    path = tmp_path / "flat.svg"
    path.write_text(livesketch.static_animation(flat(scene), 1).frame_svg(0))
    assert main(["inspect", str(path), "--groups", "auto"]) == 0
    rows = json.loads(capsys.readouterr().out)["groups"]
    assert [(r["id"], r["strokes"]) for r in rows] == [("object-1", 19), ("object-2", 7)]
    x, y, w, h = rows[0]["box"]
    assert 0 <= x and x + w <= 128 and 0 < h <= 0.5 * 256
    assert main(["inspect", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["groups"] == []
