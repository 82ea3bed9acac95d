"""``python -m research.ablation [--no-mean-free] [--symmetric-encoding] [bench follow's options]``.

``livesketch bench follow`` with the field built in one of its study variants: local offsets that
may move each frame's centroid (``mean_free=False``), or frame and point codes added on the same
channels (``split_encoding=False``, the symmetric encoding). Both are options of
:class:`livesketch.field.DisplacementField` only; no user setting reaches them, so the study sets
them here, for the field every animation of the run builds.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Iterator

from livesketch.field import DisplacementField


@contextlib.contextmanager
def field_variant(**options: bool) -> Iterator[None]:
    """Every DisplacementField built inside the block gets ``options`` (e.g. ``mean_free=False``)."""
    original = DisplacementField.__init__

    def init(self, *args, **kwargs):
        original(self, *args, **{**kwargs, **options})

    DisplacementField.__init__ = init
    try:
        yield
    finally:
        DisplacementField.__init__ = original


def main(argv: list[str] | None = None) -> int:
    """Parse the two variant flags, pass the rest to ``bench follow``; its exit status."""
    from livesketch.cli import main as livesketch

    p = argparse.ArgumentParser(prog="python -m research.ablation", description=__doc__.splitlines()[0])
    p.add_argument("--no-mean-free", action="store_true", help="let local offsets move each frame's centroid")
    p.add_argument("--symmetric-encoding", action="store_true", help="frame and point codes on the same channels")
    args, rest = p.parse_known_args(sys.argv[1:] if argv is None else argv)
    with field_variant(mean_free=not args.no_mean_free, split_encoding=not args.symmetric_encoding):
        return livesketch(["bench", "follow", *rest])


if __name__ == "__main__":
    sys.exit(main())
