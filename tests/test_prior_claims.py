"""The sentences about what a prior can do come from the follow.json it ships, and from nothing else."""

from __future__ import annotations

import json
import shutil

import pytest
from follow_rows import pair

from livesketch.bench import follow
from livesketch.errors import PriorError
from livesketch.prior.claims import FOLLOW_FILE, figures, statements
from livesketch.prior.recommended import recommended
from livesketch.prior.toy import TOY, toy_folder, vocabulary


def made(results: list[dict]) -> dict:
    """A bench follow summary of these per-pair results (what ``--summary`` writes)."""
    motions = list(dict.fromkeys(r["prompt"] for r in results))
    right = sum(r["measured"] == r["prompt"] for r in results)
    report = {"prior": TOY, "motions": motions, "results": results, "pairs": len(results)}
    report |= {"accuracy": right / len(results), "settings": {}} | follow.in_view(results)
    return follow.summary(report, command="livesketch bench follow", commit="abc", sets=[{"folder": "x"}])


def prior_with(tmp_path, data: dict | None, name: str = "prior"):
    folder = tmp_path / name
    folder.mkdir()
    if data is not None:
        (folder / FOLLOW_FILE).write_text(json.dumps(data), encoding="utf-8")
    return folder


FIRST = [
    pair("right", distance=28.0, size=-3.0, ink=1.2),
    pair("right", distance=32.0, size=7.2, ink=0.4),
    pair("left", measured="still", distance=3.0, size=1.0, ink=9.0, margin=10.0),
    pair("clockwise", distance=1.0, size=2.0, turn=48.0),
    pair("growing", distance=1.0, size=45.0),
]
SECOND = [
    pair("right", distance=51.0, size=-21.0, ink=14.0),
    pair("right", distance=55.0, size=-12.4, ink=22.5),
    pair("left", distance=49.0, size=1.0, ink=30.0, margin=10.0),
    pair("clockwise", distance=1.0, size=2.0, turn=-36.0),
    pair("growing", measured="unclear", distance=1.0, size=9.0),
]


def test_the_statements_say_the_figures_of_the_file(tmp_path):
    lines = statements(prior_with(tmp_path, made(FIRST)))
    assert lines[0] == (
        "Follows 3 of the 4 motions measured (moving to the right: 2 of 2 sketches; moving to the left: 0 of 1 "
        "sketches; rotating clockwise: 1 of 1 sketches; growing: 1 of 1 sketches)."
    )
    assert "A move goes 28 % of the canvas side (the median)." in lines  # 28, 32, 3
    assert "A turn goes 48 degrees (the median)." in lines
    assert "(4 of the 5 pairs measured), at most 1.2 % of the drawing left the canvas" in lines[3]  # left: no room
    assert lines[-1] == "Keeps the drawing's size within 8 % on moves and turns."  # |7.2|, growing not counted


def test_other_figures_give_other_statements(tmp_path):
    first, second = (
        statements(prior_with(tmp_path, made(FIRST), "a")),
        statements(prior_with(tmp_path, made(SECOND), "b")),
    )
    assert second[0].startswith("Follows 3 of the 4 motions measured (moving to the right: 2 of 2 sketches; moving to")
    assert "growing: 0 of 1 sketches" in second[0]
    assert "A move goes 51 % of the canvas side (the median)." in second
    assert "A turn goes 36 degrees (the median)." in second
    assert any("at most 22.5 % of the drawing left" in line for line in second)
    assert second[-1] == "Keeps the drawing's size within 21 % on moves and turns."
    assert not set(first) & set(second)


def test_no_file_no_statements(tmp_path):
    from livesketch.webapp.views import toy_vocabulary

    bare = prior_with(tmp_path, None)
    assert figures(bare) is None and statements(bare) == []
    assert statements("someone/some-model") == []
    page = toy_vocabulary(bare)
    assert "moving to the left" in page
    assert "Follows" not in page and "size" not in page and "canvas" not in page


def test_the_page_shows_the_statements_of_the_prior(tmp_path):
    from livesketch.webapp.views import toy_vocabulary

    page = toy_vocabulary(prior_with(tmp_path, made(SECOND)))
    assert "within 21 % on moves and turns" in page and "A move goes 51 %" in page


@pytest.mark.parametrize(
    "text",
    ["not json", "[]", '{"motions": {}}', json.dumps({"motions": {"right": {"phrase": 3}}, "overall": {}})],
)
def test_a_file_that_is_not_a_summary_is_refused_in_one_line(tmp_path, text):
    folder = tmp_path / "prior"
    folder.mkdir()
    (folder / FOLLOW_FILE).write_text(text, encoding="utf-8")
    with pytest.raises(PriorError, match="not a bench follow summary") as error:
        statements(folder)
    assert "\n" not in str(error.value)


def test_prior_check_prints_the_statements_of_the_file(tmp_path, capsys):
    from livesketch.cli import main
    from livesketch.prior import make_tiny

    folder = tmp_path / "tiny"
    make_tiny(folder)
    assert main(["prior", "check", str(folder), "--device", "cpu"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["measured"] == [] and "vocabulary" not in printed  # a tiny prior declares none
    (folder / FOLLOW_FILE).write_text(json.dumps(made(SECOND)), encoding="utf-8")
    assert main(["prior", "check", str(folder), "--device", "cpu"]) == 0
    assert json.loads(capsys.readouterr().out)["measured"] == statements(folder)
    assert main(["prior", "check", TOY, "--device", "cpu"]) == 0
    assert json.loads(capsys.readouterr().out)["vocabulary"] == list(vocabulary().values())


def test_the_toy_prior_ships_figures_measured_with_its_own_settings(tmp_path):
    """The shipped follow.json was measured with the settings livesketch.json recommends now: a
    change of the defaults without a new measurement fails here."""
    data = figures(TOY)
    assert data is not None and data["prior"] == TOY
    animate = recommended(TOY)["animate"]
    assert {k: data["settings"][k] for k in animate if k in data["settings"]} == {
        k: v for k, v in animate.items() if k in data["settings"]
    }
    assert sum(m["pairs"] for m in data["motions"].values()) == data["overall"]["pairs"]
    assert data["sets"] and all(s["sketches"] for s in data["sets"]) and data["command"].startswith("livesketch bench")
    copy = tmp_path / "toy"
    shutil.copytree(toy_folder(), copy)
    assert statements(copy) == statements(TOY) != []
