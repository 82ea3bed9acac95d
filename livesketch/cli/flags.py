"""Flags shared by the commands that build a displacement field (animate, fit, bench follow).

Their defaults are not restated here: an unset flag leaves the value to the prior's recommended
settings, and those to :class:`livesketch.field.GlobalWeights` and
:class:`livesketch.optim.config.RunSettings`, so every command reads the same numbers.
"""

from __future__ import annotations

import argparse

from livesketch.defaults import ANCHORS, GlobalWeights

_WEIGHTS = {
    "translation": "weight of the global translation (pixels of a 256 canvas per unit)",
    "rotation": "weight of the global rotation (radians per unit)",
    "scale": "weight of the global scaling",
    "shear": "weight of the global shear",
}


def add_field_flags(p: argparse.ArgumentParser) -> None:
    """The four global weights, the three path ablations and the anchor."""
    for name, what in _WEIGHTS.items():
        default = getattr(GlobalWeights, name)
        p.add_argument(
            f"--{name}", type=float, default=None, help=f"{what} (default {default:g}, or the prior's recommended)"
        )
    ablation = p.add_mutually_exclusive_group()
    ablation.add_argument("--no-local", action="store_true", help="global transforms only (ablation)")
    ablation.add_argument("--no-global", action="store_true", help="local offsets only (ablation)")
    ablation.add_argument("--no-net", action="store_true", help="optimise every frame's points directly (ablation)")
    p.add_argument(
        "--anchor",
        choices=ANCHORS,
        default=None,
        help="where the clip keeps the drawing as drawn: none (the paper's field), first (frame 0 is the drawing) "
        "or mean (the clip's mean pose) (default: the prior's recommended)",
    )


def field_settings(args: argparse.Namespace) -> dict:
    """The field settings the flags give (unset ones are left out, for the defaults to fill)."""
    given = {name: getattr(args, name) for name in _WEIGHTS}
    given["anchor"] = args.anchor
    out = {k: v for k, v in given.items() if v is not None}
    out.update(local=not args.no_local, global_path=not args.no_global, net=not args.no_net)
    return out
