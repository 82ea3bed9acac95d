"""What the page's events do: describe the editor's sketch, load uploads, run and stream, cancel.

Handlers return HTML built by views.py from numbers and the project's own text, never user markup.
Every SVG parse waits for a place at the parse gate (Services.parse_gate).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import gradio as gr
from gradio.utils import get_upload_folder

from livesketch.animation import load_animation
from livesketch.errors import LiveSketchError, SketchError
from livesketch.metrics import describe_motion
from livesketch.webapp import views
from livesketch.webapp.config import HOST, TOY, AppConfig
from livesketch.webapp.forms import RunForm, choice_prior
from livesketch.webapp.jobs import Job
from livesketch.webapp.results import Result
from livesketch.webapp.runs import FIT, NOTE, make_task
from livesketch.webapp.services import Services
from livesketch.webapp.share import file_stem, share_path
from livesketch.webapp.sketches import describe, editor_payload, editor_stem, read_upload, sketch_from_editor, warnings_line

#: the Run event's outputs, in order
OUTPUTS = ("progress", "preview", "result", "downloads", "share", "embed", "banner", "motion_view")
HOST_ONLY = re.compile(HOST)


def describe_editor(services: Services, svg: object) -> str:
    """What Python received from the editor, in one line (or why it cannot be used)."""
    if isinstance(svg, str) and svg.startswith("{"):
        return gr.skip()  # a sketch on its way into the editor; its SVG follows as the next change
    try:
        with services.parse_gate:
            return views.message(describe(sketch_from_editor(svg, services.config.max_upload_bytes)))
    except SketchError as exc:
        return views.message(str(exc), "error")


def load_upload(services: Services, path: object) -> tuple:
    """(editor payload, message) for an uploaded or example SVG; a refused file leaves the editor as it is.

    A refused upload is deleted at once: it would only take room in the upload store.
    """
    if not path or not isinstance(path, str):
        return gr.skip(), gr.skip()
    try:
        with services.parse_gate:
            sketch = read_upload(path, services.config.max_upload_bytes)
    except OSError:  # gone from the upload store (expired, or its folder removed) or unreadable
        return gr.skip(), views.message("Upload refused: the file is no longer on the server; upload it (or pick the example) again.", "error")
    except SketchError as exc:
        if Path(path).resolve().is_relative_to(Path(get_upload_folder()).resolve()):
            Path(path).unlink(missing_ok=True)
        return gr.skip(), views.message(f"Upload refused: {exc}", "error")
    # downloads are named after the file (fish.svg: fish-animation.svg); the editor keeps the name
    return editor_payload(sketch, file_stem(Path(path).name)), views.message("Loaded into the editor." + warnings_line(sketch))


def reference_frames(services: Services, path: object) -> tuple:
    """(Frames slider, message) for an uploaded reference video: fit makes as many frames as it has."""
    from livesketch.reference import frame_count

    if not path or not isinstance(path, str):
        return gr.skip(), ""
    try:
        with services.parse_gate:
            count = frame_count(path)
    except (LiveSketchError, OSError):
        return gr.skip(), views.message("The reference video cannot be read: upload a GIF, MP4 or animated SVG.", "error")
    frames = min(max(count, 2), services.config.max_frames)
    note = f"The reference video has {count} frames; Frames (under Run settings) is set to {frames}"
    note += "." if frames == count else ", the most this server makes." if count > frames else ", the fewest an animation has."
    return frames, views.message(note)


def prior_banner(services: Services) -> str:
    """One sentence about the configured prior when it is loading or cannot be loaded, else nothing."""
    name = services.config.prior
    failure = services.priors.failure(name)
    if failure:
        return views.notice(
            f"The prior {name} could not be loaded, so this page runs with the toy prior (offline; it knows nine "
            "simple motions) or fits your sketch to a reference video.",
            detail=failure,
        )
    if services.priors.loading == name:
        return views.notice(f"The prior {name} is loading (a first use downloads it from the Hugging Face hub); runs start once it is ready.")
    return ""


def page_state(services: Services) -> tuple:
    """The banner, and the prior choice to preselect (the toy prior when the configured one failed;
    selecting it shows its vocabulary and applies its settings, see :func:`prior_settings`)."""
    failed = services.priors.failure(services.config.prior) is not None
    choice = TOY if failed and services.config.prior != TOY else gr.skip()
    return prior_banner(services), choice


def prior_settings(services: Services, choice: str) -> tuple:
    """(vocabulary visibility, steps, frames, motion) for a prior choice: the toy prior's recommended
    settings and its vocabulary when it is chosen, the page's defaults for the others; fit leaves
    Frames alone (an uploaded reference sets it to its own count, :func:`reference_frames`)."""
    from livesketch.prior.recommended import recommended

    config = services.config
    name = choice_prior(config, choice)
    base = recommended(name)["animate"] if name != FIT else {}
    return (
        gr.update(visible=name == TOY),
        base.get("steps", config.steps),
        base.get("frames", config.frames) if name != FIT else gr.skip(),
        base.get("motion", 0.5),
    )


def share_url(config: AppConfig, request: gr.Request | None, result_id: str) -> str:
    """The absolute share URL: on the configured public URL, else on the host the client used.

    Forwarded headers reach this point only from a trusted proxy (guard.py drops them from anyone
    else); the host must be a host name or address with an optional port, and without a usable
    one the link stays relative.
    """
    path = share_path(result_id)
    if config.public_url:
        return config.public_url + path
    if request is None:
        return path
    headers = request.headers
    host = headers.get("x-forwarded-host") or headers.get("host") or ""
    scheme = headers.get("x-forwarded-proto") or "http"
    if scheme not in ("http", "https") or not HOST_ONLY.fullmatch(host):
        return path
    return f"{scheme}://{host}{path}"


def visitor(request: gr.Request | None) -> str | None:
    """Whom a run counts against: the client's address (guard.py applies a trusted proxy's X-Forwarded-For)."""
    if request is None:
        return None
    client = getattr(request, "client", None)
    return getattr(client, "host", None) or request.session_hash


def _updates(**changed) -> tuple:
    return tuple(changed.get(name, gr.skip()) for name in OUTPUTS)


def _submit(services: Services, form: RunForm, request: gr.Request | None) -> Job:
    """Check the form, parse the sketch (at the parse gate), queue the run; LiveSketchError says what to fix."""
    config = services.config
    form.request(config, sketch=None)  # the cheap checks first: a refused form costs no parse
    with services.parse_gate:
        sketch = sketch_from_editor(form.svg, config.max_upload_bytes)
    task = make_task(form.request(config, sketch), services.priors, services.store, config)
    return services.runner.submit(task, owner=request.session_hash if request else None, visitor=visitor(request))


def run_page(services: Services, form: RunForm, request: gr.Request | None = None) -> Iterator[tuple]:
    """The Run button's generator: validate, queue the job, stream its progress, show the result
    (its downloads named after the sketch the editor holds, sketches.editor_stem)."""
    try:
        job = _submit(services, form, request)
    except LiveSketchError as exc:
        yield _updates(progress=views.message(str(exc), "error"))
        return
    yield _updates(progress=views.message("Queued."), result="", downloads="", share="", embed="", motion_view="")

    last_step, total, ended, prompt_note = 0, int(form.steps), False, ""
    try:
        for event in job.stream():
            if event.kind == "queued":
                yield _updates(progress=views.message(f"Waiting for the GPU: {event.position} run(s) ahead."))
            elif event.kind == "status":
                prompt_note = event.message[len(NOTE) :] if event.message.startswith(NOTE) else prompt_note
                yield _updates(progress=views.message(event.message), banner=prior_banner(services))
            elif event.kind == "progress":
                p = event.progress
                last_step, total = p.step, p.total
                yield _updates(
                    progress=views.progress_bar(p.step, p.total, p.eta_s, prompt_note),
                    preview=views.animation_img(p.animation.to_svg(), f"preview at step {p.step}"),
                )
            elif event.kind == "done":
                yield _finish(services, request, event.result, total, editor_stem(form.svg), prompt_note)
            elif event.kind == "cancelled":
                note = "the server is restarting, run again in a minute" if services.runner.stopping else "the preview shows the last state"
                yield _updates(progress=views.message(f"Cancelled at step {last_step} of {total}; {note}."))
            else:
                yield _updates(progress=views.message(event.message, "error"), banner=prior_banner(services))
        ended = True
    finally:
        if not ended:  # the page went away mid-run (Gradio closes the generator): free the GPU
            job.cancel.set()


def _finish(services: Services, request: gr.Request | None, stored: Result, total: int, stem: str, note: str) -> tuple:
    url = share_url(services.config, request, stored.id)
    animation = load_animation(stored.svg)  # the stored SVG: a Ray worker hands back only the stored result
    vb = animation.sketch.viewbox
    return _updates(
        progress=views.progress_bar(total, total, None, f"done. {note}" if note else "done"),
        preview="",  # the result takes the preview's place, right under Run
        result=views.animation_img(stored.svg.read_text(encoding="utf-8"), "the animated sketch"),
        downloads=views.download_links(stored.id, stem),
        share=url,
        embed=views.embed_snippet(url, vb.doc_width, vb.doc_height),
        banner=prior_banner(services),
        motion_view=views.motion_panel(describe_motion(animation), stored.motion.read_text(encoding="utf-8"), stored.onion.read_text(encoding="utf-8")),
    )


def cancel_runs(services: Services, request: gr.Request) -> None:
    """Cancel this browser session's waiting or running job."""
    services.runner.cancel(request.session_hash)
