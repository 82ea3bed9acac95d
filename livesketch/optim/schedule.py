"""The learning-rate schedule: a sine warm-up, then exponential decay (VectorFusion's, used by the paper).

``multiplier(s) = [0.1 + 0.9 sin(pi/2 min(s / warmup, 1))] * 0.4 ** (s / steps)``

The paper's runs have 1000 steps and a 100-step warm-up; the warm-up here is that same tenth of the
run (``warmup = 0.1 * steps``), so a 500-step "fast" run or a 20-step dry run keeps the same shape.
"""

from __future__ import annotations

import math

#: fraction of the run spent warming up (100 of the paper's 1000 steps)
WARMUP_FRACTION = 0.1
#: the learning rate at the end of the run, relative to its peak
FINAL_DECAY = 0.4


def lr_multiplier(step: int, steps: int, final: float = FINAL_DECAY) -> float:
    """The factor applied to every base learning rate at optimisation step ``step`` of ``steps``.

    ``final`` is the decay reached at the end (0.4 for SDS, whose gradients are noisy anyway).
    """
    if steps < 1:
        raise ValueError("steps must be at least 1")
    warmup = max(1.0, WARMUP_FRACTION * steps)
    rise = 0.1 + 0.9 * math.sin(math.pi / 2.0 * min(step / warmup, 1.0))
    return rise * final ** (step / steps)
