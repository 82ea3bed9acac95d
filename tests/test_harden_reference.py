"""Reference videos for ``fit`` with bounded memory: a folder's frames are scaled to the run's size as
each is decoded (never all at full size), the pixels to decode are capped from the headers
(``livesketch.limits.REFERENCE_LIMITS``), and only folders and regular files are read (a pipe or a
device is refused at once instead of blocking for ever)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageDraw, ImageFile

from livesketch.cli import main
from livesketch.errors import AnimationError
from livesketch.limits import REFERENCE_LIMITS
from livesketch.optim.reference import frame_count, load_reference

ROOT = Path(__file__).resolve().parents[1]
SKETCH = ROOT / "livesketch" / "examples" / "cat.svg"


def big_frames(folder: Path, count: int, side: int = 4096) -> Path:
    """``count`` copies of one ``side`` x ``side`` RGB PNG, white with a thick black diagonal (tiny on disk)."""
    folder.mkdir()
    image = Image.new("RGB", (side, side), "white")
    ImageDraw.Draw(image).line((0, 0, side, side), fill="black", width=side // 16)
    image.save(folder / "000.png")
    for i in range(1, count):
        shutil.copyfile(folder / "000.png", folder / f"{i:03d}.png")
    return folder


MEASURE = """
import json, resource, sys
from livesketch.optim.reference import load_reference
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
frames = load_reference(sys.argv[1], int(sys.argv[2]), 64)
grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) // 1024
ink, paper = float(frames[:, :, 32, 32].mean()), float(frames[:, :, 4, 60].mean())
print("RESULT", json.dumps({"shape": list(frames.shape), "grown_mb": grown, "ink": ink, "paper": paper}))
"""


@pytest.mark.timeout(300)
def test_a_folder_of_large_pngs_is_read_at_the_run_size_in_bounded_memory(tmp_path) -> None:
    # 10 decoded 4096 x 4096 RGB frames are 480 MB held at once; scaled as read, one frame is.
    folder = big_frames(tmp_path / "frames", 10)
    assert sum(p.stat().st_size for p in folder.iterdir()) < 5_000_000
    done = subprocess.run(
        [sys.executable, "-c", MEASURE, str(folder), "10"],
        cwd=ROOT,
        env=dict(os.environ, OMP_NUM_THREADS="1"),
        capture_output=True,
        text=True,
        timeout=280,
    )
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.split("RESULT")[-1])
    assert result["shape"] == [10, 3, 64, 64]
    assert result["grown_mb"] < 350, f"peak memory grew {result['grown_mb']} MB reading the reference"
    assert result["ink"] < 0.1 and result["paper"] > 0.9  # the diagonal black, the corner white: the frames were read


def test_each_sampled_file_is_decoded_once_and_scaled(tmp_path, monkeypatch) -> None:
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in range(3):
        Image.new("RGB", (40, 20), (80 * i, 0, 0)).save(folder / f"{i}.png")
    decoded = []
    real = ImageFile.ImageFile.load
    monkeypatch.setattr(ImageFile.ImageFile, "load", lambda self: decoded.append(self.size) or real(self))
    out = load_reference(folder, 6, 16)  # every file sampled twice
    assert tuple(out.shape) == (6, 3, 16, 16) and len(decoded) == 3
    np.testing.assert_allclose(out[:, 0, 8, 8].numpy() * 255, [0, 0, 80, 80, 160, 160], atol=1)
    assert float(out[0, :, 0, 0].min()) == 1.0  # letterboxed on white


def test_the_total_pixel_cap_is_checked_from_the_headers(tmp_path, monkeypatch) -> None:
    over = REFERENCE_LIMITS.total_pixels // (4096 * 4096) + 1
    folder = big_frames(tmp_path / "frames", over)
    decoded = []
    real = ImageFile.ImageFile.load
    monkeypatch.setattr(ImageFile.ImageFile, "load", lambda self: decoded.append(self.size) or real(self))
    with pytest.raises(AnimationError, match=f"the {over} reference frames to read hold .* pixels, over") as exc:
        load_reference(folder, 120, 64)
    assert "\n" not in str(exc.value) and decoded == []


@pytest.mark.timeout(60)
def test_a_pipe_or_a_device_is_refused_at_once(tmp_path) -> None:
    fifo = tmp_path / "reference.gif"
    os.mkfifo(fifo)  # opening it would wait for a writer for ever
    for source in (Path("/dev/zero"), fifo):
        with pytest.raises(AnimationError, match="is not a regular file or a folder"):
            frame_count(source)
        with pytest.raises(AnimationError, match="is not a regular file or a folder"):
            load_reference(source, 4, 32)
    folder = tmp_path / "frames"
    folder.mkdir()
    Image.new("RGB", (8, 8)).save(folder / "000.png")
    os.mkfifo(folder / "001.png")
    with pytest.raises(AnimationError, match="001.png in the reference folder is not a regular file"):
        frame_count(folder)
    with pytest.raises(AnimationError, match="001.png in the reference folder is not a regular file"):
        load_reference(folder, 2, 8)


@pytest.mark.timeout(120)
def test_fit_with_a_pipe_as_reference_fails_in_one_line(tmp_path, capsys) -> None:
    fifo = tmp_path / "reference.mp4"
    os.mkfifo(fifo)
    for frames in ([], ["--frames", "4"]):
        capsys.readouterr()
        argv = ["fit", str(SKETCH), "--reference", str(fifo), "-o", str(tmp_path / "out"), "--steps", "1", *frames]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("livesketch: error: the reference reference.mp4 is not a regular file") and (
            err.count("\n") == 1
        ), err
