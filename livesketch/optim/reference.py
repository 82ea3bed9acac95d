"""Reference videos for ``fit``: read a GIF, an MP4 (or other ffmpeg video), a folder of PNGs or an
animated SVG, and bring it to the animation's frame count and square render size.

Time: raster videos are sampled at the nearest source frame of F evenly spaced times from the first
to the last frame (blending neighbours would ghost the strokes); an animated SVG is resampled in
vector form (:meth:`Animation.resample`) and rendered with cairosvg. Space: each frame is scaled to
fit the square (aspect kept, centred, like the SVG viewBox's default ``xMidYMid meet``) on white;
transparency is composited over white. Memory: every kept frame is brought to the run's size as soon
as it is decoded, so a full-size frame is never held beyond the one being read; the caps
(:data:`livesketch.limits.REFERENCE_LIMITS`) are checked from the headers before anything is decoded.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import torch
from PIL import Image

from livesketch.errors import AnimationError
from livesketch.limits import REFERENCE_LIMITS

#: the most source frames read from one reference
MAX_FRAMES = REFERENCE_LIMITS.frames
#: the most pixels of one source frame, and decoded over the whole source (frames x width x
#: height: what a sequential decoder works through), checked before decoding (bombs)
MAX_FRAME_PIXELS = REFERENCE_LIMITS.frame_pixels
MAX_TOTAL_PIXELS = REFERENCE_LIMITS.total_pixels
#: animations Pillow decodes frame by frame (header first); the rest go through ffmpeg
PILLOW_SUFFIXES = (".gif", ".apng", ".png", ".webp")
VIDEO_SUFFIXES = (".mp4", ".webm", ".mov", ".avi", ".mkv")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".webp")
_HOW = "give a GIF, an MP4, a folder of PNG frames or an animated SVG"


def _natural_key(path: Path) -> list:
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", path.name)]


def _to_rgb(image: Image.Image) -> Image.Image:
    """RGB on white, whatever the mode (palette, grey, alpha); an RGB image as it is (no full-size copies)."""
    if image.mode == "RGB":
        return image
    rgba = image.convert("RGBA")
    white = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
    return Image.alpha_composite(white, rgba).convert("RGB")


def fit_square(image: Image.Image, size: int) -> np.ndarray:
    """(size, size, 3) float32 in [0, 1]: the image scaled to fit, centred on white."""
    image = _to_rgb(image)
    w, h = image.size
    k = size / max(w, h)
    nw, nh = max(1, round(w * k)), max(1, round(h * k))
    if (nw, nh) != (w, h):
        image = image.resize((nw, nh), Image.Resampling.LANCZOS if k < 1 else Image.Resampling.BICUBIC)
    canvas = Image.new("RGB", (size, size), (255, 255, 255))
    canvas.paste(image, ((size - nw) // 2, (size - nh) // 2))
    return np.asarray(canvas, dtype=np.float32) / 255.0


def _array_images(frames: np.ndarray) -> list[Image.Image]:
    arr = np.asarray(frames)
    if arr.ndim == 3:
        arr = arr[..., None]
    if arr.ndim != 4 or arr.shape[-1] not in (1, 3, 4) or len(arr) == 0:
        raise AnimationError("a reference array must be (T, H, W), (T, H, W, 3) or (T, H, W, 4); reshape it")
    if arr.dtype != np.uint8:
        arr = (np.clip(arr.astype(np.float64), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    if arr.shape[-1] == 1:
        arr = arr[..., 0]
    return [Image.fromarray(a) for a in arr]


def _check_pixels(width: int, height: int, count: int) -> None:
    """Refuse, before decoding, a reference whose frames or whole decode are too large."""
    if width * height > MAX_FRAME_PIXELS:
        raise AnimationError(
            f"the reference's frames are {width} x {height} pixels, over {MAX_FRAME_PIXELS} each; scale it down first"
        )
    if count > MAX_FRAMES:
        raise AnimationError(f"the reference video has more than {MAX_FRAMES} frames; trim it first")
    if count * width * height > MAX_TOTAL_PIXELS:
        raise AnimationError(
            f"the reference has {count} frames of {width} x {height} pixels, over {MAX_TOTAL_PIXELS} pixels to decode; "
            "trim or scale it down first"
        )


def _pillow_frames(path: Path, frames: int, size: int) -> np.ndarray:
    """The sampled frames of an image-format animation (GIF, APNG, WebP), decoding only up to them.

    The header gives the frame size and count without decoding, so a decompression bomb is
    refused before any pixel is decoded.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(path) as image:
                count = getattr(image, "n_frames", 1)
                _check_pixels(*image.size, count)
                picked = []
                for i in sample_times(count, frames):
                    image.seek(int(i))
                    picked.append(fit_square(image, size))
    except AnimationError:
        raise
    except (Image.DecompressionBombError, Image.DecompressionBombWarning):
        raise AnimationError(f"the reference {path.name} is too large to decode; scale it down first") from None
    except Exception as exc:
        raise AnimationError(f"cannot read the reference video {path.name} ({type(exc).__name__}); {_HOW}") from None
    return np.stack(picked)


def _video_count(path: Path) -> int:
    """How many frames an ffmpeg video has (a decoding pass, within the pixel caps)."""
    import imageio.v3 as iio

    _, height, width = iio.improps(path).shape[:3]
    _check_pixels(width, height, 1)
    count = 0
    for _ in iio.imiter(path):
        count += 1
        _check_pixels(width, height, count)
    if not count:
        raise AnimationError(f"the reference has no frames; {_HOW}")
    return count


def _video_frames(path: Path, frames: int, size: int) -> np.ndarray:
    """The sampled frames of an ffmpeg video: one pass counts the frames (within the pixel caps),
    a second keeps only the sampled ones, each scaled down as soon as it is decoded."""
    import imageio.v3 as iio

    try:
        wanted = sample_times(_video_count(path), frames).tolist()
        keep, kept = set(wanted), {}
        for i, frame in enumerate(iio.imiter(path)):
            if i in keep:
                kept[i] = fit_square(Image.fromarray(np.asarray(frame)), size)
            if i >= wanted[-1]:
                break
    except AnimationError:
        raise
    except Exception as exc:
        raise AnimationError(f"cannot read the reference video {path.name} ({type(exc).__name__}); {_HOW}") from None
    return np.stack([kept[i] for i in wanted])


def _fitted(path: Path, size: int) -> np.ndarray:
    """One frame file scaled to the run's square as soon as it is decoded (a JPEG decoded at a
    reduced scale already), so its full size is never kept."""
    with Image.open(path) as image:
        _check_pixels(*image.size, 1)
        image.draft(None, (size, size))
        return fit_square(image, size)


def _folder_files(path: Path) -> list[Path]:
    """The folder's PNG/JPEG frames in natural name order, each a regular file (no pipe, no device)."""
    files = sorted((p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES), key=_natural_key)
    if not files:
        raise AnimationError(f"the reference folder {path} holds no PNG/JPEG frames; {_HOW}")
    if len(files) > MAX_FRAMES:
        raise AnimationError(f"the reference folder has more than {MAX_FRAMES} frames; keep fewer")
    for file in files:
        if not file.is_file():
            raise AnimationError(
                f"{file.name} in the reference folder is not a regular file; keep only PNG/JPEG frames"
            )
    return files


def _check_folder_pixels(files: list[Path]) -> None:
    """Refuse, from the headers alone, frames over the per-frame cap or more pixels in all than the total cap."""
    total = 0
    for file in files:
        with Image.open(file) as image:
            _check_pixels(*image.size, 1)
            total += image.size[0] * image.size[1]
    if total > MAX_TOTAL_PIXELS:
        raise AnimationError(
            f"the {len(files)} reference frames to read hold {total} pixels, over {MAX_TOTAL_PIXELS}; "
            "use fewer or smaller frames"
        )


def _folder_frames(path: Path, frames: int, size: int) -> np.ndarray:
    """The folder's files at the sampled times, each decoded once and scaled at once (the others are never opened)."""
    files = _folder_files(path)
    wanted = sample_times(len(files), frames).tolist()
    try:
        _check_folder_pixels([files[i] for i in sorted(set(wanted))])
        fitted = {}
        for i in wanted:
            if i not in fitted:
                fitted[i] = _fitted(files[i], size)
    except AnimationError:
        raise
    except Exception as exc:
        raise AnimationError(f"cannot read a frame in {path} ({type(exc).__name__}); {_HOW}") from None
    return np.stack([fitted[i] for i in wanted])


def _svg_frames(path: Path, frames: int, size: int) -> np.ndarray:
    import io

    import cairosvg

    import livesketch

    animation = livesketch.load_animation(path).resample(frames)
    out = []
    for i in range(frames):
        png = cairosvg.svg2png(bytestring=animation.frame_svg(i).encode("utf-8"), output_width=size, output_height=size)
        out.append(fit_square(Image.open(io.BytesIO(png)), size))
    return np.stack(out)


def sample_times(num_source: int, frames: int) -> np.ndarray:
    """Indices of the source frames nearest to F evenly spaced times from first to last."""
    if frames == 1:
        return np.zeros(1, dtype=np.int64)
    return np.rint(np.linspace(0.0, num_source - 1, frames)).astype(np.int64)


def _existing(source: str | Path) -> Path:
    """The reference's path, once it is a folder or a regular file (a pipe would block the read forever)."""
    path = Path(source)
    if not path.exists():
        raise AnimationError(f"the reference {path} does not exist; {_HOW}")
    if not (path.is_dir() or path.is_file()):
        raise AnimationError(f"the reference {path.name} is not a regular file or a folder (a pipe, a device?); {_HOW}")
    return path


def frame_count(source: str | Path | np.ndarray) -> int:
    """How many frames the reference has of its own: what ``fit`` makes by default.

    Read from the header where the format has one (GIF, APNG, WebP), by a decoding pass for
    ffmpeg videos, by counting files or keyframes otherwise.
    """
    if isinstance(source, np.ndarray):
        return len(_array_images(source))
    path = _existing(source)
    suffix = path.suffix.lower()
    try:
        if path.is_dir():
            return len(_folder_files(path))
        if suffix == ".svg":
            import livesketch

            return livesketch.load_animation(path).num_frames
        if suffix in PILLOW_SUFFIXES:
            with Image.open(path) as image:
                count = getattr(image, "n_frames", 1)
                _check_pixels(*image.size, count)
                return count
        if suffix in VIDEO_SUFFIXES:
            return _video_count(path)
    except AnimationError:
        raise
    except Exception as exc:
        raise AnimationError(f"cannot read the reference video {path.name} ({type(exc).__name__}); {_HOW}") from None
    raise AnimationError(f"the reference {path.name} has an unknown type; {_HOW}")


def load_reference(source: str | Path | np.ndarray, frames: int, size: int) -> torch.Tensor:
    """The reference as (F, 3, size, size) float32 in [0, 1] on white.

    ``source``: a GIF/MP4/... video file, a folder of PNG/JPEG frames (natural name order), an
    animated SVG (SMIL-keyframed, as livesketch writes), or an array (T, H, W[, C]) of frames.
    """
    if isinstance(source, np.ndarray):
        images = _array_images(source)
    else:
        path = _existing(source)
        if path.is_dir():
            return torch.from_numpy(_folder_frames(path, frames, size)).permute(0, 3, 1, 2).contiguous()
        elif path.suffix.lower() == ".svg":
            return torch.from_numpy(_svg_frames(path, frames, size)).permute(0, 3, 1, 2).contiguous()
        elif path.suffix.lower() in PILLOW_SUFFIXES:
            return torch.from_numpy(_pillow_frames(path, frames, size)).permute(0, 3, 1, 2).contiguous()
        elif path.suffix.lower() in VIDEO_SUFFIXES:
            return torch.from_numpy(_video_frames(path, frames, size)).permute(0, 3, 1, 2).contiguous()
        else:
            raise AnimationError(f"the reference {path.name} has an unknown type; {_HOW}")
    if not images:
        raise AnimationError(f"the reference has no frames; {_HOW}")
    picked = [fit_square(images[i], size) for i in sample_times(len(images), frames)]
    return torch.from_numpy(np.stack(picked)).permute(0, 3, 1, 2).contiguous()
