"""Benchmark: io (being written)."""


def register(subparsers) -> None:
    """Add this benchmark."""
