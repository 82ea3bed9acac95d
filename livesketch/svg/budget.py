"""A time budget for reading one SVG.

A file can be small and within every cap yet costly to read: twenty thousand huge circles are
1.3 MB, and cutting each at the drawing's edge takes milliseconds, so minutes in all. The loader
checks a :class:`Deadline` between the elements it walks and between the strokes it cuts, and
refuses the file in one line once the budget is spent (a server gives each upload a few seconds).
"""

from __future__ import annotations

import time

from livesketch.errors import SketchError


class Deadline:
    """``seconds`` from now (None: no limit); :meth:`check` raises SketchError once they have passed."""

    def __init__(self, seconds: float | None = None) -> None:
        self.seconds = seconds
        self.at = None if seconds is None else time.monotonic() + seconds

    def check(self) -> None:
        """SketchError (one line) when the budget is spent."""
        if self.at is not None and time.monotonic() > self.at:
            raise over_budget(self.seconds)


def over_budget(seconds: float) -> SketchError:
    """The one-line refusal of a file that takes more than ``seconds`` to read."""
    return SketchError(
        f"the SVG takes more than {seconds:g} s to read; "
        "simplify the drawing (fewer or smaller shapes, fewer points) and try again"
    )
