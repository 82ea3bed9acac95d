"""``fit``: the field follows a reference video rendered by cairosvg (not the project's rasterizer)
from the example figure under known per-frame transforms plus a local wiggle; reference readers."""

from __future__ import annotations

import io

import cairosvg
import imageio.v3 as iio
import numpy as np
import pytest
import torch
from conftest import FIGURE
from PIL import Image

import livesketch
from livesketch.errors import AnimationError
from livesketch.limits import LIMITS
from livesketch.optim.fit import FitConfig, fit, pyramid_loss
from livesketch.optim.reference import frame_count, load_reference, sample_times

FRAMES = 8
SIZE = 256


def true_motion(sketch, frames: int = FRAMES, wiggle: float = 1.5) -> np.ndarray:
    """(F, N, 2): per-frame translation, rotation and anisotropic scaling about the centre, plus a
    smooth non-affine wave of ``wiggle`` px that only the local path can produce."""
    c = sketch.centre()
    p = sketch.points - c
    x, y = sketch.points[:, 0], sketch.points[:, 1]
    out = []
    for f in range(frames):
        ph = 2 * np.pi * f / frames
        theta = 0.12 * np.sin(ph)
        rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        scale = np.diag([1 + 0.08 * np.sin(ph + 1), 1 - 0.06 * np.sin(ph)])
        shift = np.array([9 * np.sin(ph), 6 * np.cos(ph) - 6])
        wave = wiggle * np.stack([np.sin(ph + y / 18.0), np.cos(ph + x / 22.0)], axis=1)
        out.append(p @ (rot @ scale).T + c + shift + wave)
    return np.stack(out)


def svg_text(sketch, points: np.ndarray) -> str:
    """A plain SVG of the strokes at ``points``, written here so the reference is independent of
    the project's exporter and rasterizer."""
    paths = []
    for s in range(sketch.num_strokes):
        q = points[sketch.offsets[s] : sketch.offsets[s + 1]]
        d = f"M {q[0, 0]:.4f} {q[0, 1]:.4f} " + " ".join(
            f"C {a[0]:.4f} {a[1]:.4f} {b[0]:.4f} {b[1]:.4f} {e[0]:.4f} {e[1]:.4f}"
            for a, b, e in zip(q[1::3], q[2::3], q[3::3])
        )
        paths.append(
            f'<path d="{d}" fill="none" stroke="black" stroke-width="{sketch.widths[s]}" '
            'stroke-linecap="round" stroke-linejoin="round"/>'
        )
    return (
        '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256" viewBox="0 0 256 256">'
        f'<rect width="256" height="256" fill="white"/>{"".join(paths)}</svg>'
    )


def write_png_folder(sketch, truth: np.ndarray, folder) -> None:
    folder.mkdir()
    for i, points in enumerate(truth):
        cairosvg.svg2png(
            bytestring=svg_text(sketch, points).encode(),
            write_to=str(folder / f"f{i}.png"),
            output_width=SIZE,
            output_height=SIZE,
        )


@pytest.fixture(scope="module")
def sketch():
    return livesketch.load_svg(FIGURE)


def test_fit_recovers_cairo_rendered_motion_within_a_pixel(sketch, tmp_path):
    truth = true_motion(sketch)
    write_png_folder(sketch, truth, tmp_path / "ref")
    still_error = np.linalg.norm(truth - sketch.points[None], axis=-1).mean()
    anim = fit(sketch, tmp_path / "ref", config=FitConfig(frames=FRAMES, size=SIZE, steps=300, device="cpu"))
    error = np.linalg.norm(anim.frames - truth, axis=-1)
    print(
        f"fit: mean control-point error {error.mean():.3f} px (still sketch {still_error:.2f} px), "
        f"max {error.max():.2f} px"
    )
    assert still_error > 5.0
    assert error.mean() < 1.0
    # the work done is bounded: one render + loss + backward per step (its time: `livesketch bench fit`)
    assert anim.info["steps_done"] == 300 and anim.info["kind"] == "fit" and len(anim.info["loss"]["image"]) == 300


def test_the_local_path_is_needed_for_the_wiggle(sketch):
    # the same problem at 128 px and 150 steps: with the local path the wave is followed, without not
    truth = true_motion(sketch, frames=4, wiggle=3.0)
    ref = np.stack([_render(sketch, p, 128) for p in truth])
    cfg = dict(frames=4, size=128, steps=150, device="cpu")
    full = np.linalg.norm(fit(sketch, ref, config=FitConfig(**cfg)).frames - truth, axis=-1).mean()
    rigid = np.linalg.norm(fit(sketch, ref, config=FitConfig(local=False, **cfg)).frames - truth, axis=-1).mean()
    assert full < 0.75 * rigid, (full, rigid)


def _render(sketch, points: np.ndarray, size: int) -> np.ndarray:
    png = cairosvg.svg2png(bytestring=svg_text(sketch, points).encode(), output_width=size, output_height=size)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def _numbered_frames(count: int, size: int = 24) -> np.ndarray:
    """Frame k is white with a black square at column 2k (so its index can be read back)."""
    frames = np.full((count, size, size, 3), 255, dtype=np.uint8)
    for k in range(count):
        frames[k, 8:14, 2 * k : 2 * k + 2] = 0
    return frames


def _index_of(frame: torch.Tensor) -> int:
    ink = 1.0 - frame.mean(dim=0)
    cols = torch.nonzero(ink.sum(dim=0) > 1.0).flatten()
    return int(cols.min()) // 2


@pytest.mark.parametrize("kind", ["gif", "mp4", "folder", "array"])
def test_reference_readers_sample_frames_in_time(tmp_path, kind):
    src = _numbered_frames(10)
    if kind == "gif":
        path = tmp_path / "ref.gif"
        iio.imwrite(path, src, duration=100, loop=0)
    elif kind == "mp4":
        path = tmp_path / "ref.mp4"
        big = np.repeat(np.repeat(src, 4, axis=1), 4, axis=2)  # codecs want sizes in multiples of 16
        iio.imwrite(path, big, fps=10, codec="libx264", macro_block_size=16)
    elif kind == "folder":
        path = tmp_path / "frames"
        path.mkdir()
        for k, frame in enumerate(src):
            Image.fromarray(frame).save(path / f"frame_{k}.png")  # natural order: 2 before 10
    else:
        path = src
    assert frame_count(path) == 10  # what fit makes by default
    ref = load_reference(path, 4, 24)
    assert ref.shape == (4, 3, 24, 24) and ref.dtype == torch.float32
    assert [_index_of(f) for f in ref] == sample_times(10, 4).tolist() == [0, 3, 6, 9]


def test_fit_makes_as_many_frames_as_the_reference_unless_told(tmp_path):
    path = tmp_path / "twelve.gif"
    iio.imwrite(path, _numbered_frames(12), duration=100, loop=0)
    assert FitConfig().for_reference(path).frames == 12
    assert FitConfig(frames=5).for_reference(path).frames == 5
    assert FitConfig().for_reference(np.zeros((LIMITS.frames + 30, 4, 4), np.uint8)).frames == LIMITS.frames
    with pytest.raises(AnimationError, match="for_reference"):
        FitConfig().validate()


def test_reference_letterboxes_on_white_and_composites_alpha():
    wide = np.zeros((1, 10, 20, 4), dtype=np.uint8)
    wide[..., 3] = 255
    wide[0, :, :5, 3] = 0  # transparent left quarter
    ref = load_reference(wide, 1, 20)[0]
    assert torch.all(ref[:, :5, :] == 1.0) and torch.all(ref[:, 15:, :] == 1.0)  # white bars
    assert torch.all(ref[:, 6:14, 6:] < 0.05) and torch.all(ref[:, 6:14, :4] > 0.95)


def test_animated_svg_reference(tmp_path, sketch):
    truth = true_motion(sketch, frames=4)
    anim = livesketch.Animation(sketch, truth, fps=8.0)
    path = anim.write_svg(tmp_path / "ref.svg")
    assert frame_count(path) == 4
    ref = load_reference(path, 4, 64)
    direct = np.stack([_render(sketch, p, 64) for p in truth]).astype(np.float32) / 255.0
    assert np.abs(ref.permute(0, 2, 3, 1).numpy() - direct).mean() < 0.01


@pytest.mark.parametrize("bad", ["missing.gif", "notes.txt", "empty_dir"])
def test_reference_errors_are_one_line(tmp_path, bad):
    path = tmp_path / bad
    if bad == "notes.txt":
        path.write_text("hello")
    if bad == "empty_dir":
        path.mkdir()
    for read in (lambda: load_reference(path, 4, 32), lambda: frame_count(path)):
        with pytest.raises(AnimationError) as err:
            read()
        assert "\n" not in str(err.value) and "GIF" in str(err.value)


def test_pyramid_loss_reaches_further_than_pixels():
    a = torch.ones(1, 3, 64, 64)
    a[..., 30:32, 10:12] = 0.0
    b = torch.ones(1, 3, 64, 64)
    b[..., 30:32, 20:22] = 0.0  # 10 px away: no overlap
    pa = a.clone().requires_grad_(True)
    pyramid_loss(pa, b, 0, 1.0).backward()
    near_target = pa.grad[..., 30:32, 20:22].abs().sum()
    pa.grad = None
    pyramid_loss(pa, b, 5, 1.0).backward()
    # with the pyramid the pixels between the two squares get a gradient; pixel MSE gives none
    assert pa.grad[..., 30:32, 13:19].abs().sum() > 0 and near_target > 0
    assert pyramid_loss(b, b, 5, 1.0) == 0.0
