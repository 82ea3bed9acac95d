"""The Gradio page: editor, prompt and controls, streamed run, result with downloads and share link.

Everything shown is built from numbers and the project's own text (views.py); uploaded markup
never reaches the page. The handlers are thin: parsing lives in sketches.py, running in jobs.py and
runs.py, storing in results.py.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import gradio as gr

from livesketch.errors import LiveSketchError, SketchError
from livesketch.webapp import views
from livesketch.webapp.config import TINY, AppConfig
from livesketch.webapp.jobs import JobRunner
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.results import ResultStore
from livesketch.webapp.runs import FIT, RunRequest, make_task
from livesketch.webapp.share import share_path
from livesketch.webapp.sketches import describe, editor_payload, read_upload, sketch_from_editor, warnings_line

STATIC = Path(__file__).resolve().parents[2] / "static"
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: the editor builds its own DOM inside this; the template never depends on the value
EDITOR_TEMPLATE = '<div class="ls-editor"></div>'
#: prior choices besides the configured one
DEFAULT_CHOICE = "default"


@dataclass
class Services:
    """What the page's handlers use; one of each per server."""

    config: AppConfig
    runner: JobRunner
    priors: PriorProvider
    store: ResultStore

    def prior_name(self, choice: str) -> str:
        """The prior (or FIT) a radio choice stands for."""
        return self.config.prior if choice == DEFAULT_CHOICE else choice


def example_rows() -> list[list[str]]:
    """[svg path, prompt] for each of the project's example sketches (examples/prompts.json)."""
    prompts_file = EXAMPLES / "prompts.json"
    if not prompts_file.is_file():
        return []
    prompts = json.loads(prompts_file.read_text(encoding="utf-8"))
    return [[str(EXAMPLES / name), prompt] for name, prompt in sorted(prompts.items()) if (EXAMPLES / name).is_file()]


def prior_banner(services: Services) -> str:
    """One sentence about the configured prior when it is loading or cannot be loaded, else nothing."""
    name = services.config.prior
    failure = services.priors.failure(name)
    if failure:
        return (
            f"**The prior `{name}` is unavailable** ({failure.rstrip('.')}); the page still works with the tiny "
            "test prior or by fitting your sketch to a reference video."
        )
    if services.priors.loading == name:
        return f"The prior `{name}` is loading (a first use downloads it from the Hugging Face hub); runs start once it is ready."
    return ""


def share_url(request: gr.Request | None, result_id: str) -> str:
    """The absolute share URL as this client reached the server (proxies' forwarded headers first)."""
    path = share_path(result_id)
    if request is None:
        return path
    headers = request.headers
    host = headers.get("x-forwarded-host") or headers.get("host")
    scheme = headers.get("x-forwarded-proto") or "http"
    return f"{scheme}://{host}{path}" if host else path


def build_page(services: Services) -> gr.Blocks:
    """The gr.Blocks of the app (queue not yet configured)."""
    config = services.config
    choices = [(f"Text-to-video prior: {config.prior}", DEFAULT_CHOICE)]
    if config.prior != TINY:
        choices.append(("Tiny test prior (offline; its motion means nothing)", TINY))
    choices.append(("Fit to a reference video (no prior)", FIT))

    with gr.Blocks(title="livesketch") as page:
        gr.Markdown(
            "# livesketch\nDraw a sketch (or upload an SVG), describe how it should move, and watch it come alive "
            "as one animated SVG that plays in any browser."
        )
        banner = gr.Markdown(elem_id="prior-status")
        with gr.Row():
            with gr.Column():
                editor = gr.HTML(
                    value="",
                    html_template=EDITOR_TEMPLATE,
                    js_on_load=(STATIC / "editor.js").read_text(encoding="utf-8"),
                    elem_id="sketch-editor",
                )
                sketch_info = gr.HTML(views.message("The editor is empty: draw, upload an SVG or pick an example."), elem_id="sketch-info")
                upload = gr.File(label="Upload an SVG (opens in the editor)", file_types=[".svg"], type="filepath", elem_id="upload")
            with gr.Column():
                prompt = gr.Textbox(label="Prompt", placeholder="The cat is playing.", info="What should happen, in a short sentence.", elem_id="prompt")
                prior_choice = gr.Radio(choices, value=DEFAULT_CHOICE, label="Prior", elem_id="prior")
                reference = gr.File(
                    label="Reference video for fit (GIF, MP4 or animated SVG)",
                    file_types=[".gif", ".mp4", ".webm", ".svg"],
                    type="filepath",
                    elem_id="reference",
                )
                with gr.Accordion("Motion", open=False, elem_id="motion-settings"):
                    motion = gr.Slider(0, 1, 0.5, step=0.05, label="Motion vs fidelity", info="Higher moves more; lower keeps closer to your drawing (the local learning rate).", elem_id="motion")
                    translation = gr.Slider(0, 2, 1.0, step=0.05, label="Translation weight", info="How far the whole sketch may travel.", elem_id="translation")
                    rotation = gr.Slider(0, 0.2, 0.01, step=0.005, label="Rotation weight", info="How much the whole sketch may turn.", elem_id="rotation")
                    scale = gr.Slider(0, 0.5, 0.05, step=0.01, label="Scale weight", info="How much the whole sketch may grow or shrink.", elem_id="scale")
                    shear = gr.Slider(0, 0.5, 0.1, step=0.01, label="Shear weight", info="How much the whole sketch may slant.", elem_id="shear")
                with gr.Accordion("Run settings", open=False, elem_id="run-settings"):
                    steps = gr.Slider(1, 2000, config.steps, step=1, label="Steps", info="Optimisation steps: 1000 in the paper, 500 is fast.", elem_id="steps")
                    frames = gr.Slider(2, 48, config.frames, step=1, label="Frames", info="Frames of the animation (24 in the paper).", elem_id="frames")
                    fps = gr.Slider(1, 30, config.fps, step=1, label="Frames per second", info="Playback speed of the result.", elem_id="fps")
                    seed = gr.Number(1000, precision=0, label="Seed", info="The same seed gives the same result.", elem_id="seed")
                    loop = gr.Checkbox(False, label="Loop", info="The last frame returns to the first, for a seamless loop.", elem_id="loop")
                with gr.Row():
                    run = gr.Button("Run", variant="primary", elem_id="run")
                    cancel = gr.Button("Cancel", elem_id="cancel")
                progress = gr.HTML(elem_id="progress")
                preview = gr.HTML(elem_id="preview")
        rows = example_rows()
        if rows:
            gr.Examples(rows, inputs=[upload, prompt], label="Examples: click one, then Run", elem_id="examples")
        gr.Markdown("## Result")
        with gr.Row():
            result = gr.HTML(elem_id="result")
            with gr.Column():
                downloads = gr.File(label="Downloads: animation.svg, MP4, GIF, frames", file_count="multiple", interactive=False, elem_id="downloads")
                share = gr.Textbox(label="Share link", interactive=False, buttons=["copy"], elem_id="share-link")
                embed = gr.Textbox(label="Embed in a web page", interactive=False, buttons=["copy"], elem_id="embed")

        def on_editor(svg: str) -> str:
            try:
                return views.message(describe(sketch_from_editor(svg, config.max_upload_bytes)))
            except SketchError as exc:
                return views.message(str(exc), "error")

        def on_upload(path: str | None):
            if not path:
                return gr.skip(), gr.skip()
            try:
                sketch = read_upload(path, config.max_upload_bytes)
            except SketchError as exc:
                return gr.skip(), views.message(f"Upload refused: {exc}", "error")
            return editor_payload(sketch), views.message("Loaded into the editor." + warnings_line(sketch))

        editor.change(on_editor, editor, sketch_info, trigger_mode="always_last", concurrency_limit=None, show_progress="hidden")
        upload.change(on_upload, upload, [editor, sketch_info], concurrency_limit=None, show_progress="hidden")

        outputs = [progress, preview, result, downloads, share, embed, banner]

        def on_run(svg, text, choice, ref, mo, tr, ro, sc, sh, st, fr, fp, sd, lp, request: gr.Request):
            yield from run_page(services, request, svg, text, choice, ref, mo, tr, ro, sc, sh, st, fr, fp, sd, lp)

        run.click(
            on_run,
            [editor, prompt, prior_choice, reference, motion, translation, rotation, scale, shear, steps, frames, fps, seed, loop],
            outputs,
            concurrency_limit=None,  # the job layer queues runs itself, with positions and "queue full"
            show_progress="hidden",
            api_name="run",
        )

        def on_cancel(request: gr.Request) -> None:
            services.runner.cancel(request.session_hash)

        cancel.click(on_cancel, None, None, concurrency_limit=None, show_progress="hidden", api_name="cancel")
        page.load(lambda: prior_banner(services), None, banner, show_progress="hidden")
    return page


def _updates(**changed) -> tuple:
    names = ("progress", "preview", "result", "downloads", "share", "embed", "banner")
    return tuple(changed.get(n, gr.skip()) for n in names)


def run_page(services: Services, request: gr.Request | None, svg, text, choice, ref, motion, translation, rotation, scale, shear, steps, frames, fps, seed, loop):
    """The Run button's generator: validate, queue the job, stream its progress, store the result."""
    config = services.config
    name = services.prior_name(choice)
    try:
        sketch = sketch_from_editor(svg, config.max_upload_bytes)
        if name != FIT and not (text or "").strip():
            raise SketchError("The prompt is empty: describe the motion, e.g. 'The cat is playing.'")
        if name == FIT:
            if not ref:
                raise SketchError("Fit needs a reference video: upload a GIF, MP4 or animated SVG first.")
            if Path(ref).stat().st_size > config.max_video_bytes:
                raise SketchError(f"The reference video is over the {config.max_video_bytes / 1e6:.0f} MB limit: upload a shorter or smaller one.")
        run_request = RunRequest(
            sketch=sketch,
            prompt=(text or "").strip(),
            prior=name,
            reference=Path(ref) if ref else None,
            motion=motion,
            translation=translation,
            rotation=rotation,
            scale=scale,
            shear=shear,
            steps=int(steps),
            frames=int(frames),
            fps=float(fps),
            seed=int(seed if seed is not None else 0),
            loop=bool(loop),
        )
        job = services.runner.submit(make_task(run_request, services.priors, config), owner=request.session_hash if request else None)
    except LiveSketchError as exc:
        yield _updates(progress=views.message(str(exc), "error"))
        return
    yield _updates(progress=views.message("Queued."), result="", downloads=None, share="", embed="")

    last_step, total, ended = 0, int(steps), False
    try:
        for event in job.stream():
            if event.kind == "queued":
                yield _updates(progress=views.message(f"Waiting for the GPU: {event.position} run(s) ahead."))
            elif event.kind == "status":
                yield _updates(progress=views.message(event.message), banner=prior_banner(services))
            elif event.kind == "progress":
                p = event.progress
                last_step, total = p.step, p.total
                yield _updates(
                    progress=views.progress_bar(p.step, p.total, p.eta_s),
                    preview=views.animation_img(p.animation.to_svg(precision=1), f"preview at step {p.step}"),
                )
            elif event.kind == "done":
                yield _updates(progress=views.message("Saving animation.svg, MP4, GIF and frames."))
                stored = services.store.save(event.animation, export_size=config.export_size)
                url = share_url(request, stored.id)
                yield _updates(
                    progress=views.progress_bar(total, total, 0.0, "done"),
                    result=views.animation_img(stored.svg.read_text(encoding="utf-8"), "the animated sketch"),
                    downloads=[str(p) for p in stored.downloads()],
                    share=url,
                    embed=views.embed_snippet(url, 256),
                )
            elif event.kind == "cancelled":
                yield _updates(progress=views.message(f"Cancelled at step {last_step} of {total}; the preview shows the last state."))
            else:
                yield _updates(progress=views.message(event.message, "error"), banner=prior_banner(services))
        ended = True
    finally:
        if not ended:  # the page went away mid-run: free the GPU
            job.cancel.set()
