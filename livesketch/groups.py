"""Group names: what a scene's objects are called in a sketch, on the command line and in outputs.

A group's name comes from the user's file (a top-level ``<g>``'s ``inkscape:label`` or ``id``),
from automatic grouping (``object-1``...) or from the API. It is written into outputs as an SVG
``id`` and a Lottie layer name, so only names of a safe charset are ever kept: ASCII letters,
digits, ``_`` and ``-``, starting with a letter or ``_``, at most ``LIMITS.group_name``
characters. :func:`sanitise` maps any text onto that set (markup, quotes and spaces become ``-``),
:func:`unique` makes the names of one sketch distinct (``cat``, ``cat-2``...). Strokes in no group
form the group :func:`rest_name` (``rest``, or ``rest-2`` when a group is already called so).
Torch-free: the CLI and the page read it at start-up.
"""

from __future__ import annotations

import re
import unicodedata

from livesketch.limits import LIMITS

#: what every kept group name matches
SAFE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")
#: the name of the group of strokes that belong to no group
REST = "rest"
_UNSAFE_RUN = re.compile(r"[^A-Za-z0-9_-]+")


def sanitise(text: object) -> str:
    """``text`` as a safe group name: accents dropped (NFKD), every run of other characters one
    ``-``, ``-`` trimmed from both ends, ``g-`` in front of a leading digit, cut to the length
    cap; ``group`` when nothing is left."""
    raw = str(text)[: 4 * LIMITS.group_name]  # a huge label costs no more than a short one
    ascii_text = unicodedata.normalize("NFKD", raw).encode("ascii", "ignore").decode("ascii")
    name = _UNSAFE_RUN.sub("-", ascii_text).strip("-")
    if name and not SAFE_NAME.match(name):  # starts with a digit
        name = "g-" + name
    name = name[: LIMITS.group_name].rstrip("-")
    return name or "group"


def unique(names: list[str], taken: set[str] | None = None) -> list[str]:
    """``names`` (already safe) made distinct from each other and from ``taken``: a repeat gets
    ``-2``, ``-3``... (its stem cut so the whole stays within the length cap)."""
    seen = set(taken or ())
    out = []
    for name in names:
        candidate, k = name, 1
        while candidate in seen:
            k += 1
            suffix = f"-{k}"
            candidate = name[: LIMITS.group_name - len(suffix)] + suffix
        seen.add(candidate)
        out.append(candidate)
    return out


def rest_name(names: tuple[str, ...] | list[str]) -> str:
    """The name of the strokes in no group: ``rest``, made distinct from ``names``."""
    return unique([REST], set(names))[0]


def is_safe(name: object) -> bool:
    """Whether ``name`` is a group name that may be written into an output as it is."""
    return isinstance(name, str) and len(name) <= LIMITS.group_name and SAFE_NAME.fullmatch(name) is not None
