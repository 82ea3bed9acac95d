"""The public rasterizer: sketch + points (+ widths) -> frames, differentiable, CPU or CUDA."""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F

from livesketch import checks
from livesketch.errors import SketchError
from livesketch.limits import LIMITS
from livesketch.raster.budget import FILL_SHARE, chunks, frame_bytes
from livesketch.raster.config import RasterConfig
from livesketch.raster.flatten import flatten, segment_counts
from livesketch.raster.kernel import RasterFunction, Scene
from livesketch.raster.layout import Layout
from livesketch.sketch import Sketch


class Rasterizer:
    """Renders one sketch's strokes again and again for new points; the layout is built once.

    ``rasterizer(points, widths=None)`` takes points (F, N, 2) or (N, 2) in canvas px (any float
    tensor, gradients flow back to it) and returns (F, 3, size, size) RGB in [0, 1] on white, on
    the device of ``points``. With ``alpha=True`` it returns (F, 4, size, size) *premultiplied*
    RGBA over transparent black (composite over a background ``bg`` as ``rgb + (1 - a) * bg``).
    Geometry is computed in float64 when the points are a float64 tensor, otherwise (numpy arrays
    included) in float32.
    """

    def __init__(self, sketch: Sketch, size: int = 256, config: RasterConfig = RasterConfig()) -> None:
        if int(size) != size or size < 1:
            raise ValueError("size must be a whole number of pixels >= 1")
        self.sketch = sketch
        self.size = int(size)
        self.config = config
        self._layout = Layout.from_sketch(sketch)
        self._fills = self._layout.num_fills
        self._evenodd = bool(self._layout.fill_evenodd.any())  # known here, so no render waits on the device
        self._unstroked = bool(np.any(np.asarray(sketch.opacities) <= 0))
        self._cache: dict[tuple, Layout] = {}

    @property
    def scale(self) -> float:
        """Internal (supersampled) pixels per canvas pixel."""
        return self.size * self.config.supersample / self.sketch.canvas

    def _layout_on(self, device: torch.device, dtype: torch.dtype) -> Layout:
        key = (str(device), dtype)
        if key not in self._cache:
            self._cache[key] = self._layout.to(device, dtype)
        return self._cache[key]

    def __call__(
        self, points: torch.Tensor | np.ndarray, widths: torch.Tensor | np.ndarray | None = None, *, alpha: bool = False
    ) -> torch.Tensor:
        """Render frames; see the class docstring for shapes and units.

        ``widths`` is (S,) or (F, S) full stroke widths in canvas px (default: the sketch's own).
        """
        if not isinstance(points, torch.Tensor):
            points = torch.as_tensor(np.asarray(points), dtype=torch.float32)
        if points.dim() == 2:
            points = points[None]
        if points.dim() != 3 or points.shape[1:] != (self.sketch.num_points, 2):
            raise ValueError(
                f"points must be (F, {self.sketch.num_points}, 2) or ({self.sketch.num_points}, 2), "
                f"got {tuple(points.shape)}"
            )
        dtype = torch.float64 if points.dtype == torch.float64 else torch.float32
        points = points.to(dtype)
        layout = self._layout_on(points.device, dtype)
        frames = points.shape[0]
        if widths is None:
            widths = layout.widths
        widths = torch.as_tensor(widths, device=points.device).to(dtype)
        s = self.sketch.num_strokes
        if widths.shape not in ((s,), (frames, s)):
            raise ValueError(f"widths must be ({s},) or ({frames}, {s}), got {tuple(widths.shape)}")
        widths = widths.expand(frames, s)
        if frames == 0:
            return points.new_zeros((0, 4 if alpha else 3, self.size, self.size))
        grad = torch.is_grad_enabled() and (points.requires_grad or widths.requires_grad)
        pieces = self._pieces(points, layout)  # flattened once; chunks take their frames' pieces
        with torch.no_grad():
            need = self._frame_bytes(pieces, widths, layout, 4 if alpha else 3)
        spans = chunks(need.tolist(), self.config.memory, self.config.chunk, grad)
        if len(spans) == 1:
            return self._render(pieces, widths, layout, alpha)
        a, b, frame, layer = pieces
        out = []
        for lo, hi in spans:
            keep = ((frame >= lo) & (frame < hi)).nonzero().squeeze(1)
            out.append(self._render((a[keep], b[keep], frame[keep] - lo, layer[keep]), widths[lo:hi], layout, alpha))
        return torch.cat(out)

    @property
    def _grid(self) -> int:
        return math.ceil(self.size * self.config.supersample / self.config.tile)

    def _pieces(self, points: torch.Tensor, layout: Layout) -> tuple[torch.Tensor, ...]:
        """``(a, b, frame, layer)`` of every piece in internal px: stroke pieces, then fill edges."""
        frames = points.shape[0]
        pts = points * self.scale
        if len(layout.segments):
            ctrl = pts[:, layout.segments]
            counts = segment_counts(ctrl, self.config.tolerance * self.config.supersample)
            a, b, frame, segment = flatten(ctrl, counts)
        else:
            a = b = pts.new_zeros((0, 2))
            frame = segment = torch.zeros(0, dtype=torch.long, device=pts.device)
        stroke = layout.segment_stroke[segment]
        parts = [[a], [b], [frame], [2 * stroke + 1]]
        if self._unstroked:
            # Strokes of opacity 0 (fill-only shapes) add no ink and no gradient: skip their pieces.
            drawn = layout.opacities[2 * stroke + 1] > 0
            parts = [[p[0][drawn]] for p in parts]
        if self._fills:
            filled = layout.fill_of_stroke[stroke] >= 0
            # A fill's boundary: the stroke's own pieces plus the implicit closing edge if open.
            fr = torch.arange(frames, device=pts.device)
            parts[0] += [a[filled], pts[:, layout.closing[:, 1]].reshape(-1, 2)]
            parts[1] += [b[filled], pts[:, layout.closing[:, 0]].reshape(-1, 2)]
            parts[2] += [frame[filled], fr.repeat_interleave(len(layout.closing))]
            parts[3] += [2 * stroke[filled], (2 * layout.closing_stroke).repeat(frames)]
        return tuple(torch.cat(p) for p in parts)

    def _frame_bytes(
        self, pieces: tuple[torch.Tensor, ...], widths: torch.Tensor, layout: Layout, channels: int
    ) -> torch.Tensor:
        """(F,) the budget's estimate of each frame's working memory (:mod:`livesketch.raster.budget`)."""
        a, b, frame, layer = (p.detach() for p in pieces)
        grid, tile, frames = self._grid, self.config.tile, widths.shape[0]
        stroke = torch.div(layer, 2, rounding_mode="floor")
        is_stroke = layer % 2 == 1
        radii = widths * (self.scale / 2)
        reach = (
            torch.where(is_stroke, radii[frame, stroke].clamp(min=0), torch.zeros_like(a[:, 0]))
            + 0.5
            + self.config.softness * self.config.supersample
        )
        return frame_bytes(
            a, b, frame, layer, reach, frames, len(layout.opacities), tile, grid, channels, self.config.memory
        )

    def _render(
        self, pieces: tuple[torch.Tensor, ...], widths: torch.Tensor, layout: Layout, alpha: bool
    ) -> torch.Tensor:
        """RGB on white (F, 3, size, size), or premultiplied RGBA with ``alpha``, of one chunk of
        ``widths.shape[0]`` frames whose ``pieces`` are numbered from frame 0."""
        cfg = self.config
        ss = cfg.supersample
        a, b, frame, layer = pieces
        scene = Scene(
            frames=widths.shape[0],
            grid=self._grid,
            tile=cfg.tile,
            ramp=0.5 + cfg.softness * ss,
            frame=frame,
            layer=layer,
            fill_of_stroke=layout.fill_of_stroke,
            fills=self._fills,
            colours=layout.colours if alpha else layout.colours[:, :3],
            opacities=layout.opacities,
            fill=0.0 if alpha else 1.0,
            fill_budget=cfg.memory // FILL_SHARE,
            fill_evenodd=layout.fill_evenodd if self._evenodd else None,
        )
        image = RasterFunction.apply(a, b, widths * (self.scale / 2), scene)
        inner = self.size * ss
        image = image[:, :, :inner, :inner]
        if ss > 1:
            image = F.avg_pool2d(image, ss)
        return image


def render(
    sketch: Sketch, points: torch.Tensor | np.ndarray | None = None, size: int = 256, *, alpha: bool = False, **options
) -> torch.Tensor:
    """Render ``sketch`` (or its strokes at ``points``, (F, N, 2) or (N, 2) canvas px) to frames.

    Returns (F, 3, size, size) RGB in [0, 1] on white, or (F, 4, size, size) premultiplied RGBA
    with ``alpha=True``; differentiable wrt ``points``. ``options`` are :class:`RasterConfig`
    fields (supersample, softness, chunk, tile, tolerance, memory). For repeated calls build a
    :class:`Rasterizer` once instead. A bad argument is a SketchError (one line) before any work.
    """
    unknown = set(options) - set(RasterConfig.__dataclass_fields__)
    if unknown:
        raise TypeError(
            f"unknown render option {sorted(unknown)[0]!r}; use one of {sorted(RasterConfig.__dataclass_fields__)}"
        )
    if not isinstance(sketch, Sketch):
        raise SketchError(f"sketch must be a livesketch.Sketch, not {checks.shown(sketch)}")
    sketch.validate()
    checks.whole(size, "size", 1, LIMITS.render_size, error=SketchError)
    checks.flag(alpha, "alpha", error=SketchError)
    config = _config(options)
    return Rasterizer(sketch, size, config)(_points(sketch, points), alpha=alpha)


#: render's whole-number options and their ranges (None: no upper bound)
_WHOLE_OPTIONS = {"supersample": (1, 16), "chunk": (1, None), "tile": (1, 64), "memory": (1 << 20, 1 << 40)}
#: render's real-number options: (lowest, highest, lowest refused)
_REAL_OPTIONS = {"softness": (0.0, 100.0, False), "tolerance": (0.0, 100.0, True)}


def _config(options: dict) -> RasterConfig:
    """The RasterConfig of render's ``options``, each checked first (a supersample of 10**9
    overflows deep in the kernel, a string fails a comparison)."""
    for name, value in options.items():
        if name in _WHOLE_OPTIONS:
            checks.whole(value, name, *_WHOLE_OPTIONS[name], error=SketchError)
        else:
            lo, hi, above = _REAL_OPTIONS[name]
            checks.number(value, name, lo, hi, error=SketchError, above=above)
    return RasterConfig(**options)


def _points(sketch: Sketch, points: object) -> torch.Tensor:
    """``points`` as the tensor the rasterizer takes (the sketch's own when None), once they are
    finite numbers shaped (F, N, 2) or (N, 2) for the sketch (NaN would draw a blank frame)."""
    if points is None:
        return torch.as_tensor(sketch.points, dtype=torch.float32)
    if not isinstance(points, torch.Tensor):
        try:
            points = torch.as_tensor(np.asarray(points, dtype=np.float64), dtype=torch.float32)
        except (TypeError, ValueError, OverflowError):
            points = None
    n = sketch.num_points
    if (
        points is None
        or points.is_complex()
        or points.dtype == torch.bool
        or points.dim() not in (2, 3)
        or tuple(points.shape[-2:]) != (n, 2)
    ):
        raise SketchError(f"points must be numbers shaped (F, {n}, 2) or ({n}, 2) for this sketch")
    if not bool(torch.isfinite(points.detach()).all()):
        raise SketchError("points must be finite numbers of canvas pixels (a float32 holds up to 3e38)")
    return points
