"""Reference videos within pixel caps: decompression bombs are refused from the header, before any
frame is decoded, and only the sampled frames are kept."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest
from PIL import Image, ImageFile

from livesketch.bench.io import gif_bomb
from livesketch.errors import AnimationError
from livesketch.optim import reference
from livesketch.optim.reference import load_reference


@pytest.fixture()
def decodes(monkeypatch):
    """Counts the frames Pillow decodes."""
    seen = []
    real = ImageFile.ImageFile.load

    def load(self):
        seen.append(self.size)
        return real(self)

    monkeypatch.setattr(ImageFile.ImageFile, "load", load)
    return seen


def test_a_gif_bomb_is_refused_before_any_frame_is_decoded(tmp_path, decodes):
    path = tmp_path / "bomb.gif"
    path.write_bytes(gif_bomb())
    assert path.stat().st_size < 20_000
    with pytest.raises(AnimationError, match="400 frames of 4000 x 4000 pixels") as exc:
        load_reference(path, 24, 64)
    assert "\n" not in str(exc.value)
    assert decodes == []


def test_a_frame_over_the_pixel_cap_is_refused_undecoded(tmp_path, decodes, monkeypatch):
    path = tmp_path / "wide.gif"
    path.write_bytes(gif_bomb(frames=1, width=5000, height=4000))
    with pytest.raises(AnimationError, match="5000 x 4000 pixels, over"):
        load_reference(path, 4, 32)
    assert decodes == []
    png = tmp_path / "frames"
    png.mkdir()
    Image.new("RGB", (64, 64)).save(png / "0.png")
    monkeypatch.setattr(reference, "MAX_FRAME_PIXELS", 1000)
    with pytest.raises(AnimationError, match="64 x 64 pixels, over 1000"):
        load_reference(png, 2, 32)


def test_gif_frames_are_decoded_once_each_and_only_the_sampled_kept(tmp_path, decodes):
    frames = np.zeros((40, 8, 8, 3), dtype=np.uint8)
    frames[np.arange(40), :, :, 0] = np.arange(40)[:, None, None] * 6
    path = tmp_path / "ramp.gif"
    iio.imwrite(path, frames, duration=50, loop=0)
    out = load_reference(path, 5, 8)
    assert out.shape == (5, 3, 8, 8)
    # sample_times(40, 5) = 0, 10, 20, 29, 39; a GIF decoder composites every frame up to the
    # last one sampled, once each (the total cap bounds that work).
    assert len(decodes) <= 41
    red = out[:, 0, 4, 4].numpy() * 255
    np.testing.assert_allclose(red, [0, 60, 120, 174, 234], atol=3)


def test_an_mp4_keeps_only_the_sampled_frames_and_respects_the_total_cap(tmp_path, monkeypatch):
    frames = np.zeros((12, 16, 16, 3), dtype=np.uint8)
    frames[:, :, :, 1] = np.arange(12)[:, None, None] * 20
    path = tmp_path / "ramp.mp4"
    iio.imwrite(path, frames, fps=8)
    out = load_reference(path, 3, 16)
    assert out.shape == (3, 3, 16, 16)
    assert out[0, 1].mean() < out[1, 1].mean() < out[2, 1].mean()
    monkeypatch.setattr(reference, "MAX_TOTAL_PIXELS", 16 * 16 * 5)
    with pytest.raises(AnimationError, match="6 frames of 16 x 16 pixels"):
        load_reference(path, 3, 16)
