"""``livesketch prior make-tiny --family wan`` and ``livesketch animate --prior DIR`` on it, offline:
the Wan family's settings (the fast recipe) apply unless the command line says otherwise."""

from __future__ import annotations

import json

from conftest import FIGURE

import livesketch
from livesketch.cli import main


def test_make_tiny_wan_then_animate_end_to_end(tmp_path, capsys, one_torch_thread):
    folder = tmp_path / "tiny-wan"
    assert main(["prior", "make-tiny", str(folder), "--family", "wan"]) == 0
    index = json.loads((folder / "model_index.json").read_text())
    assert index["_class_name"] == "WanPipeline" and index["transformer"] == ["diffusers", "WanTransformer3DModel"]
    assert main(["prior", "check", str(folder), "--device", "cpu"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["family"] == "wan" and summary["resolution"] == [32, 32] and summary["text_embedding"] == [512, 16]
    out = tmp_path / "out"
    args = ["animate", str(FIGURE), "--prompt", "The cat is dancing.", "--prior", str(folder), "-o", str(out)]
    assert main(args + ["--steps", "3", "--frames", "6", "--size", "32", "--device", "cpu"]) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["prior"] == str(folder) and run["config"]["recipe"] == "fast"  # the Wan family's recipe
    assert livesketch.load_animation(out / "animation.svg").num_frames == 6
    assert run["steps_done"] == 3 and len(run["loss"]["joint"]) == 3
