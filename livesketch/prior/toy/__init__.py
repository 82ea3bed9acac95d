"""The toy prior: a small TextToVideoSD checkpoint trained here on a procedural world of line drawings.

``world`` generates its training clips, ``train`` trains and writes it (``livesketch prior
train-toy``); the trained checkpoint ships in ``weights/`` and loads as ``load_prior("toy")``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: the name that selects the toy prior (``--prior toy``, ``prior="toy"``)
TOY = "toy"


def toy_folder() -> Path:
    """The shipped checkpoint folder of the toy prior (package data)."""
    return Path(str(resources.files("livesketch.prior.toy").joinpath("weights")))


def vocabulary() -> dict[str, str]:
    """Motion name -> the phrase a prompt uses for it: the motions the shipped weights were trained
    on (their ``training.json``; ``world.MOTIONS`` holds every motion the world can draw)."""
    import json

    return dict(json.loads((toy_folder() / "training.json").read_text(encoding="utf-8"))["vocabulary"])
