"""The CLI's refusals in one line: run limits, seeds, unusable output folders, foreign checkpoints
and a full disk while saving (no partial checkpoint left behind)."""

from __future__ import annotations

import errno

import imageio.v3 as iio
import numpy as np
import pytest
import torch

from livesketch.cli import main
from livesketch.limits import LIMITS

SQUARE = (
    '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 32 32">'
    '<path d="M8 8 L24 8 L24 24 L8 24 Z" stroke="black" stroke-width="2" fill="none"/></svg>'
)


@pytest.fixture()
def files(tmp_path):
    sketch = tmp_path / "square.svg"
    sketch.write_text(SQUARE)
    ref = tmp_path / "ref.gif"
    frames = np.full((2, 16, 16, 3), 255, dtype=np.uint8)
    frames[:, 4:12, 4:12] = 0
    iio.imwrite(ref, frames, duration=100, loop=0)
    return sketch, ref


def _fit(files, out, *extra) -> list[str]:
    sketch, ref = files
    return [
        "fit",
        str(sketch),
        "--reference",
        str(ref),
        "-o",
        str(out),
        "--frames",
        "2",
        "--size",
        "16",
        "--device",
        "cpu",
        *extra,
    ]


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("livesketch: error:") == 1, err
    line = err.strip().splitlines()[-1]  # after the progress bar, if it started
    assert line.startswith("livesketch: error:"), err
    return line


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--frames", "1000"], f"frames must be at most {LIMITS.frames}"),
        (["--frames", str(LIMITS.frames + 1)], "frames must be at most"),
        (["--steps", str(10**9)], f"steps must be at most {LIMITS.steps}"),
        (["--size", "100000"], f"size must be at most {LIMITS.size}"),
        (["--seed", str(2**64)], "seed must be a whole number from 0"),
        (["--seed", "-1"], "seed must be a whole number from 0"),
        (["--fps", "nan"], "fps must be a positive number"),
    ],
)
def test_out_of_range_settings_are_refused_before_any_work(files, tmp_path, capsys, extra, needle):
    out = tmp_path / "out"
    assert main(_fit(files, out, *extra)) == 2
    assert needle in _one_line(capsys)
    assert not out.exists()  # refused before the output folder is even made


def test_out_dir_under_a_regular_file_is_one_line(files, tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    assert main(_fit(files, blocker / "out", "--steps", "1")) == 2
    assert "cannot write into" in _one_line(capsys)


@pytest.mark.parametrize(
    "state",
    [
        [1, 2, 3],
        {"version": 1, "hello": "world"},
        torch.zeros(3),
    ],
)
def test_a_foreign_checkpoint_is_refused_in_one_line(files, tmp_path, capsys, state):
    out = tmp_path / "out"
    out.mkdir()
    torch.save(state, out / "checkpoint.pt")
    assert main(_fit(files, out, "--steps", "1", "--resume")) == 2
    assert _one_line(capsys).endswith("checkpoint.pt is not a livesketch checkpoint; delete it or drop --resume")


def test_a_checkpoint_with_a_huge_step_count_or_wrong_contents_is_refused(files, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(_fit(files, out, "--steps", "2")) == 0
    good = torch.load(out / "checkpoint.pt", weights_only=True)
    for change in ({"steps_done": 10**12}, {"field": {"nonsense": torch.zeros(1)}}, {"optimizers": []}):
        torch.save({**good, **change}, out / "checkpoint.pt")
        capsys.readouterr()
        assert main(_fit(files, out, "--steps", "3", "--resume")) == 2, change
        assert "is not a livesketch checkpoint" in _one_line(capsys)


def test_a_full_disk_while_saving_is_one_line_and_leaves_no_partial_checkpoint(files, tmp_path, capsys, monkeypatch):
    def full_disk(state, path):
        with open(path, "wb") as f:
            f.write(b"half a checkpoint")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(torch, "save", full_disk)
    out = tmp_path / "out"
    assert main(_fit(files, out, "--steps", "1")) == 2
    assert "No space left on device" in _one_line(capsys)
    assert sorted(p.name for p in out.iterdir()) == []


def test_limits_are_what_the_settings_accept():
    from livesketch.errors import AnimationError
    from livesketch.optim.config import AnimateConfig

    AnimateConfig(steps=LIMITS.steps, frames=LIMITS.frames, size=LIMITS.size, seed=LIMITS.seed, device="cpu").validate()
    for bad in (
        {"steps": LIMITS.steps + 1},
        {"frames": LIMITS.frames + 1},
        {"size": LIMITS.size + 1},
        {"seed": LIMITS.seed + 1},
    ):
        with pytest.raises(AnimationError):
            AnimateConfig(device="cpu", **bad).validate()
