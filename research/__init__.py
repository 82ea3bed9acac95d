"""Research scaffolding: probes and studies behind the project's design choices (docs/toy-prior.md).

Not part of the package or its wheel. The tests import it from the repository root; each study runs
as ``python -m research.NAME`` and prints one JSON line, with the CLI's one-line errors.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from livesketch.errors import LiveSketchError


def run_study(name: str, register: Callable[[argparse._SubParsersAction], None], argv: Sequence[str] | None) -> int:
    """Parse ``argv`` for the study that ``register`` adds under ``name`` and run it; exit status."""
    parser = argparse.ArgumentParser(prog=f"python -m research.{name}")
    register(parser.add_subparsers(dest="study", required=True))
    args = parser.parse_args([name, *(sys.argv[1:] if argv is None else argv)])
    try:
        return int(args.func(args) or 0)
    except LiveSketchError as exc:
        print(f"research.{name}: error: {exc}", file=sys.stderr)
        return 2
