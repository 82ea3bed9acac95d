"""Options of the rasterizer, one frozen dataclass so a configuration can be shared and hashed."""

from __future__ import annotations

from dataclasses import dataclass

#: Segment counts a cubic may be flattened into; rounding up to these keeps a shape's polyline fixed
#: while its control points move a little, and keeps the number of distinct shapes small.
BUCKETS = (8, 16, 32, 64)


@dataclass(frozen=True)
class RasterConfig:
    """How strokes become pixels.

    Attributes:
        supersample: render at ``supersample`` times the size and box-filter down (fidelity).
        softness: extra width in px of the anti-aliasing ramp on each side; the box profile's 1 px
            ramp becomes ``1 + 2 * softness`` px, so pixels that far outside a stroke still receive
            a gradient (reach). 0 is the cairo-faithful box profile.
        chunk: frames rendered at once; bounds memory for many frames or large canvases.
        tile: side in px of the square tiles that pieces are binned into (cost follows ink);
            4 was fastest for the paper's width-3 sketches at 256 px on a 2-core CPU.
        tolerance: flattening tolerance in output px for Wang's segment-count formula (cairo's
            own default is 0.1; 0.2 already costs fill edges fidelity).
        memory: bytes the rasterizer's working memory stays under: frames are rendered in chunks
            that fit and a render that cannot fit is refused with a SketchError (see
            :mod:`livesketch.raster.budget`). 1.5 GB holds 24 frames of 1200 small filled
            squares at 256 px with gradients; the paper's sketches need well under 1 GB.
    """

    supersample: int = 1
    softness: float = 0.0
    chunk: int = 24
    tile: int = 4
    tolerance: float = 0.1
    memory: int = 4 << 30

    def __post_init__(self) -> None:
        if int(self.supersample) != self.supersample or self.supersample < 1:
            raise ValueError("supersample must be a whole number >= 1")
        if not self.softness >= 0:
            raise ValueError("softness must be >= 0")
        if int(self.chunk) != self.chunk or self.chunk < 1:
            raise ValueError("chunk must be a whole number >= 1")
        if int(self.tile) != self.tile or not 1 <= self.tile <= 64:
            raise ValueError("tile must be a whole number from 1 to 64")
        if not self.tolerance > 0:
            raise ValueError("tolerance must be > 0")
        if int(self.memory) != self.memory or self.memory < 1 << 20:
            raise ValueError("memory must be a whole number of bytes >= 1 MiB")
