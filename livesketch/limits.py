"""Upper bounds of a run, as data in one place: :meth:`livesketch.optim.config.RunSettings.validate`
refuses anything beyond them in one line, and the CLI's help and the web app's controls show the
same numbers. This module imports nothing heavy, so both can read it at start-up.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    """The largest accepted values (the smallest are 1 step, 1 frame, 8 px and seed 0).

    Attributes:
        steps: optimisation steps (the paper's runs take 1000).
        frames: frames of the animation (the paper's 24; every frame is rendered every step).
        size: render size in pixels the loss sees (the priors work at 256).
        seed: the largest seed; torch's generators take 64 bits and a run derives two more seeds.
    """

    steps: int = 100_000
    frames: int = 120
    size: int = 1024
    seed: int = 2**63 - 1


LIMITS = Limits()
