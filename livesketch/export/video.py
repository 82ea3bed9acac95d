"""GIF and MP4 of an animation, streamed: each frame's SVG is rasterised by cairosvg on white and
handed to the encoder before the next one is drawn, so memory holds one frame whatever the count.

The GIF is written block by block with Pillow's GIF encoder (``save_all`` would keep every frame
until the end); the MP4 is encoded by the ffmpeg that imageio-ffmpeg ships, fed through a pipe.
What an export may hold (frames, pixels, frame rate) is :data:`livesketch.limits.EXPORT_LIMITS`.
"""

from __future__ import annotations

import io
import subprocess
import tempfile
from collections.abc import Iterable, Iterator
from fractions import Fraction
from pathlib import Path

import cairosvg
import numpy as np
from PIL import GifImagePlugin, Image, ImageChops

from livesketch.errors import AnimationError, one_line
from livesketch.export.animated import Animated, check_frame_count
from livesketch.export.svg import frame_svg
from livesketch.limits import EXPORT_LIMITS


def frame_size(animation: Animated, size: int) -> tuple[int, int]:
    """(width, height) in pixels: the longer side is ``size``, both even (H.264 needs that)."""
    lo, hi = EXPORT_LIMITS.min_side, EXPORT_LIMITS.max_side
    if not isinstance(size, (int, np.integer)) or not lo <= size <= hi:
        raise AnimationError(f"size must be a whole number of pixels from {lo} to {hi}")
    vb = animation.sketch.viewbox
    longest = max(vb.doc_width, vb.doc_height)
    width = max(2, int(round(size * vb.doc_width / longest / 2)) * 2)
    height = max(2, int(round(size * vb.doc_height / longest / 2)) * 2)
    return width, height


def check_raster(animation: Animated, size: int) -> tuple[int, int]:
    """The frame size, once the frame count and the pixels to draw are known to be within the caps
    (the work of an export grows with both; refused before the first frame is drawn)."""
    width, height = frame_size(animation, size)
    count = check_frame_count(animation)
    if count * width * height > EXPORT_LIMITS.pixels:
        raise AnimationError(
            f"{count} frames of {width} x {height} pixels are over the {EXPORT_LIMITS.pixels} pixels a GIF or MP4 "
            "export draws; lower the size or resample the animation to fewer frames"
        )
    return width, height


def check_timing(animation: Animated) -> float:
    """The fps, once a GIF and an MP4 can both play it (a GIF's delays are whole hundredths of a
    second, ffmpeg's rates rationals; an SVG's ``dur`` can say anything)."""
    fps = animation.fps
    if not EXPORT_LIMITS.min_fps <= fps <= EXPORT_LIMITS.max_fps:
        raise AnimationError(
            f"the animation plays {fps:.3g} frames per second; a GIF or MP4 takes {EXPORT_LIMITS.min_fps:g} to "
            f"{EXPORT_LIMITS.max_fps:g}: change the animation's dur (or fps)"
        )
    return fps


def iter_frames(animation: Animated, size: int = 512) -> Iterator[np.ndarray]:
    """(H, W, 3) uint8 frames on a white background, each drawn only when the caller takes it."""
    width, height = check_raster(animation, size)
    for points in animation.frames:
        png = cairosvg.svg2png(
            bytestring=frame_svg(animation.sketch, points).encode("utf-8"),
            output_width=width,
            output_height=height,
            background_color="white",
        )
        yield np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def raster_frames(animation: Animated, size: int = 512) -> np.ndarray:
    """(F, H, W, 3) uint8 frames on a white background, all at once (for callers that need them together)."""
    width, height = check_raster(animation, size)
    out = np.empty((len(animation.frames), height, width, 3), dtype=np.uint8)
    for i, frame in enumerate(iter_frames(animation, size)):
        out[i] = frame
    return out


def _gif_blocks(image: Image.Image, previous: Image.Image | None, delay_ms: int) -> list[bytes]:
    """One frame's GIF blocks, its own adaptive palette: the first with the file's header and
    endless loop, each later one only the box that changed since the frame before."""
    if previous is None:
        indexed = image.convert("P", palette=Image.Palette.ADAPTIVE)
        header, _ = GifImagePlugin.getheader(indexed, info={"loop": 0, "duration": delay_ms})
        return [*header, *GifImagePlugin.getdata(indexed, duration=delay_ms)]
    box = ImageChops.difference(image, previous).getbbox() or (0, 0, 1, 1)
    indexed = image.crop(box).convert("P", palette=Image.Palette.ADAPTIVE)
    return GifImagePlugin.getdata(indexed, offset=box[:2], duration=delay_ms, include_color_table=True)


def write_gif(
    animation: Animated, path: str | Path, size: int = 512, frames: Iterable[np.ndarray] | None = None
) -> Path:
    """Write a looping GIF at the animation's fps, one frame at a time; ``frames`` are the already
    rasterised frames in order (any iterable, read once), drawn here when None."""
    delay_ms = 10 * max(1, round(100 / check_timing(animation)))
    check_raster(animation, size)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    frames = iter_frames(animation, size) if frames is None else frames
    with open(path, "wb") as fp:
        previous = None
        for frame in frames:
            image = Image.fromarray(np.asarray(frame, dtype=np.uint8))
            fp.write(b"".join(_gif_blocks(image, previous, delay_ms)))
            previous = image
        fp.write(b";")
    return path


class Mp4Encoder:
    """An H.264 MP4 (yuv420p, plays in browsers) encoded by ffmpeg from frames appended one at a
    time. ffmpeg's own log is kept out of the terminal; its failure (a full disk...) is an OSError
    naming its first complaint, not a silently broken file."""

    def __init__(self, animation: Animated, path: str | Path, size: int = 512) -> None:
        import imageio_ffmpeg

        fps = Fraction(check_timing(animation)).limit_denominator(1_000_000)
        self.width, self.height = check_raster(animation, size)
        self.path = Path(path)
        if self.path.exists() and not self.path.is_file():
            raise AnimationError(f"{self.path} is a folder or a device, not a file; give a file path for the MP4")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._log = tempfile.TemporaryFile()
        command = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-v", "error", "-f", "rawvideo", "-pix_fmt", "rgb24"]
        command += ["-s", f"{self.width}x{self.height}", "-r", str(fps), "-i", "-", "-an", "-vcodec", "libx264"]
        command += ["-pix_fmt", "yuv420p", "-f", "mp4", f"file:{self.path}"]  # never a URL
        self._ffmpeg = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._log)

    def append(self, frame: np.ndarray) -> None:
        """Encode the next (H, W, 3) uint8 frame."""
        try:
            self._ffmpeg.stdin.write(np.ascontiguousarray(frame, dtype=np.uint8).tobytes())
        except BrokenPipeError:  # ffmpeg stopped early: its log says why
            self.close()
            raise OSError("ffmpeg stopped taking frames for the MP4") from None

    def close(self) -> None:
        """Finish the file; raise OSError if ffmpeg did not."""
        if self._ffmpeg.stdin.closed:
            return
        try:
            self._ffmpeg.stdin.close()
        except BrokenPipeError:
            pass
        code = self._ffmpeg.wait()
        self._log.seek(0)
        said = self._log.read().decode("utf-8", "replace").strip()
        self._log.close()
        if code != 0:
            reason = one_line(said.split("] ", 1)[-1] if said.startswith("[") else said, 160)
            raise OSError(f"ffmpeg could not write the MP4 ({reason or f'exit status {code}'})")

    def passing(self, frames: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
        """The frames, each encoded here as it passes on (one rasterisation feeding two writers)."""
        for frame in frames:
            self.append(frame)
            yield frame

    def __enter__(self) -> Mp4Encoder:
        return self

    def __exit__(self, kind, exc, trace) -> None:
        if kind is None:
            self.close()
        else:
            self._ffmpeg.kill()
            self._ffmpeg.wait()
            self._log.close()


def write_mp4(
    animation: Animated, path: str | Path, size: int = 512, frames: Iterable[np.ndarray] | None = None
) -> Path:
    """Write an H.264 MP4, one frame at a time; ``frames`` are already rasterised frames (any iterable)."""
    with Mp4Encoder(animation, path, size) as encoder:
        for frame in iter_frames(animation, size) if frames is None else frames:
            encoder.append(frame)
    return encoder.path
