"""livesketch: bring a still vector sketch to life from a text prompt.

The data flow: sketch -> displacement field -> frames -> rasterizer -> prior/SDS -> optimiser ->
export.
"""

from livesketch.errors import AnimationError, LiveSketchError, PriorError, SketchError
from livesketch.sketch import Sketch, ViewBox

__version__ = "0.1.0"

__all__ = ["AnimationError", "LiveSketchError", "PriorError", "Sketch", "SketchError", "ViewBox", "__version__"]
