"""A differentiable stroke rasterizer in pure PyTorch, faithful to cairo's round-capped strokes.

Pipeline: cubics are flattened into polylines (bucketed, curvature-adaptive piece counts), pieces
are binned into tiles, per-pixel distance gives box-filtered coverage, layers composite "over" in
stroke order. One autograd Function does the per-pixel work with a lean custom backward.
"""

from livesketch.raster.config import RasterConfig
from livesketch.raster.rasterizer import Rasterizer, render

__all__ = ["RasterConfig", "Rasterizer", "render"]
