"""HTML fragments of the page, built from numbers and the project's own text only.

Animations are shown as ``<img src="data:image/svg+xml;base64,...">`` of the project's own animated
SVG: SMIL plays inside an image, scripts never run there, and a new src restarts the animation.
"""

from __future__ import annotations

import base64
import html

from livesketch.webapp.results import DOWNLOADS
from livesketch.webapp.share import DEFAULT_STEM, download_name, download_path


def animation_img(svg: str, label: str) -> str:
    """An <img> playing the animated SVG text ``svg`` (which the project wrote)."""
    data = base64.b64encode(svg.encode("utf-8")).decode("ascii")
    return f'<img alt="{html.escape(label)}" src="data:image/svg+xml;base64,{data}">'


def motion_panel(summary: str, motion_svg: str, onion_svg: str) -> str:
    """The motion in words beside the onion skin and the motion chart (both the project's SVGs)."""
    return (
        f'<div class="ls-motion"><p>Motion: {html.escape(summary)}.</p>'
        '<div style="display:flex;flex-wrap:wrap;gap:8px;align-items:flex-start">'
        f"{animation_img(onion_svg, 'every frame overlaid, earliest faintest')}"
        f"{animation_img(motion_svg, 'translation, rotation, scale and loss over the run')}</div></div>"
    )


def _eta(seconds: float | None) -> str:
    if seconds is None or seconds != seconds or seconds < 0:
        return ""
    seconds = int(round(seconds))
    return f"ETA {seconds // 60} min {seconds % 60:02d} s" if seconds >= 60 else f"ETA {seconds} s"


def progress_bar(step: int, total: int, eta_s: float | None = None, note: str = "") -> str:
    """A progress bar with the step count and the time left."""
    total = max(int(total), 1)
    step = min(max(int(step), 0), total)
    parts = [f"step {step} / {total}", _eta(eta_s), html.escape(note)]
    text = " · ".join(p for p in parts if p)
    return (
        f'<div class="ls-progress" data-step="{step}" data-total="{total}">'
        f'<progress max="{total}" value="{step}"></progress><span>{text}</span></div>'
    )


def message(text: str, kind: str = "info") -> str:
    """One line of status (``info``, ``error`` or ``done``), escaped."""
    kind = kind if kind in {"info", "error", "done"} else "info"
    return f'<div class="ls-message ls-{kind}" data-kind="{kind}">{html.escape(text)}</div>'


def notice(text: str, detail: str = "") -> str:
    """A banner sentence, with an optional technical reason folded away."""
    more = f"<details><summary>Why</summary>{html.escape(detail)}</details>" if detail else ""
    return f'<div class="ls-notice" role="status">{html.escape(text)}{more}</div>'


def toy_vocabulary() -> str:
    """What the toy prior understands: a subject word and one of its motion phrases."""
    from livesketch.prior.toy import vocabulary

    phrases = ", ".join(f"<q>{html.escape(p)}</q>" for p in vocabulary().values())
    return (
        '<div class="ls-message ls-info" data-kind="info">The toy prior knows nine motions of the whole sketch: '
        f"{phrases}. Name any subject and one motion, e.g. <q>A cat moving to the left.</q></div>"
    )


def embed_snippet(url: str, width: float, height: float | None = None) -> str:
    """The markup a user pastes into a web page to show a shared animation, in the sketch's own size."""
    w, h = round(float(width)), round(float(width if height is None else height))
    return f'<img src="{html.escape(url, quote=True)}" width="{w}" height="{h}" alt="animated sketch">'


def download_links(result_id: str, stem: str = DEFAULT_STEM) -> str:
    """Links to a result's downloads, through the share route's locked-down download path, each
    named after the sketch (``fish-animation.svg``; share.file_stem makes ``stem`` safe)."""
    links = "".join(
        f'<li><a href="{html.escape(download_path(result_id, name, stem), quote=True)}" download="{html.escape(download_name(stem, name))}">'
        f"{html.escape(download_name(stem, name))}</a></li>"
        for name in DOWNLOADS
    )
    return f'<ul class="ls-downloads">{links}</ul>'
