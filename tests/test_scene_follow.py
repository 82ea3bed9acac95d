"""``livesketch bench follow --scenes``: its figures on known rows, and one tiny run with the toy prior."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from livesketch.bench.scene_follow import pairs, summarise
from livesketch.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "livesketch" / "examples"


def group(prompt: str, measured: str, move=(0.0, 0.0), turn: float = 0.0, scale: float = 1.0) -> dict:
    return {"prompt": prompt, "measured": measured, "translation_pct": move, "rotation_deg": turn, "scale": scale}


def test_the_figures_count_right_groups_cross_talk_and_swaps():
    rows = [
        {"groups": [group("left", "left", (-20.0, 0.0)), group("still", "still", (1.0, -2.0), 3.0, 1.04)]},
        {"groups": [group("still", "unclear", (5.0, 0.0)), group("left", "left", (-25.0, 1.0))]},
        {"groups": [group("left", "up"), group("up", "left")]},
    ]
    report = summarise(rows, ["left", "still", "up"])
    assert report["accuracy"] == round(3 / 6, 4)
    assert report["per_motion"] == {"left": round(2 / 3, 3), "still": 0.5, "up": 0.0}
    assert report["swaps"] == 1
    talk = report["cross_talk"]
    assert talk["still_groups"] == 2 and talk["named_still"] == 1
    assert talk["translation_pct"] == {"mean": 3.5, "worst": 5.0, "bound": 3.333}
    assert talk["rotation_deg"]["worst"] == 3.0 and talk["scale_change_pct"]["worst"] == 4.0


def test_sketches_pair_up_in_order():
    paths = [Path(f"{c}.svg") for c in "abcde"]
    assert pairs(paths) == [(paths[0], paths[1]), (paths[2], paths[3])]


def test_a_tiny_run_measures_each_group_from_its_own_paths(tmp_path, capsys, one_torch_thread):
    for name in ("cat", "fish"):
        (tmp_path / f"{name}.svg").write_bytes((EXAMPLES / f"{name}.svg").read_bytes())
    out = tmp_path / "out"
    argv = ["bench", "follow", "--scenes", "--sketches", str(tmp_path), "--motions", "left,still", "--steps", "1"]
    assert main([*argv, "--results", "--out", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["bench"] == "follow-scenes" and report["animations"] == 2 and report["groups"] == 4
    first = report["results"][0]["groups"]
    assert [(g["id"], g["prompt"]) for g in first] == [("cat-left", "left"), ("fish-right", "still")]
    assert (out / "cat+fish" / "left+still" / "animation.svg").read_text().count('<g id="cat-left">') == 1


@pytest.mark.parametrize("extra", [["--group-view", "context"], ["--scene-weight", "1"]])
def test_the_scoring_flags_are_for_scenes_only(extra, capsys):
    assert main(["bench", "follow", "--sketches", str(EXAMPLES), "--limit", "1", *extra]) == 2
    assert "are for --scenes" in capsys.readouterr().err


def test_the_cost_bench_hides_the_batched_call_and_refuses_too_few_steps(capsys):
    from livesketch.bench.scene_cost import OneCallPerView

    class Batched:
        name = "b"

        def sds_loss_batch(self):
            return "batched"

    wrapped = OneCallPerView(Batched())
    assert wrapped.name == "b" and not hasattr(wrapped, "sds_loss_batch")
    assert main(["bench", "scene-cost", "--steps", "2"]) == 2
    assert "at least 3" in capsys.readouterr().err
