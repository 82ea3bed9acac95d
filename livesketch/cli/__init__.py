"""The ``livesketch`` command: a thin layer over the library API.

Each sub-command lives in its own module with a ``register(subparsers)`` function. Expected
errors (:class:`~livesketch.errors.LiveSketchError`) print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import sys

from livesketch.cli import animate, batch, bench, evaluate, export, prior, render, sketch
from livesketch.errors import LiveSketchError

_COMMANDS = (sketch, render, prior, animate, export, batch, evaluate, bench)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command registered."""
    parser = argparse.ArgumentParser(prog="livesketch", description="Bring a vector sketch to life from a text prompt.")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in _COMMANDS:
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; return the process exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except LiveSketchError as exc:
        print(f"livesketch: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("livesketch: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
