"""How an animation moves and how well it matches its sketch and prompt: ``livesketch eval``'s API.

- :mod:`~livesketch.metrics.motion`: similarity transform from frame 0, displacement, jitter,
  loop error, from the control points alone;
- :mod:`~livesketch.metrics.motion_classes`: the fifteen named motions (rigid, periodic,
  non-rigid) from the control points alone;
- :mod:`~livesketch.metrics.geometry`: stroke lengths and filled areas from the Bezier control points;
- :mod:`~livesketch.metrics.semantic`: the paper's CLIP consistency and X-CLIP alignment (weights);
- :mod:`~livesketch.metrics.report`: one animation's JSON row, its still baseline, the summary in words.
"""

from livesketch.metrics.geometry import relative_drift, stroke_areas, stroke_lengths
from livesketch.metrics.motion import Similarity, displacement, jitter, loop_error, similarity_to_first, step_size
from livesketch.metrics.motion_classes import classify
from livesketch.metrics.report import (
    describe_motion,
    evaluate,
    mean_and_stderr,
    motion_row,
    name_motion,
    named,
    summary,
)

__all__ = [
    "Similarity",
    "classify",
    "describe_motion",
    "displacement",
    "evaluate",
    "jitter",
    "loop_error",
    "mean_and_stderr",
    "motion_row",
    "name_motion",
    "named",
]
__all__ += ["relative_drift", "similarity_to_first", "step_size", "stroke_areas", "stroke_lengths", "summary"]
