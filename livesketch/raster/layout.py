"""What of a sketch stays fixed while its points move: segments, layers, colours, fills.

Every stroke ``s`` owns two layers in painter's order: its fill ``2s`` (SVG paints the fill
first) and its stroke ``2s + 1``. A layer without ink (no fill) simply never gets any pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from livesketch.sketch import Sketch


@dataclass
class Layout:
    """Index and style tensors of a sketch on one device.

    Attributes:
        segments: (M, 4) point indices of every cubic.
        segment_stroke: (M,) stroke of every cubic.
        colours: (2S, 4) RGBA of every layer with alpha 1 (premultiplied by coverage later).
        opacities: (2S,) opacity of every layer.
        fill_of_stroke: (S,) index among filled strokes, -1 where not filled.
        closing: (C, 2) first and last point of every open filled stroke (its implicit close).
        closing_stroke: (C,) the stroke of each closing edge.
        widths: (S,) default stroke widths in canvas px.
        fill_evenodd: (number of fills,) bool, the filled strokes painted by the even-odd rule.
    """

    segments: torch.Tensor
    segment_stroke: torch.Tensor
    colours: torch.Tensor
    opacities: torch.Tensor
    fill_of_stroke: torch.Tensor
    closing: torch.Tensor
    closing_stroke: torch.Tensor
    widths: torch.Tensor
    fill_evenodd: torch.Tensor

    @property
    def num_fills(self) -> int:
        """Number of filled strokes."""
        return int((self.fill_of_stroke >= 0).sum())

    @classmethod
    def from_sketch(cls, sketch: Sketch) -> Layout:
        """Build the layout of ``sketch`` on the CPU."""
        s = sketch.num_strokes
        colours = np.ones((2 * s, 4))
        colours[0::2, :3] = sketch.fills
        colours[1::2, :3] = sketch.colors
        opacities = np.zeros(2 * s)
        opacities[0::2] = sketch.fill_opacities
        opacities[1::2] = sketch.opacities
        filled = np.asarray(sketch.fill_opacities) > 0
        fill_of_stroke = np.where(filled, np.cumsum(filled) - 1, -1)
        open_filled = np.nonzero(filled & ~np.asarray(sketch.closed, dtype=bool))[0]
        closing = (
            np.stack([sketch.offsets[open_filled], sketch.offsets[open_filled + 1] - 1], axis=1)
            if len(open_filled)
            else np.zeros((0, 2))
        )
        return cls(
            segments=torch.as_tensor(sketch.segment_index(), dtype=torch.long),
            segment_stroke=torch.as_tensor(sketch.segment_stroke(), dtype=torch.long),
            colours=torch.as_tensor(colours, dtype=torch.float64),
            opacities=torch.as_tensor(opacities, dtype=torch.float64),
            fill_of_stroke=torch.as_tensor(fill_of_stroke, dtype=torch.long),
            closing=torch.as_tensor(closing, dtype=torch.long).reshape(-1, 2),
            closing_stroke=torch.as_tensor(open_filled, dtype=torch.long),
            widths=torch.as_tensor(np.asarray(sketch.widths, dtype=np.float64)),
            fill_evenodd=torch.as_tensor(np.asarray(sketch.fill_rules)[filled] == "evenodd", dtype=torch.bool),
        )

    def to(self, device: torch.device, dtype: torch.dtype) -> Layout:
        """This layout with float tensors in ``dtype`` and everything on ``device``."""
        return Layout(
            segments=self.segments.to(device),
            segment_stroke=self.segment_stroke.to(device),
            colours=self.colours.to(device, dtype),
            opacities=self.opacities.to(device, dtype),
            fill_of_stroke=self.fill_of_stroke.to(device),
            closing=self.closing.to(device),
            closing_stroke=self.closing_stroke.to(device),
            widths=self.widths.to(device, dtype),
            fill_evenodd=self.fill_evenodd.to(device),
        )
