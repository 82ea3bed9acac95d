"""HTML fragments of the page, built from numbers and the project's own text only.

Animations are shown as ``<img src="data:image/svg+xml;base64,...">`` of the project's own animated
SVG: SMIL plays inside an image, scripts never run there, and a new src restarts the animation.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Iterable
from dataclasses import dataclass

from livesketch.webapp.results import DOWNLOADS
from livesketch.webapp.share import DEFAULT_STEM, download_name, download_path


def animation_img(svg: str, label: str) -> str:
    """An <img> playing the animated SVG text ``svg`` (which the project wrote)."""
    data = base64.b64encode(svg.encode("utf-8")).decode("ascii")
    return f'<img alt="{html.escape(label)}" src="data:image/svg+xml;base64,{data}">'


def motion_panel(summary: str, motion_svg: str, onion_svg: str, named: str | None = None) -> str:
    """The motion in words and the phrase of the motion it is named as (``named``), beside the onion
    skin and the motion chart (both the project's SVGs)."""
    phrase = f"<p>Named motion: <q>{html.escape(named)}</q>.</p>" if named else ""
    return (
        f'<div class="ls-motion"><p>Motion: {html.escape(summary)}.</p>{phrase}'
        '<div style="display:flex;flex-wrap:wrap;gap:8px;align-items:flex-start">'
        f"{animation_img(onion_svg, 'every frame overlaid, earliest faintest')}"
        f"{animation_img(motion_svg, 'translation, rotation, scale and loss over the run')}</div></div>"
    )


def _eta(seconds: float | None) -> str:
    if seconds is None or seconds != seconds or seconds < 0:
        return ""
    return f"ETA {_duration(seconds)}" if seconds >= 1 else "ETA 0 s"


#: an absolute file path inside a message (what a page must never show)
SERVER_PATH = re.compile(r"(?<![\w.:/])/(?:[\w.+@-]+/)*[\w.+@-]+/?")


def without_paths(text: str) -> str:
    """``text`` with every absolute file path replaced by "a server folder"."""
    return SERVER_PATH.sub("a server folder", text)


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"
    return f"{seconds // 60} min {seconds % 60:02d} s" if seconds >= 60 else f"{max(seconds, 1)} s"


def expected_time(seconds: float | None, steps: int, warn_s: float, measured: bool = True) -> str:
    """The expected time of a run before Run: measured here, a guess (said so), or said to be
    unmeasured; a warning above ``warn_s``."""
    if seconds is None:
        return message("Expected time: not measured on this server yet for these settings (the first run measures it).")
    basis = (
        "measured here"
        if measured
        else "a guess: these settings were timed only briefly or with another frame count; a run measures them"
    )
    per = f"{steps} steps at {seconds / steps:.2f} s per step"
    text = f"Expected time on this server: about {_duration(seconds)} ({per}, {basis})."
    if seconds > warn_s:
        return message(
            text + f" That is over {warn_s // 60:.0f} minutes: lower the steps or frames for a quicker result.", "error"
        )
    return message(text)


def progress_bar(
    step: int, total: int, eta_s: float | None = None, note: str = "", state: str = "", line: str = ""
) -> str:
    """A progress bar with the step count and the time left, marked with the run's phase
    ``state`` (phases.py), and its sentence ``line`` below (e.g. that no step came for a while)."""
    total = max(int(total), 1)
    step = min(max(int(step), 0), total)
    parts = [f"step {step} / {total}", _eta(eta_s), html.escape(note)]
    text = " · ".join(p for p in parts if p)
    mark = f' data-state="{html.escape(state, quote=True)}"' if state else ""
    below = f'<div class="ls-progress-line">{html.escape(line)}</div>' if line else ""
    return (
        f'<div class="ls-progress" data-step="{step}" data-total="{total}"{mark}>'
        f'<progress max="{total}" value="{step}"></progress><span>{text}</span>{below}</div>'
    )


#: the controls a message may be about (``data-field``: the page clears it once that control is fixed)
FIELDS = ("prompt",)


def field_mark(field: str) -> str:
    """The attribute :func:`message` marks a message about the control ``field`` (of FIELDS) with."""
    return f' data-field="{field}"'


def message(text: str, kind: str = "info", *, state: str = "", field: str | None = None) -> str:
    """One line of status (``info``, ``error`` or ``done``), escaped; ``state``: the phase of the
    run it is about, if any; ``field`` names the control (of FIELDS) it is about."""
    kind = kind if kind in {"info", "error", "done"} else "info"
    mark = f' data-state="{html.escape(state, quote=True)}"' if state else ""
    about = field_mark(field) if field in FIELDS else ""
    return f'<div class="ls-message ls-{kind}" data-kind="{kind}"{mark}{about}>{html.escape(text)}</div>'


def notice(text: str, detail: str = "") -> str:
    """A banner sentence, with an optional technical reason folded away."""
    more = f"<details><summary>Why</summary>{html.escape(detail)}</details>" if detail else ""
    return f'<div class="ls-notice" role="status">{html.escape(text)}{more}</div>'


def toy_vocabulary(prior: object = "toy") -> str:
    """What the toy prior understands (any subject and one of its motion phrases), and what it was
    measured to do and keep (:func:`livesketch.prior.claims.statements`: from the figures in the
    prior's folder, none without them)."""
    from livesketch.prior.claims import statements
    from livesketch.prior.toy import vocabulary

    known = list(vocabulary().values())
    phrases = ", ".join(f"<q>{html.escape(p)}</q>" for p in known)
    measured = "".join(f" {html.escape(line)}" for line in statements(prior))
    return (
        f'<div class="ls-message ls-info" data-kind="info">The toy prior knows {len(known)} motions: '
        f"{phrases}. Name any subject and one motion, e.g. <q>A cat moving to the left.</q>{measured}</div>"
    )


def embed_snippet(url: str, width: float, height: float | None = None) -> str:
    """The markup a user pastes into a web page to show a shared animation, in the sketch's own size."""
    w, h = round(float(width)), round(float(width if height is None else height))
    return f'<img src="{html.escape(url, quote=True)}" width="{w}" height="{h}" alt="animated sketch">'


def download_links(result_id: str, stem: str = DEFAULT_STEM, names: Iterable[str] = tuple(DOWNLOADS)) -> str:
    """Links to a result's downloads ``names`` (of results.DOWNLOADS, in its order), through the
    share route's locked-down download path, each named after the sketch (``fish-animation.svg``;
    share.file_stem makes ``stem`` safe)."""
    kept = set(names)
    links = "".join(
        f'<li><a href="{html.escape(download_path(result_id, name, stem), quote=True)}" '
        f'download="{html.escape(download_name(stem, name))}">'
        f"{html.escape(download_name(stem, name))}</a></li>"
        for name in DOWNLOADS
        if name in kept
    )
    return f'<ul class="ls-downloads">{links}</ul>'


@dataclass(frozen=True)
class RunRow:
    """One line of "Your runs": a run this browser started (ids from its local storage), in its
    phase ``state`` called ``words`` (phases.py: what its progress line says too)."""

    run_id: str
    state: str
    words: str
    prompt: str
    share: str = ""
    thumbnail: str = ""


def runs_list(rows: list[RunRow]) -> str:
    """The "Your runs" list: status, the animated thumbnail (the share link's own SVG) and the share link."""
    if not rows:
        return '<p class="ls-runs-empty">Your runs appear here (this browser remembers them).</p>'
    items = []
    for row in rows:
        reopen = html.escape(f"?run={row.run_id}", quote=True)
        words = row.words
        thumb = (
            f'<img src="{html.escape(row.thumbnail, quote=True)}" width="64" height="64" alt="animation of this run">'
            if row.thumbnail
            else '<span class="ls-run-blank" aria-hidden="true"></span>'
        )
        share = (
            f' <a class="ls-run-share" href="{html.escape(row.share, quote=True)}">share link</a>' if row.share else ""
        )
        items.append(
            f'<li class="ls-run" data-run="{html.escape(row.run_id, quote=True)}" '
            f'data-state="{html.escape(row.state, quote=True)}">'
            f'<a href="{reopen}">{thumb}</a> <a href="{reopen}">{html.escape(row.prompt[:80]) or "(fit)"}</a>'
            f' <span class="ls-run-state">{html.escape(words)}</span>{share}</li>'
        )
    return f'<ul class="ls-runs">{"".join(items)}</ul>'
