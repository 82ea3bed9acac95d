"""The defaults a user sees, shared by the field, the run settings, the CLI and the page.

Torch-free, so the command line and the page read them without loading torch; everything that
shows or uses one of these numbers imports it from here.
"""

from __future__ import annotations

from dataclasses import dataclass

#: where a clip keeps the drawing as drawn (``DisplacementField(anchor=...)``)
ANCHORS = ("none", "first", "mean")


@dataclass(frozen=True)
class GlobalWeights:
    """How strongly each part of the per-frame global transform may act (the paper's lambdas).

    Each head's raw output is multiplied by its weight: rotation in radians, translation in pixels
    of a 256 canvas, scale and shear as fractions. A weight of 0 switches that part off.
    """

    translation: float = 1.0
    rotation: float = 0.01
    scale: float = 0.05
    shear: float = 0.1
