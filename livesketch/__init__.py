"""livesketch: bring a still vector sketch to life from a text prompt.

The data flow: sketch -> displacement field -> frames -> rasterizer -> prior/SDS -> optimiser ->
export.

The public names below are imported on first use (PEP 562), so ``import livesketch`` and the
``livesketch`` command start without loading torch; ``livesketch.animate`` and friends bring it in.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from livesketch.errors import AnimationError, LiveSketchError, PriorError, SketchError

if TYPE_CHECKING:
    from livesketch.animation import Animation, load_animation, static_animation
    from livesketch.grouping import group_automatically
    from livesketch.optim.animate import animate
    from livesketch.optim.config import AnimateConfig
    from livesketch.optim.fit import FitConfig, fit
    from livesketch.optim.loop import Progress
    from livesketch.prior import Prior, PromptEmbedding, SDSConfig, load_prior
    from livesketch.raster import render
    from livesketch.sketch import Sketch, ViewBox
    from livesketch.svg.load import load_svg
    from livesketch.vocabulary import prompt_reading

__version__ = "0.1.0"

#: public name -> the module that defines it
_LAZY = {
    "Sketch": "livesketch.sketch",
    "ViewBox": "livesketch.sketch",
    "load_svg": "livesketch.svg.load",
    "Animation": "livesketch.animation",
    "load_animation": "livesketch.animation",
    "static_animation": "livesketch.animation",
    "group_automatically": "livesketch.grouping",
    "render": "livesketch.raster",
    "Prior": "livesketch.prior",
    "PromptEmbedding": "livesketch.prior",
    "SDSConfig": "livesketch.prior",
    "load_prior": "livesketch.prior",
    "AnimateConfig": "livesketch.optim.config",
    "Progress": "livesketch.optim.loop",
    "animate": "livesketch.optim.animate",
    "FitConfig": "livesketch.optim.fit",
    "fit": "livesketch.optim.fit",
    "prompt_reading": "livesketch.vocabulary",
}

__all__ = ["AnimationError", "LiveSketchError", "PriorError", "SketchError", "__version__", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'livesketch' has no attribute {name!r}")
