"""Settings a checkpoint recommends for itself, shipped next to its weights as ``livesketch.json``.

A prior trained for a different world than ModelScope's (the toy prior: 8 frames at 32 px, a few
minutes of training) works at different animation settings: fewer steps, another guidance, another
timestep range. Its folder carries them as data::

    {"animate": {"steps": 100, "frames": 8, ...},   # AnimateConfig fields
     "sds": {"t_min": 200, "t_max": 800},           # SDSConfig (or, for Wan, FlowSDSConfig) fields
     "prior": {"resolution": [480, 480]}}           # load_prior's: the (height, width) it scores at

``AnimateConfig.for_prior`` and ``load_prior`` start from these whenever that prior is chosen;
whatever the user sets explicitly wins. A family may ship settings of its own
(``configs/<family>/livesketch.json``, the Wan family's): a prior of that family starts from them,
and its folder's file, when it has one, overrides them key by key. The family of a Hub id is known
without the network only for the ids in ``KNOWN_FAMILIES``; the toy prior and local folders are
read from disk; any other Hub model gets the paper's defaults.
"""

from __future__ import annotations

import json
from pathlib import Path

from livesketch.errors import PriorError
from livesketch.prior.family import WAN_PRIOR

SETTINGS_FILE = "livesketch.json"
SECTIONS = ("animate", "sds", "prior")
#: Hub ids whose family is known without looking (their repositories hold no livesketch.json)
KNOWN_FAMILIES = {WAN_PRIOR: "wan", "Wan-AI/Wan2.1-T2V-14B-Diffusers": "wan"}
#: the families that ship recommended settings in ``configs/<family>/livesketch.json``
FAMILY_SETTINGS = ("wan",)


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


def prior_family(prior: object) -> str | None:
    """The family of a prior name, folder or loaded prior when it is known without the network."""
    from livesketch.prior.family import family_of_folder

    known = getattr(prior, "family", None)
    if isinstance(known, str):
        return known
    folder = prior_folder(prior)
    if folder is not None:
        try:
            family = family_of_folder(folder)
        except PriorError:  # not a checkpoint livesketch runs: load_prior will say so
            return None
        return family.name if family is not None else None
    name = prior if isinstance(prior, (str, Path)) else getattr(prior, "name", None)
    return KNOWN_FAMILIES.get(str(name)) if name is not None else None


def _read(path: Path) -> dict[str, dict]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PriorError(f"{path} is not valid JSON ({type(exc).__name__}); fix or delete it") from None
    if not isinstance(data, dict) or not all(isinstance(data.get(k, {}), dict) for k in SECTIONS):
        raise PriorError(f"{path} must hold an object with 'animate', 'sds' and 'prior' objects; fix or delete it")
    return {k: dict(data.get(k, {})) for k in SECTIONS}


def family_settings(family: str) -> dict[str, dict]:
    """The settings a family ships (empty sections for a family without)."""
    if family not in FAMILY_SETTINGS:
        return {k: {} for k in SECTIONS}
    from importlib import resources

    return _read(Path(str(resources.files("livesketch.prior").joinpath("configs", family, SETTINGS_FILE))))


def recommended(prior: object) -> dict[str, dict]:
    """``{"animate": {...}, "sds": {...}, "prior": {...}}`` for a prior name, folder or loaded prior:
    its family's settings under its folder's own; empty sections when it recommends nothing."""
    family = prior_family(prior)
    settings = family_settings(family) if family is not None else {k: {} for k in SECTIONS}
    folder = prior_folder(prior)
    path = folder / SETTINGS_FILE if folder is not None else None
    if path is not None and path.is_file():
        own = _read(path)
        settings = {k: settings[k] | own[k] for k in SECTIONS}
    return settings
