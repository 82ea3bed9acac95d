"""``livesketch inspect`` / ``assemble`` / ``bench io`` and the project's example sketches."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from livesketch import Animation, load_animation, load_svg
from livesketch.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "livesketch" / "examples"


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_inspect_prints_the_summary(capsys, tmp_path) -> None:
    path = tmp_path / "s.svg"
    path.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="300" height="150" viewBox="0 0 300 150">'
        '<path d="M 10 10 L 50 50 C 60 60 70 60 80 50 M 100 100 L 120 100 L 110 120 Z" stroke="black" fill="none"/>'
        '<rect x="5" y="5" width="20" height="10" fill="red"/><text>hi</text></svg>'
    )
    code, out, err = run_cli(capsys, "inspect", str(path))
    assert code == 0 and err == ""
    summary = json.loads(out)
    assert summary == {
        "width": 300.0,
        "height": 150.0,
        "strokes": 3,
        "segments": 2 + 3 + 4,
        "points": 7 + 9 + 12,
        "closed": 2,
        "filled": 1,
        "groups": [],
        "warnings": [
            "ignored 1 text element(s); convert text to paths to animate it",
            "butt and square line caps are drawn round in previews, scoring, GIF and MP4; "
            "the SVG and Lottie exports keep them",  # SVG's initial butt caps and miter joins
            "miter and bevel line joins are drawn round in previews, scoring, GIF and MP4; "
            "the SVG and Lottie exports keep them",
        ],
    }


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.glob("*.svg")))
def test_examples_load_cleanly(capsys, name: str) -> None:
    code, out, _ = run_cli(capsys, "inspect", str(EXAMPLES / name))
    summary = json.loads(out)
    assert code == 0 and summary["strokes"] >= 5 and summary["warnings"] == []


def test_examples_have_prompts() -> None:
    prompts = json.loads((EXAMPLES / "prompts.json").read_text())
    assert set(prompts) == {p.name for p in EXAMPLES.glob("*.svg")} and len(prompts) >= 3
    assert all(isinstance(v, str) and len(v.split()) >= 4 for v in prompts.values())


def test_inspect_bad_input_exits_2_with_one_line(capsys, tmp_path) -> None:
    bad = tmp_path / "bad.svg"
    bad.write_text("<svg xmlns='http://www.w3.org/2000/svg'><path d='M 0 0 L 1 1' stroke='black'/>")
    for target in (bad, tmp_path / "missing.svg"):
        code, out, err = run_cli(capsys, "inspect", str(target))
        assert code == 2 and out == ""
        assert err.startswith("livesketch: error: ") and err.count("\n") == 1


def test_installed_command_exits_2_without_traceback(tmp_path) -> None:
    bad = tmp_path / "bad.svg"
    bad.write_text("not an svg")
    proc = subprocess.run(
        [sys.executable, "-m", "livesketch", "inspect", str(bad)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1


def frames_of(tmp_path: Path, count: int = 4) -> tuple[Animation, list[Path]]:
    sketch = load_svg(EXAMPLES / "fish.svg")
    shift = np.stack([np.linspace(0, 9, count), np.zeros(count)], axis=1)
    animation = Animation(sketch, sketch.points[None] + shift[:, None], fps=8)
    return animation, animation.write_frames(tmp_path / "frames")


def test_assemble_builds_one_animated_svg(capsys, tmp_path) -> None:
    animation, frames = frames_of(tmp_path)
    out = tmp_path / "animation.svg"
    gif, mp4 = tmp_path / "a.gif", tmp_path / "a.mp4"
    code, stdout, err = run_cli(
        capsys, "assemble", *map(str, frames), "-o", str(out), "--fps", "4", "--gif", str(gif), "--mp4", str(mp4)
    )
    assert code == 0, err
    assert stdout.split() == [str(out), str(gif), str(mp4)]
    back = load_animation(out)
    assert back.num_frames == 4 and back.fps == pytest.approx(4)
    assert np.abs(back.frames - animation.frames).max() <= 1e-2
    assert gif.stat().st_size > 0 and mp4.stat().st_size > 0


def test_assemble_names_the_first_mismatched_frame(capsys, tmp_path) -> None:
    _, frames = frames_of(tmp_path)
    odd = tmp_path / "odd.svg"
    odd.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256"><path d="M 0 0 L 9 9" stroke="black"/></svg>'
    )
    code, _, err = run_cli(
        capsys, "assemble", str(frames[0]), str(frames[1]), str(odd), str(frames[2]), "-o", str(tmp_path / "x.svg")
    )
    assert code == 2 and err.count("\n") == 1
    assert "odd.svg" in err and "frame_002" not in err
    assert not (tmp_path / "x.svg").exists()


def test_assemble_rejects_bad_fps(capsys, tmp_path) -> None:
    _, frames = frames_of(tmp_path, 2)
    code, _, err = run_cli(capsys, "assemble", *map(str, frames), "-o", str(tmp_path / "x.svg"), "--fps", "0")
    assert code == 2 and "fps" in err


def test_bench_io_prints_one_json_line(capsys) -> None:
    code, out, _ = run_cli(capsys, "bench", "io", "--strokes", "20", "--frames", "3", "--repeats", "2")
    assert code == 0 and out.count("\n") == 1
    result = json.loads(out)
    assert result["strokes"] == 20 and result["frames"] == 3 and result["repeats"] == 2
    assert result["load_ms"] > 0 and result["write_ms"] > 0 and result["svg_bytes"] > 0
    assert result["refuse_huge_path_ms"] > 0 and result["refuse_many_elements_ms"] > 0  # refused, or it raises
    assert result["lottie_ms"] > 0 and result["lottie_cpu_ms"] > 0
    assert set(result["bytes"]) == {"svg", "css", "lottie", "dotlottie", "frames", "gif", "mp4"}
    assert result["bytes"]["svg"] == result["svg_bytes"] and min(result["bytes"].values()) > 0
