"""``livesketch bench ...``: benchmarks that print one JSON line of what they measured."""

from __future__ import annotations

import argparse

from livesketch.bench import (
    batch,
    defaults,
    fit,
    flops,
    follow,
    gpu,
    io,
    raster,
    scene_cost,
    scenes,
    sds,
    server,
    webapp,
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench`` and its benchmarks (each benchmark module registers its own)."""
    parser = subparsers.add_parser("bench", help="run a benchmark and print one JSON line")
    inner = parser.add_subparsers(dest="bench", required=True, metavar="BENCHMARK")
    for module in (flops, gpu, io, raster, sds, fit, webapp, server, defaults, batch, follow, scenes, scene_cost):
        module.register(inner)
    inner.choices["follow"].set_defaults(func=_follow)


def _follow(args: argparse.Namespace) -> int:
    """``bench follow``: the single sketches, or with ``--scenes`` the scenes of two (imported here:
    bench.scene_follow builds on bench.follow, which the ``livesketch.cli`` package is imported by)."""
    if not args.scenes:
        if args.group_view or args.no_group_crop or args.scene_weight is not None:
            from livesketch.errors import AnimationError

            raise AnimationError("--group-view, --no-group-crop and --scene-weight are for --scenes")
        return follow.run(args)
    from livesketch.bench import scene_follow

    return scene_follow.run(args)
