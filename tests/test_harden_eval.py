"""``livesketch eval`` hardened: the suite animates only sketches inside its folder, nothing is
written through a link (``--plot``, the suite's results), and a hostile run.json is one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import livesketch
from livesketch.cli import main
from livesketch.errors import AnimationError
from livesketch.metrics.suite import Suite, paper_sketches

FISH = Path(__file__).resolve().parents[1] / "livesketch" / "examples" / "fish.svg"
#: runs the CLI with at most 2 GiB of address space: a read without a cap fails here, not the machine
CAPPED_CLI = (
    "import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (1 << 31, 1 << 31)); "
    "from livesketch.cli import main; sys.exit(main(sys.argv[1:]))"
)


def sliding(frames: int = 4) -> livesketch.Animation:
    sketch = livesketch.load_svg(FISH)
    return livesketch.Animation(sketch, sketch.points[None] + np.arange(frames)[:, None, None] * np.array([1.0, 0.0]))


def one_error_line(err: str) -> str:
    assert err.count("\n") == 1 and err.startswith("livesketch: error: ") and "Traceback" not in err, err
    return err


def suite_folder(tmp_path: Path, prompts: dict) -> Path:
    folder = tmp_path / "sketches"
    folder.mkdir()
    (folder / "fish.svg").write_bytes(FISH.read_bytes())
    (folder / "prompts.json").write_text(json.dumps(prompts), encoding="utf-8")
    return folder


@pytest.fixture
def secret(tmp_path) -> Path:
    """A sketch outside the suite's folder."""
    path = tmp_path / "private" / "secret.svg"
    path.parent.mkdir()
    path.write_bytes(FISH.read_bytes())
    return path


@pytest.mark.parametrize(
    "name", ["../private/secret.svg", "ABSOLUTE", "../" * 40 + "etc/passwd", "/etc/passwd", "LINK"]
)
def test_the_suite_refuses_a_sketch_outside_its_folder(tmp_path, capsys, secret, name):
    if name == "ABSOLUTE":
        name = str(secret)
    elif name.endswith("etc/passwd") and not Path("/etc/passwd").is_file():
        pytest.skip("no /etc/passwd here")
    folder = suite_folder(tmp_path, {"fish.svg": "A fish.", "evil.svg" if name == "LINK" else name: "Leaked."})
    if name == "LINK":
        (folder / "evil.svg").symlink_to(secret)
    with pytest.raises(AnimationError):
        paper_sketches(folder)
    out = tmp_path / "out"
    argv = ["eval", "--suite", "paper", "--sketches", str(folder), "-o", str(out), "--no-models"]
    assert main(argv) == 2
    err = one_error_line(capsys.readouterr().err)
    assert "prompts.json names" in err and "not a file inside" in err
    assert not out.exists()  # refused before anything ran


@pytest.mark.parametrize(
    "prompts", ["[]", '"fish.svg"', "[" * 100_000 + "]" * 100_000], ids=["list", "string", "100k-deep"]
)
def test_a_prompts_json_that_is_no_mapping_is_one_line(tmp_path, capsys, prompts):
    folder = suite_folder(tmp_path, {})
    (folder / "prompts.json").write_text(prompts, encoding="utf-8")
    argv = ["eval", "--suite", "paper", "--sketches", str(folder), "-o", str(tmp_path / "out"), "--no-models"]
    assert main(argv) == 2
    assert "is not readable JSON mapping sketch files to prompts" in one_error_line(capsys.readouterr().err)


def test_plot_replaces_links_and_never_writes_through_them(tmp_path):
    run, private = tmp_path / "run", tmp_path / "private"
    run.mkdir()
    private.mkdir()
    sliding().write_svg(run / "animation.svg")
    (private / "victim.txt").write_text("keep me", encoding="utf-8")
    (run / "motion.svg").symlink_to(private / "victim.txt")
    (run / "onion.svg").symlink_to(private / "created.svg")  # dangling: writing through it would make it
    (run / "motion.svg.tmp").symlink_to(private / "victim.txt")
    assert main(["eval", str(run), "--no-models", "--plot"]) == 0
    assert (private / "victim.txt").read_text() == "keep me" and not (private / "created.svg").exists()
    for name in ("motion.svg", "onion.svg"):
        assert not (run / name).is_symlink() and (run / name).read_text().startswith("<svg")


def fake_animate(sketch: Path, prompt: str, folder: Path) -> None:
    """animate's outputs, without the optimisation: a finished run.json and an animation.svg."""
    folder.mkdir(parents=True, exist_ok=True)
    sliding().write_svg(folder / "animation.svg")
    (folder / "run.json").write_text(json.dumps({"prompt": prompt, "cancelled": False}), encoding="utf-8")


def test_the_suite_replaces_linked_results_files(tmp_path):
    folder, private = suite_folder(tmp_path, {"fish.svg": "A fish."}), tmp_path / "private"
    private.mkdir()
    (private / "victim.txt").write_text("keep me", encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    for name in ("results.json", "results.txt", "results.json.tmp"):
        (out / name).symlink_to(private / "victim.txt")
    result = Suite(out, fake_animate).run(paper_sketches(folder))
    assert result["count"] == 1 and (private / "victim.txt").read_text() == "keep me"
    assert not (out / "results.json").is_symlink() and json.loads((out / "results.json").read_text())["count"] == 1
    assert not (out / "fish" / "eval.json").is_symlink()


@pytest.mark.parametrize("link", ["folder", "eval.json", "animation.svg"])
def test_a_link_in_a_sketchs_results_stops_the_suite_in_one_line(tmp_path, link):
    folder, private = suite_folder(tmp_path, {"fish.svg": "A fish."}), tmp_path / "private"
    fake_animate(FISH, "A fish.", private)  # a finished run outside, with a reusable row
    (private / "eval.json").write_text(json.dumps({"models": {"clip": None, "xclip": None}}), encoding="utf-8")
    before = {p.name: p.read_bytes() for p in private.iterdir()}
    out = tmp_path / "out"
    if link == "folder":
        out.mkdir()
        (out / "fish").symlink_to(private, target_is_directory=True)
    else:
        fake_animate(FISH, "A fish.", out / "fish")
        (out / "fish" / link).unlink(missing_ok=True)
        (out / "fish" / link).symlink_to(private / link)
    with pytest.raises(AnimationError, match="is a symbolic link in the suite's results"):
        Suite(out, fake_animate).run(paper_sketches(folder))
    assert {p.name: p.read_bytes() for p in private.iterdir()} == before


def deep(depth: int) -> str:
    return '{"prompt": "p", "loss": ' + "[" * depth + "]" * depth + "}"


@pytest.mark.parametrize(
    "text", [deep(100_000), '{"prompt": "p", "steps": ' + "9" * 5000 + "}"], ids=["100k-deep", "5000-digits"]
)
def test_a_hostile_run_json_is_one_line(tmp_path, capsys, text):
    run = tmp_path / "run"
    run.mkdir()
    sliding().write_svg(run / "animation.svg")
    (run / "run.json").write_text(text, encoding="utf-8")
    assert main(["eval", str(run), "--no-models"]) == 2
    assert "run.json is not readable JSON" in one_error_line(capsys.readouterr().err)


def test_a_loss_curve_no_float_holds_is_left_out(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    sliding().write_svg(run / "animation.svg")
    (run / "run.json").write_text('{"loss": {"local": [' + "9" * 400 + '], "joint": [2, 1]}}', encoding="utf-8")
    assert main(["eval", str(run), "--no-models", "--plot"]) == 0
    chart = (run / "motion.svg").read_text()
    assert "loss, joint pass" in chart and "loss, local pass" not in chart


@pytest.mark.timeout(120)
def test_a_3_gb_run_json_is_refused_without_reading_it(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    sliding().write_svg(run / "animation.svg")
    with open(run / "run.json", "wb") as f:
        f.truncate(3 * 2**30)  # sparse: no disk used
    done = subprocess.run(
        [sys.executable, "-c", CAPPED_CLI, "eval", str(run), "--no-models"], capture_output=True, text=True, timeout=90
    )
    assert done.returncode == 2, done.stderr[-2000:]
    assert "run.json is larger than 64.0 MB" in one_error_line(done.stderr)
