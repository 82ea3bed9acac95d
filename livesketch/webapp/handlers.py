"""What the page's events do: describe the editor's sketch, load uploads, run and stream, cancel.

Handlers return HTML built by views.py from numbers and the project's own text, never user markup.
Every SVG parse waits for a place at the parse gate (Services.parse_gate: one at a time per
visitor), runs in one of the gate's worker processes and is refused past the parse budget
(AppConfig.parse_budget_s).
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Iterator
from pathlib import Path

import gradio as gr
from gradio.utils import get_upload_folder

from livesketch.animation import load_animation
from livesketch.errors import LiveSketchError, SketchError
from livesketch.metrics import describe_motion, name_motion
from livesketch.webapp import capacity, prompting, tracking, views
from livesketch.webapp.config import HOST, TOY, AppConfig
from livesketch.webapp.forms import RunForm, choice_prior, prior_choices, regular_file
from livesketch.webapp.parsing import BusyError
from livesketch.webapp.phases import Phase, phase
from livesketch.webapp.records import RunStatus
from livesketch.webapp.results import Result
from livesketch.webapp.runs import FIT, render_size
from livesketch.webapp.services import Services
from livesketch.webapp.share import file_stem, share_path
from livesketch.webapp.sketches import (
    describe,
    editor_payload,
    editor_stem,
    read_upload,
    sketch_from_editor,
    warnings_line,
)

#: the Run event's outputs, in order (the reattaching page load adds the editor and the prompt)
OUTPUTS = (
    "progress",
    "preview",
    "result",
    "downloads",
    "share",
    "embed",
    "banner",
    "motion_view",
    "run_id",
    "run_button",
    "run_state",
)
#: seconds between two looks at a watched run's record
WATCH_POLL_S = 0.25
#: how many of its own runs the browser keeps (and the page lists)
MY_RUNS = 12
BUSY_LABEL = "Run (busy: your run is going; Cancel it or wait)"
FALLBACK = (
    "so this page runs with the toy prior (offline; it knows a few simple motions: see its note) "
    "or fits your sketch to a reference video."
)
HOST_ONLY = re.compile(HOST)


def describe_editor(services: Services, svg: object, request: gr.Request | None = None) -> str:
    """What Python received from the editor, in one line (or why it cannot be used)."""
    if isinstance(svg, str) and svg.startswith("{"):
        return gr.skip()  # a sketch on its way into the editor; its SVG follows as the next change
    config = services.config
    try:
        with services.parse_gate.slot(visitor(request)) as load:
            return views.message(
                describe(sketch_from_editor(svg, config.max_upload_bytes, config.parse_budget_s, load))
            )
    except LiveSketchError as exc:
        return views.message(str(exc), "error")


def load_upload(services: Services, path: object, request: gr.Request | None = None) -> tuple:
    """(editor payload, message, file box) for an uploaded or example SVG; a refused file leaves the
    editor as it is and empties the file box (which would otherwise name a file the editor does not hold).

    A refused upload is deleted at once: it would only take room in the upload store.
    """
    if not path or not isinstance(path, str):
        return gr.skip(), gr.skip(), gr.skip()
    gone = "Upload refused: the file is no longer on the server; upload it (or pick the example) again."
    if not regular_file(path):  # expired, or a path the client named that is no uploaded file
        return gr.skip(), views.message(gone, "error"), None
    config = services.config
    try:
        with services.parse_gate.slot(visitor(request)) as load:
            sketch = read_upload(path, config.max_upload_bytes, config.parse_budget_s, load)
    except OSError:  # gone from the upload store (expired, or its folder removed) or unreadable
        return gr.skip(), views.message(gone, "error"), None
    except BusyError as exc:  # the file is fine: it stays in the store for the next try
        return gr.skip(), views.message(str(exc), "error"), None
    except SketchError as exc:
        if Path(path).resolve().is_relative_to(Path(get_upload_folder()).resolve()):
            Path(path).unlink(missing_ok=True)
        return gr.skip(), views.message(f"Upload refused: {exc}", "error"), None
    # downloads are named after the file (fish.svg: fish-animation.svg); the editor keeps the name
    return (
        editor_payload(sketch, file_stem(Path(path).name)),
        views.message("Loaded into the editor." + warnings_line(sketch)),
        gr.skip(),
    )


def reference_frames(services: Services, path: object, request: gr.Request | None = None) -> tuple:
    """(Frames slider, message) for an uploaded reference video: fit makes as many frames as it has."""
    from livesketch.optim.reference import frame_count

    if not path or not isinstance(path, str):
        return gr.skip(), ""
    unreadable = views.message("The reference video cannot be read: upload a GIF, MP4 or animated SVG.", "error")
    if not regular_file(path):  # a folder under the upload folder would be read as PNG frames
        return gr.skip(), unreadable
    try:
        with services.parse_gate.slot(visitor(request)):
            count = frame_count(path)
    except BusyError as exc:
        return gr.skip(), views.message(str(exc), "error")
    except (LiveSketchError, OSError):
        return gr.skip(), unreadable
    frames = min(max(count, 2), services.config.max_frames)
    note = f"The reference video has {count} frames; Frames (under Run settings) is set to {frames}"
    note += (
        "."
        if frames == count
        else ", the most this server makes."
        if count > frames
        else ", the fewest an animation has."
    )
    return frames, views.message(note)


def prior_banner(services: Services) -> str:
    """One sentence about the configured prior when it is unavailable here, loading or cannot be
    loaded, else nothing; never a server path."""
    name = services.config.prior
    shown = Path(name).name if Path(name).is_absolute() else name
    why = capacity.unavailable(services.config, name)
    if why:
        return views.notice(f"The prior {shown} is unavailable: {why}, {FALLBACK}")
    failure = services.priors.failure(name)
    if failure:
        return views.notice(f"The prior {shown} could not be loaded, {FALLBACK}", detail=views.without_paths(failure))
    if services.priors.loading == name:
        return views.notice(
            f"The prior {shown} is loading (a first use downloads it from the Hugging Face hub); "
            "runs start once it is ready."
        )
    return ""


def page_state(services: Services) -> tuple:
    """The banner, and the prior choice to preselect (the toy prior when the configured one failed;
    selecting it shows its vocabulary and applies its settings, see :func:`prior_settings`)."""
    config = services.config
    failed = services.priors.failure(config.prior) is not None or capacity.unavailable(config, config.prior) is not None
    choice = TOY if failed and config.prior != TOY else gr.skip()
    return prior_banner(services), choice


#: the global transform's weights, in the order of the page's sliders
GLOBAL_WEIGHTS = ("translation", "rotation", "scale", "shear")


def prior_settings(services: Services, choice: str) -> tuple:
    """(vocabulary visibility, steps, frames, motion, translation, rotation, scale, shear) for a prior
    choice: the toy prior's recommended settings and its vocabulary when it is chosen, the page's
    defaults for the others; fit leaves Frames alone (an uploaded reference sets it to its own
    count, :func:`reference_frames`)."""
    from livesketch.optim.config import AnimateConfig
    from livesketch.prior.recommended import recommended

    config = services.config
    name = choice_prior(config, choice)
    base = recommended(name)["animate"] if name != FIT else {}
    weights = AnimateConfig(**{k: v for k, v in base.items() if k in GLOBAL_WEIGHTS})
    device = capacity.limits(config)
    return (
        gr.update(visible=name == TOY),
        min(base.get("steps", config.steps), device.steps),
        min(base.get("frames", config.frames), device.frames) if name != FIT else gr.skip(),
        base.get("motion", 0.5),
        *(getattr(weights, k) for k in GLOBAL_WEIGHTS),
    )


def prompt_changed(services: Services, prompt: object, choice: object, progress: object) -> tuple:
    """(the line below the prompt and prior choice, progress) as the prompt or the prior choice changes: what
    the chosen prior's declared vocabulary makes of the prompt, the line hidden when there is
    nothing to say (a prior without one, an empty box: the page keeps its layout), and the
    empty-prompt refusal cleared once a prompt is typed."""
    line = prompting.reading_line(prompt, prompting.prior_vocabulary(choice_prior(services.config, choice)))
    typed = isinstance(prompt, str) and prompt.strip()
    refused = isinstance(progress, str) and views.field_mark("prompt") in progress
    return gr.update(value=line, visible=bool(line)), "" if typed and refused else gr.skip()


def prompt_hints(services: Services, choice: object, example_sets: list[str]) -> tuple:
    """(the prompt box's placeholder, then per example set a visibility) for a prior choice: the
    chosen prior's own kind of prompt, and the examples of ``example_sets`` (the radio value each set
    is for) made for it; fit shows the configured prior's."""
    config = services.config
    shown = choice if choice in example_sets else example_sets[0]
    placeholder = prompting.example_prompt(prompting.prior_vocabulary(choice_prior(config, shown)))
    return gr.update(placeholder=placeholder), *(gr.update(visible=value == shown) for value in example_sets)


def expected_time(services: Services, choice: object, steps: object, frames: object) -> str:
    """The expected time of a run with these settings on this server, from measured step times;
    a warning above capacity.WARN_S. Empty when the inputs are not numbers yet."""
    config = services.config
    if (
        choice not in [value for _, value in prior_choices(config)]
        or isinstance(steps, bool)
        or isinstance(frames, bool)
    ):
        return ""
    if not isinstance(steps, (int, float)) or not isinstance(frames, (int, float)) or steps < 1 or frames < 1:
        return ""
    name = choice_prior(config, choice)
    if name != FIT and capacity.unavailable(config, name):
        return views.message("This prior is unavailable here; choose the toy prior or fit.", "error")
    size = render_size(name, config)
    seconds = services.step_times.expected_s(name, size, int(steps), int(frames))
    measured = services.step_times.measured(name, size, int(frames))
    return views.expected_time(seconds, int(steps), capacity.WARN_S, measured)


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


def _submit(services: Services, form: RunForm, request: gr.Request | None) -> str:
    """Check the form, parse the sketch (at the parse gate, in the visitor's own line), queue the
    run; its id. LiveSketchError says what to fix."""
    config = services.config
    form.request(config, sketch=None)  # the cheap checks first: a refused form costs no parse
    who = visitor(request)
    services.runner.check_room(who)  # nor does a run the queue would refuse
    with services.parse_gate.slot(who) as load:
        sketch = sketch_from_editor(form.svg, config.max_upload_bytes, config.parse_budget_s, load)
    return tracking.start(services, form.request(config, sketch), form.svg, who)


def run_page(services: Services, form: RunForm, request: gr.Request | None = None) -> Iterator[tuple]:
    """The Run button's generator: validate, start the run, then watch it (see :func:`watch_run`).

    The run is a server-side job: the page going away (Gradio closes this generator) leaves it
    running, and a page opened on ``?run=<id>`` finds it again.
    """
    try:
        run_id = _submit(services, form, request)
    except LiveSketchError as exc:
        yield _updates(progress=views.message(str(exc), "error", field=getattr(exc, "field", None)))
        return
    yield _updates(
        progress=views.message("Queued."), result="", downloads="", share="", embed="", motion_view="", run_id=run_id
    )
    yield from watch_run(services, run_id, request)


def watch_run(
    services: Services, run_id: str, request: gr.Request | None = None, poll_s: float = WATCH_POLL_S
) -> Iterator[tuple]:
    """The page's view of the run ``run_id``, from its record, until the run ends.

    Progress, the latest preview, then the result (a cancelled run's last state, marked partial).
    Run is disabled, saying why, while the run goes on. The run's phase (phases.py) goes to the
    hidden ``run_state`` too, whose change refreshes "Your runs", so the list says what the line says.
    """
    shown: tuple | None = None
    preview_step = 0
    while True:
        status = services.records.status(run_id)
        if status is None:
            yield _updates(
                progress=views.message("There is no run with this id on this server: start a new one.", "error"),
                run_id="",
            )
            return
        now = phase(status, services.clock(), services.config.stall_s)
        seen = (now, status.step, status.eta_s, status.preview, status.result)
        if seen != shown:
            shown = seen
            changed = {}
            if status.preview != preview_step and status.state == "running":
                preview_step = status.preview
                svg = services.records.preview(run_id)
                if svg:
                    changed["preview"] = views.animation_img(svg, f"preview at step {status.preview}")
            yield _status_view(services, request, run_id, status, changed, now)
        if status.final:
            return
        if services.runner.stopping:  # open event streams must end for the server to stop
            note = (
                "The server is restarting; your run continues from its checkpoint when it is back: "
                "reload this page in a minute."
            )
            yield _updates(
                progress=views.message(note), run_id=run_id, run_button=gr.update(interactive=True, value="Run")
            )
            return
        time.sleep(poll_s)


def _status_view(
    services: Services, request: gr.Request | None, run_id: str, status: RunStatus, changed: dict, now: Phase
) -> tuple:
    """The page's outputs for one state of a run, in its phase ``now``."""
    busy = gr.update(interactive=False, value=BUSY_LABEL)
    mark = f"{now.key}: {now.words}"
    if now.key == "waiting":
        line = views.message(now.line, state=now.key)
        return _updates(progress=line, run_id=run_id, run_button=busy, run_state=mark, **changed)
    if status.state in ("running", "interrupted", "cancelling"):
        if status.state == "running" and status.total:  # the bar from the start, its ETA the stored pace until step 1
            bar = views.progress_bar(status.step, status.total, status.eta_s, status.note, now.key, now.line)
        else:
            bar = views.message(now.line or "Starting.", state=now.key)
        return _updates(
            progress=bar, banner=prior_banner(services), run_id=run_id, run_button=busy, run_state=mark, **changed
        )
    ready = gr.update(interactive=True, value="Run")
    stored = services.store.get(status.result) if status.result else None
    if status.state == "failed" or (status.state == "done" and stored is None):
        text = views.without_paths(
            status.message or "The run stopped unexpectedly; the server log has the details. Try again."
        )
        return _updates(
            progress=views.message(text, "error", state=now.key),
            banner=prior_banner(services),
            run_id=run_id,
            run_button=ready,
            run_state=mark,
        )
    if stored is None:  # cancelled before it started, or while its last state is being saved
        note = status.message or (
            f"Cancelled at step {status.step} of {status.total}." if status.step else "Cancelled before it started."
        )
        return _updates(progress=views.message(note, state=now.key), run_id=run_id, run_button=ready, run_state=mark)
    if status.partial:
        note = f"cancelled at step {status.step} of {status.total}: the result below is its last state (partial)"
    elif status.resumed_from:
        note = f"done; resumed from step {status.resumed_from} after a server restart"
    else:
        note = "done"
    note = f"{note}. {status.note}" if status.note else note
    stem = editor_stem((services.records.request(run_id) or {}).get("svg"))
    return _finish(
        services, request, stored, status, note, stem, now.key, run_id=run_id, run_button=ready, run_state=mark
    )


def _finish(
    services: Services,
    request: gr.Request | None,
    stored: Result,
    status: RunStatus,
    note: str,
    stem: str,
    state: str,
    **more,
) -> tuple:
    """The result (its downloads named ``stem``-..., sketches.editor_stem) with ``note`` beside the bar."""
    url = share_url(services.config, request, stored.id)
    animation = load_animation(stored.svg)  # the stored SVG: a Ray worker hands back only the stored result
    vb = animation.sketch.viewbox
    return _updates(
        **more,
        progress=views.progress_bar(status.step, status.total, None, note, state),
        preview="",  # the result takes the preview's place, right under Run
        result=views.animation_img(stored.svg.read_text(encoding="utf-8"), "the animated sketch"),
        downloads=views.download_links(stored.id, stem, [path.name for path in stored.downloads()]),
        share=url,
        embed=views.embed_snippet(url, vb.doc_width, vb.doc_height),
        banner=prior_banner(services),
        motion_view=views.motion_panel(
            describe_motion(animation),
            stored.motion.read_text(encoding="utf-8"),
            stored.onion.read_text(encoding="utf-8"),
            name_motion(animation),
        ),
    )


def reattach(services: Services, request: gr.Request | None) -> Iterator[tuple]:
    """The page load: on ``?run=<id>``, put the run's sketch and prompt back and watch the run.

    Yields the Run outputs followed by the editor and the prompt.
    """
    run_id = request.query_params.get("run") if request is not None else None
    data = services.records.request(run_id) if run_id else None
    if data is None:  # ?run= names no run (guard.py empties a value too long to be an id)
        message = (
            views.message("There is no run with this id on this server: start a new one.", "error")
            if run_id is not None
            else gr.skip()
        )
        yield (*_updates(progress=message), gr.skip(), gr.skip())
        return
    config = services.config
    try:
        with services.parse_gate.slot(visitor(request)) as load:
            svg = data.get("svg")
            editor = editor_payload(sketch_from_editor(svg, config.max_upload_bytes, config.parse_budget_s, load))
    except LiveSketchError:
        editor = gr.skip()
    first = True
    for updates in watch_run(services, run_id, request):
        yield (*updates, editor if first else gr.skip(), data.get("prompt", "") if first else gr.skip())
        first = False


def my_runs(services: Services, ids_json: object, request: gr.Request | None = None) -> str:
    """The "Your runs" list for the run ids this browser keeps (JSON text from its local storage).

    Only those ids are looked up; the server never lists runs by any other means.
    """
    try:
        ids = json.loads(ids_json) if isinstance(ids_json, str) and ids_json else []
    except ValueError:
        ids = []
    rows = []
    for run_id in ids[:MY_RUNS] if isinstance(ids, list) else []:
        status = services.records.status(run_id) if isinstance(run_id, str) else None
        if status is None:
            continue
        stored = services.store.get(status.result) if status.result else None
        now = phase(status, services.clock(), services.config.stall_s)
        rows.append(
            views.RunRow(
                run_id=run_id,
                state=now.key,
                words=now.words,
                prompt=str((services.records.request(run_id) or {}).get("prompt", "")),
                share=share_url(services.config, request, stored.id) if stored else "",
                thumbnail=share_path(stored.id) if stored else "",
            )
        )
    return views.runs_list(rows)


def cancel_run(services: Services, run_id: object) -> None:
    """Cancel the run ``run_id`` (its id is the right to cancel it), waiting or running."""
    if isinstance(run_id, str) and services.records.status(run_id) is not None:
        services.runner.cancel(run_id)
