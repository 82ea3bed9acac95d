"""Settings a checkpoint recommends for itself, shipped next to its weights as ``livesketch.json``.

A prior trained for a different world than ModelScope's (the toy prior: 8 frames at 32 px, a few
minutes of training) works at different animation settings: fewer steps, another guidance, another
timestep range. Its folder carries them as data::

    {"animate": {"steps": 100, "frames": 8, ...},   # AnimateConfig fields
     "sds": {"t_min": 200, "t_max": 800}}           # SDSConfig fields

``AnimateConfig.for_prior`` and ``load_prior`` start from these whenever that prior is chosen;
whatever the user sets explicitly wins. Only the toy prior and local folders are looked at (never
the network): a Hub model without the file gets the paper's defaults.
"""

from __future__ import annotations

import json
from pathlib import Path

from livesketch.errors import PriorError

SETTINGS_FILE = "livesketch.json"
SECTIONS = ("animate", "sds")


def prior_folder(prior: object) -> Path | None:
    """The folder a prior name, folder or loaded prior reads its shipped files from: the toy
    prior's weights, a local folder; None for anything else (a Hub id: never the network)."""
    from livesketch.prior.toy import TOY, toy_folder

    name = prior if isinstance(prior, (str, Path)) else getattr(prior, "name", None)
    if name is None:
        return None
    if str(name) == TOY:
        return toy_folder()
    folder = Path(str(name)).expanduser()
    return folder if folder.is_dir() else None


def recommended(prior: object) -> dict[str, dict]:
    """``{"animate": {...}, "sds": {...}}`` for a prior name, folder or loaded prior; empty sections
    when it recommends nothing."""
    folder = prior_folder(prior)
    path = folder / SETTINGS_FILE if folder is not None else None
    if path is None or not path.is_file():
        return {k: {} for k in SECTIONS}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PriorError(f"{path} is not valid JSON ({type(exc).__name__}); fix or delete it") from None
    if not isinstance(data, dict) or not all(isinstance(data.get(k, {}), dict) for k in SECTIONS):
        raise PriorError(f"{path} must hold an object with 'animate' and 'sds' objects; fix or delete it")
    return {k: dict(data.get(k, {})) for k in SECTIONS}
