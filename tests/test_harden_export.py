"""Exports with bounded memory and one-line errors: GIF, MP4 and per-frame SVGs stream one frame at
a time, refuse past the caps of ``livesketch.limits.EXPORT_LIMITS`` before drawing anything, and
every failed write (a full disk, a folder, a pipe, a special file, damaged model weights for
``eval --clip``) is one line with exit status 2."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import livesketch
from livesketch.cli import main
from livesketch.errors import AnimationError, MetricModelError
from livesketch.export import frames as frame_files
from livesketch.export import outputs, video
from livesketch.limits import EXPORT_LIMITS, ExportLimits

ROOT = Path(__file__).resolve().parents[1]


def animated_svg(keyframes: int, dur: str = "1s") -> str:
    """A one-stroke SMIL animation with ``keyframes`` held frames lasting ``dur`` in all."""
    values = ";".join(f"M {10 + k % 7} 20 C 40 {30 + k % 5} 60 70 90 100" for k in range(keyframes))
    return (
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 128 128">'
        '<path d="M 10 20 C 40 30 60 70 90 100" stroke="black" stroke-width="4" fill="none">'
        f'<animate attributeName="d" dur="{dur}" repeatCount="indefinite" calcMode="discrete" values="{values}"/>'
        "</path></svg>"
    )


def still(frames: int) -> livesketch.Animation:
    """An animation of ``frames`` equal frames of one stroke (built without parsing anything)."""
    sketch = livesketch.Sketch.from_strokes([np.array([[20, 20], [60, 30], [90, 70], [120, 110]], float)])
    return livesketch.Animation(sketch, np.repeat(sketch.points[None], frames, axis=0))


def refused(capsys, argv: list[str]) -> str:
    """The one line ``livesketch ARGV`` printed on stderr, once it exited with status 2."""
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("livesketch: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


MEASURE = """
import resource, sys
from livesketch.animation import load_animation
from livesketch.cli import main
from livesketch.export import outputs
svg, out = sys.argv[1], sys.argv[2]
load_animation(svg)  # the parser's own memory comes before the baseline
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
codes = [main(["export", svg, "--to", fmt, "-o", f"{out}/cli.{fmt}", "--size", "256"]) for fmt in ("gif", "mp4")]
outputs.save(load_animation(svg), f"{out}/run", {"gif", "mp4", "frames"}, size=256)
print("RESULT", *codes, (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) // 1024)
"""


@pytest.mark.timeout(300)
def test_many_keyframes_export_frame_by_frame_in_bounded_memory(tmp_path) -> None:
    # 200 frames of 256 x 256 RGB are 39 MB held at once; streamed, one frame (0.2 MB) is.
    svg = tmp_path / "long.svg"
    svg.write_text(animated_svg(200, "20s"), encoding="utf-8")
    done = subprocess.run(
        [sys.executable, "-c", MEASURE, str(svg), str(tmp_path)],
        cwd=ROOT,
        env=dict(os.environ, OMP_NUM_THREADS="1"),
        capture_output=True,
        text=True,
        timeout=280,
    )
    assert done.returncode == 0, done.stderr
    gif_code, mp4_code, grown_mb = done.stdout.split("RESULT")[-1].split()
    assert (gif_code, mp4_code) == ("0", "0")
    assert int(grown_mb) < 20, f"peak memory grew {grown_mb} MB while exporting"
    for gif in (tmp_path / "cli.gif", tmp_path / "run" / "animation.gif"):
        with Image.open(gif) as image:
            assert image.n_frames == 200 and image.size == (256, 256) and image.info["duration"] == 100
    assert (tmp_path / "run" / "animation.mp4").stat().st_size > 1000 and (tmp_path / "cli.mp4").stat().st_size > 1000
    assert len(list((tmp_path / "run" / "frames").glob("frame_*.svg"))) == 200


def test_past_the_frame_cap_the_cli_refuses_in_one_line(tmp_path, capsys) -> None:
    svg = tmp_path / "endless.svg"
    svg.write_text(animated_svg(EXPORT_LIMITS.frames + 1, "1000s"), encoding="utf-8")
    err = refused(capsys, ["export", str(svg), "--to", "gif", "-o", str(tmp_path / "a.gif"), "--size", "16"])
    assert f"{EXPORT_LIMITS.frames + 1} frames, over the {EXPORT_LIMITS.frames}" in err
    assert not (tmp_path / "a.gif").exists()


def test_past_the_frame_cap_every_frame_export_refuses_before_writing(tmp_path) -> None:
    long = still(EXPORT_LIMITS.frames + 1)
    writes = (
        lambda: video.write_gif(long, tmp_path / "out", 16),
        lambda: video.write_mp4(long, tmp_path / "out", 16),
        lambda: frame_files.write(long, tmp_path / "out"),
        lambda: video.raster_frames(long, 16),
    )
    for write in writes:
        with pytest.raises(AnimationError, match=f"over the {EXPORT_LIMITS.frames}"):
            write()
    for asked in ({"gif"}, {"mp4"}, {"frames"}):
        with pytest.raises(AnimationError, match=f"over the {EXPORT_LIMITS.frames}"):
            outputs.save(long, tmp_path / "run", asked, size=16)
    assert not (tmp_path / "out").exists() and not (tmp_path / "run").exists()


def test_past_the_pixel_cap_an_export_is_refused_before_drawing(tmp_path, monkeypatch) -> None:
    with pytest.raises(AnimationError, match=f"over the {EXPORT_LIMITS.pixels} pixels"):
        video.check_raster(still(5000), 4096)  # the finding: 5,000 keyframes at --size 4096
    video.check_raster(still(120), 4096)  # a run's longest, at the largest size
    monkeypatch.setattr(video, "EXPORT_LIMITS", ExportLimits(pixels=3 * 32 * 32))
    with pytest.raises(AnimationError, match="4 frames of 32 x 32 pixels are over the 3072"):
        video.write_mp4(still(4), tmp_path / "a.mp4", 32)
    assert not (tmp_path / "a.mp4").exists()
    video.write_gif(still(3), tmp_path / "a.gif", 32)


@pytest.mark.parametrize("dur", ["0." + "0" * 299 + "1s", "100000000000000000000h"])
def test_a_dur_no_video_can_play_is_one_line(tmp_path, capsys, dur) -> None:
    svg = tmp_path / "odd.svg"
    svg.write_text(animated_svg(3, dur), encoding="utf-8")
    for to in ("gif", "mp4"):
        refused(capsys, ["export", str(svg), "--to", to, "-o", str(tmp_path / f"a.{to}"), "--size", "32"])
        assert not (tmp_path / f"a.{to}").exists()


def test_the_export_frame_rates_are_checked_whatever_made_the_animation(tmp_path) -> None:
    animation = still(3)
    for fps in (1e300, 1e-24, float("nan"), EXPORT_LIMITS.max_fps * 1.01):
        animation.fps = fps  # set after construction: the writers check for themselves
        for write in (video.write_gif, video.write_mp4):
            with pytest.raises(AnimationError, match="frames per second; a GIF or MP4 takes"):
                write(animation, tmp_path / "a.out", 32)
    for fps, delay in ((EXPORT_LIMITS.max_fps, 10), (EXPORT_LIMITS.min_fps, 100_000)):
        animation.fps = fps
        with Image.open(video.write_gif(animation, tmp_path / "edge.gif", 32)) as image:
            assert image.info["duration"] == delay


def test_writes_that_fail_are_one_line(tmp_path, capsys) -> None:
    svg = tmp_path / "a.svg"
    svg.write_text(animated_svg(3), encoding="utf-8")
    folder, taken = tmp_path / "folder", tmp_path / "taken.txt"
    folder.mkdir()
    taken.write_text("mine", encoding="utf-8")
    for to in ("gif", "mp4", "svg", "lottie", "dotlottie", "css"):
        for out in ("/dev/full", str(folder), "/proc/version"):
            if Path(out).exists():
                refused(capsys, ["export", str(svg), "--to", to, "-o", out, "--size", "32"])
    for out in ("/dev/full", str(taken)):
        err = refused(capsys, ["export", str(svg), "--to", "frames", "-o", out])
        assert "is not a folder" in err
    assert taken.read_text(encoding="utf-8") == "mine"


@pytest.mark.timeout(60)
def test_an_mp4_is_never_written_into_a_pipe_or_a_device(tmp_path, capsys) -> None:
    svg = tmp_path / "a.svg"
    svg.write_text(animated_svg(3), encoding="utf-8")
    fifo = tmp_path / "pipe.mp4"
    os.mkfifo(fifo)  # ffmpeg would wait for a reader for ever
    for out in (Path("/dev/full"), fifo):
        err = refused(capsys, ["export", str(svg), "--to", "mp4", "-o", str(out), "--size", "32"])
        assert "is a folder or a device, not a file" in err


@pytest.mark.skipif(not Path("/proc/version").exists(), reason="needs /proc")
def test_an_mp4_that_ffmpeg_fails_to_write_is_an_error_not_a_silent_file(tmp_path) -> None:
    with pytest.raises(OSError, match="ffmpeg could not write the MP4"):
        video.write_mp4(still(3), "/proc/version", 32)


def test_an_mp4_path_is_a_file_never_a_url(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    video.write_mp4(still(3), "data:clip.mp4", 32)  # ffmpeg reads "data:" as a protocol
    assert (tmp_path / "data:clip.mp4").stat().st_size > 100


def test_a_pickled_clip_folder_is_refused_in_one_line(tmp_path, capsys) -> None:
    from tiny_metric_models import make_tiny_clip

    folder = make_tiny_clip(tmp_path / "clip")
    for weights in folder.glob("*.safetensors"):
        weights.unlink()
    marker = tmp_path / "ran"
    (folder / "pytorch_model.bin").write_bytes(pickle.dumps(_Runs(marker)))
    svg = tmp_path / "a.svg"
    svg.write_text(animated_svg(3), encoding="utf-8")
    err = refused(capsys, ["eval", str(svg), "--clip", str(folder)])
    assert "pickled weights that are not plain tensors" in err
    assert not marker.exists()
    from livesketch.metrics.semantic import ClipScorer, ModelSpec

    with pytest.raises(MetricModelError, match="refused unread"):
        ClipScorer(ModelSpec("CLIP", str(folder), "--clip"))


class _Runs:
    """Unpickled, it would create ``marker``: the test that no code in the weights ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))
