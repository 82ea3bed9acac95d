"""What a prior can do and keep, in sentences generated from the figures it ships as ``follow.json``.

A prior's folder may carry the summary of ``livesketch bench follow --summary`` run on it (the
toy prior's is made by the command in docs/toy-prior.md). Every sentence the page or ``livesketch
prior check`` says about a prior's motions comes from that file, so it says what was measured and
changes when the figures do; a prior without the file (a Hub model, a folder without it) gets none.

From the file's ``motions`` (per motion: its phrase, pairs, pairs named right, median distance,
size change and turn, worst ink outside) and ``overall`` figures:

* it follows a motion when at least ``FOLLOWS`` of its pairs were named right, and every motion is
  listed with its count;
* how far a translation goes: the median distance of the translation pairs, % of the side;
* how far a rotation turns: the median over the rotation motions of their median turns;
* what stays on the canvas: the worst frame's ink outside over the pairs with the file's margin;
* the size it keeps: the worst ``|size change|`` over the translation and rotation pairs.
"""

from __future__ import annotations

import json
import math

from livesketch.errors import PriorError
from livesketch.prior.recommended import prior_folder

FOLLOW_FILE = "follow.json"
#: the share of a motion's pairs named right from which the prior is said to follow it
FOLLOWS = 0.9
ROTATIONS = ("clockwise", "counterclockwise")
_MOTION_KEYS = ("phrase", "pairs", "right", "median_turn_deg")
_OVERALL_KEYS = ("median_translation_pct", "worst_ink_outside_pct", "roomy_pairs", "pairs")


def _number(value: object) -> bool:
    return value is None or (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value))


def figures(prior: object) -> dict | None:
    """The ``follow.json`` figures of a prior name, folder or loaded prior; None when it has none.
    Raises PriorError (one line) for a file that is not such a summary."""
    folder = prior_folder(prior)
    path = folder / FOLLOW_FILE if folder is not None else None
    if path is None or not path.is_file():
        return None
    problem = f"{path} is not a bench follow summary; make it again with bench follow --summary or delete it"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise PriorError(problem) from None
    try:
        motions, overall = data["motions"], data["overall"]
        good = all(
            isinstance(m["phrase"], str) and all(_number(m[k]) for k in _MOTION_KEYS[1:]) for m in motions.values()
        )
        good = good and all(_number(overall[k]) for k in _OVERALL_KEYS) and _number(data["margin_pct_at_least"])
        good = good and _number(overall["size_change_pct"]["worst"])
    except (KeyError, TypeError, AttributeError):
        good = False
    if not good or not motions:
        raise PriorError(problem)
    return data


def statements(prior: object) -> list[str]:
    """The sentences about what ``prior`` can do and keep, from its ``follow.json``; [] without one."""
    data = figures(prior)
    if data is None:
        return []
    motions, overall = data["motions"], data["overall"]
    followed = [m for m in motions.values() if m["pairs"] and m["right"] >= FOLLOWS * m["pairs"]]
    counts = "; ".join(f"{m['phrase']}: {m['right']} of {m['pairs']} sketches" for m in motions.values())
    out = [f"Follows {len(followed)} of the {len(motions)} motions measured ({counts})."]
    if overall["median_translation_pct"] is not None:
        out.append(f"A move goes {overall['median_translation_pct']:.0f} % of the canvas side (the median).")
    turns = [abs(motions[r]["median_turn_deg"]) for r in ROTATIONS if motions.get(r, {}).get("median_turn_deg")]
    if turns:
        out.append(f"A turn goes {sorted(turns)[len(turns) // 2]:.0f} degrees (the median).")
    if overall["worst_ink_outside_pct"] is not None:
        out.append(
            f"With at least {data['margin_pct_at_least']:.0f} % of the side free along its path "
            f"({overall['roomy_pairs']} of the {overall['pairs']} pairs measured), at most "
            f"{overall['worst_ink_outside_pct']:.1f} % of the drawing left the canvas in any frame."
        )
    worst = overall["size_change_pct"]["worst"]
    if worst is not None:
        out.append(f"Keeps the drawing's size within {math.ceil(worst)} % on moves and turns.")
    return out
