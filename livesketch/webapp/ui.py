"""The Gradio page: the layout and its wiring. What the events do lives in handlers.py.

Every component that tests or users address has a stable elem_id. The editor is a gr.HTML whose
JavaScript (static/editor.js) owns the drawing; its value is the SVG it writes.
"""

from __future__ import annotations

from pathlib import Path

import gradio as gr
from gradio_client.utils import is_http_url_like

from livesketch.defaults import GlobalWeights
from livesketch.webapp import handlers, prompting, views
from livesketch.webapp.config import TOY
from livesketch.webapp.forms import (
    DEFAULT_CHOICE,
    SKETCH_SIZE,
    VIDEO_SIZES,
    RunForm,
    choice_prior,
    number_fields,
    prior_choices,
    regular_file,
)
from livesketch.webapp.runs import FIT
from livesketch.webapp.services import Services

#: editor.js, editor.css and the page's scripts: package data (in the repository a link to the top-level static/)
STATIC = Path(__file__).resolve().parent / "static"
EXAMPLES = prompting.EXAMPLES
#: the editor builds its own DOM inside this; the template never depends on the value
EDITOR_TEMPLATE = '<div class="ls-editor"></div>'
#: the browser's side of "Your runs": keep a run id (newest first) in local storage, put it in the
#: page's address (a reload reattaches), and hand the kept ids to the server's list
REMEMBER_RUN_JS = f"""(id) => {{
  const key = "livesketch-runs";
  let ids = [];
  try {{ ids = JSON.parse(localStorage.getItem(key) || "[]"); }} catch (e) {{ ids = []; }}
  if (!Array.isArray(ids)) ids = [];
  if (id) {{
    ids = [id, ...ids.filter((x) => x !== id)].slice(0, {handlers.MY_RUNS});
    localStorage.setItem(key, JSON.stringify(ids));
    const url = new URL(window.location.href);
    url.searchParams.set("run", id);
    window.history.replaceState(null, "", url);
  }}
  return [JSON.stringify(ids)];
}}"""


def copy_button(label: str, target: str) -> gr.Button:
    """A button named for what it copies: the text box ``target``'s value, copied in the browser
    (static/copy.js copies on click and says whether it did)."""
    return gr.Button(label, size="sm", elem_id=f"copy-{target}", elem_classes=["ls-copy"])


class UploadField(gr.File):
    """gr.File (the same component in the browser) that keeps only regular files among its files.

    An event may name any path under Gradio's upload folder, one of its folders too. Gradio adds
    the path to the component's files, which its clean-up (every few minutes, and at shutdown)
    removes one by one with os.remove: a folder there stops the clean-up for good, so uploads would
    never expire again. Any other path passes through unkept, and the handlers refuse it.
    """

    is_template = True

    @staticmethod
    def _kept(path: object) -> bool:
        """Whether Gradio may keep ``path`` as it does (nothing, a URL it downloads, a regular file)."""
        return path is None or is_http_url_like(str(path)) or regular_file(path)

    def move_resource_to_block_cache(self, url_or_file_path):
        if not self._kept(url_or_file_path):
            return str(url_or_file_path)
        return super().move_resource_to_block_cache(url_or_file_path)

    async def async_move_resource_to_block_cache(self, url_or_file_path):
        if not self._kept(url_or_file_path):
            return str(url_or_file_path)
        return await super().async_move_resource_to_block_cache(url_or_file_path)


def build_page(services: Services) -> gr.Blocks:
    """The gr.Blocks of the app (queue not yet configured)."""
    config = services.config
    ranges = number_fields(config)

    def slider(name: str, value: float, step: float, info: str) -> gr.Slider:
        field = ranges[name]
        return gr.Slider(field.lo, field.hi, value, step=step, label=field.label, info=info, elem_id=name)

    # Uploads live in Gradio's cache until they expire (checked every few minutes).
    ttl = config.upload_ttl_s
    with gr.Blocks(title="livesketch", delete_cache=(max(min(ttl // 4, 300), 1), ttl)) as page:
        gr.Markdown(
            "# livesketch\nDraw a sketch (or upload an SVG), describe how it should move, and watch it come alive "
            "as one animated SVG that plays in any browser."
        )
        banner = gr.HTML(elem_id="prior-status")
        with gr.Row():
            with gr.Column():
                editor = gr.HTML(
                    value="",
                    html_template=EDITOR_TEMPLATE,
                    js_on_load=(STATIC / "editor.js").read_text(encoding="utf-8"),
                    elem_id="sketch-editor",
                )
                sketch_info = gr.HTML(
                    views.message("The editor is empty: draw, upload an SVG or pick an example."), elem_id="sketch-info"
                )
                upload = UploadField(
                    label="Upload an SVG (opens in the editor)", file_types=[".svg"], type="filepath", elem_id="upload"
                )
                upload_info = gr.HTML(elem_id="upload-info")
            with gr.Column():
                default_words = prompting.prior_vocabulary(choice_prior(config, DEFAULT_CHOICE))
                prompt = gr.Textbox(
                    label="Prompt",
                    placeholder=prompting.example_prompt(default_words),
                    info="What should happen, in a short sentence.",
                    max_length=config.max_prompt_chars,
                    elem_id="prompt",
                )
                prior_choice = gr.Radio(prior_choices(config), value=DEFAULT_CHOICE, label="Prior", elem_id="prior")
                # what the chosen prior's declared vocabulary makes of the prompt, before Run; below the
                # radio, not between it and the prompt box: a block there splits their form group (18 px)
                reading = gr.HTML(visible=False, elem_id="prompt-reading")
                vocabulary = gr.HTML(views.toy_vocabulary(), visible=config.prior == TOY, elem_id="toy-vocabulary")
                reference = UploadField(
                    label="Reference video for fit (GIF, MP4 or animated SVG)",
                    file_types=[".gif", ".mp4", ".webm", ".svg"],
                    type="filepath",
                    elem_id="reference",
                )
                reference_info = gr.HTML(elem_id="reference-info")
                with gr.Accordion("Motion", open=False, elem_id="motion-settings"):
                    motion = slider(
                        "motion",
                        0.5,
                        0.05,
                        "Higher moves more; lower keeps closer to your drawing (the local learning rate).",
                    )
                    translation = slider(
                        "translation", GlobalWeights.translation, 0.05, "How far the whole sketch may travel."
                    )
                    rotation = slider("rotation", GlobalWeights.rotation, 0.005, "How much the whole sketch may turn.")
                    scale = slider("scale", GlobalWeights.scale, 0.01, "How much the whole sketch may grow or shrink.")
                    shear = slider("shear", GlobalWeights.shear, 0.01, "How much the whole sketch may slant.")
                with gr.Accordion("Run settings", open=False, elem_id="run-settings"):
                    steps = slider("steps", config.steps, 1, "Optimisation steps: 1000 in the paper, 500 is fast.")
                    frames = slider("frames", config.frames, 1, "Frames of the animation (24 in the paper).")
                    fps = slider("fps", config.fps, 1, "Playback speed of the result.")
                    seed = gr.Number(
                        1000,
                        precision=0,
                        minimum=ranges["seed"].lo,
                        maximum=ranges["seed"].hi,
                        label=ranges["seed"].label,
                        info="The same seed gives the same result.",
                        elem_id="seed",
                    )
                    loop = gr.Checkbox(
                        False,
                        label="Loop",
                        info="The last frame returns to the first, for a seamless loop.",
                        elem_id="loop",
                    )
                    video_size = gr.Radio(
                        VIDEO_SIZES,
                        value=SKETCH_SIZE,
                        label="Video size",
                        info="The longer side of the GIF and MP4.",
                        elem_id="video-size",
                    )
                with gr.Row():
                    run = gr.Button("Run", variant="primary", elem_id="run")
                    cancel = gr.Button("Cancel", elem_id="cancel")
                estimate = gr.HTML(elem_id="expected-time")
                progress = gr.HTML(elem_id="progress")
                preview = gr.HTML(elem_id="preview")
                # right under Run, so a phone (one column) shows the result where the run started
                result = gr.HTML(elem_id="result")
                run_id = gr.Textbox(visible=False, elem_id="run-id")
                # the run's phase (phases.py): when it changes, "Your runs" is read again
                run_state = gr.Textbox(visible=False, elem_id="run-state")
        gr.Markdown("## Result")
        with gr.Row():
            with gr.Column():
                gr.Markdown(
                    "Downloads, named after the sketch: animated SVG (SMIL, and CSS keyframes), Lottie (.json, "
                    ".lottie), MP4, GIF, frames"
                )
                downloads = gr.HTML(elem_id="downloads")
            with gr.Column():
                share = gr.Textbox(label="Share link", interactive=False, elem_id="share-link")
                copy_button("Copy share link", "share-link")
                embed = gr.Textbox(label="Embed in a web page", interactive=False, elem_id="embed")
                copy_button("Copy embed code", "embed")
        motion_view = gr.HTML(elem_id="motion-view")
        gr.Markdown("## Your runs")
        runs_list = gr.HTML(views.runs_list([]), elem_id="my-runs")
        # one set of examples per prior choice that takes a prompt, each in that prior's own words;
        # the configured prior's set keeps the id "examples", the others add their choice's value
        example_sets, example_views = [], []
        for _, value in prior_choices(config):
            rows = prompting.example_rows(prompting.prior_vocabulary(choice_prior(config, value)))
            if value == FIT or not rows:
                continue
            example_sets.append(value)
            example_views.append(
                gr.Examples(
                    rows,
                    inputs=[upload, prompt],
                    label="Examples: click one, then Run",
                    elem_id="examples" if value == DEFAULT_CHOICE else f"examples-{value}",
                    visible=value == DEFAULT_CHOICE,
                    api_name=f"load_example_{value}",
                ).dataset
            )

        # Parsing holds a core: these events wait at the parse gate (services.parse_gate), each visitor in
        # a line of its own, not in a place of Gradio's queue that one visitor's heavy files could hold.
        parsing = dict(concurrency_limit=None, show_progress="hidden", api_visibility="private")

        def on_editor(svg, request: gr.Request):
            return handlers.describe_editor(services, svg, request)

        def on_upload(path, request: gr.Request):
            return handlers.load_upload(services, path, request)

        def on_reference(path, request: gr.Request):
            return handlers.reference_frames(services, path, request)

        editor.change(on_editor, editor, sketch_info, trigger_mode="always_last", **parsing)
        # a refusal beside the upload box, or the loaded sketch in the editor (and Run), scrolled into view
        upload.change(on_upload, upload, [editor, upload_info, upload], **parsing).then(
            None, None, None, js=(STATIC / "reveal.js").read_text(encoding="utf-8"), show_progress="hidden"
        )
        # fit makes as many frames as the reference has: the slider shows it before Run
        reference.change(on_reference, reference, [frames, reference_info], **parsing)

        def on_run(svg, text, choice, ref, mo, tr, ro, sc, sh, st, fr, fp, sd, lp, vs, request: gr.Request):
            form = RunForm(svg, text, choice, ref, mo, tr, ro, sc, sh, st, fr, fp, sd, lp, vs)
            yield from handlers.run_page(services, form, request)

        run_outputs = [progress, preview, result, downloads, share, embed, banner, motion_view, run_id, run, run_state]

        def my_runs(ids, request: gr.Request):
            return handlers.my_runs(services, ids, request)

        # The expected time before Run, for the settings chosen, refreshed as they change and as runs end.
        def on_settings(choice, st, fr):
            return handlers.expected_time(services, choice, st, fr)

        timing = dict(
            fn=on_settings,
            inputs=[prior_choice, steps, frames],
            outputs=estimate,
            preprocess=False,
            show_progress="hidden",
            api_visibility="private",
        )
        # "Your runs": refreshed on load, when a run starts (its id arrives), as its phase changes and when it ends
        list_runs = dict(
            fn=my_runs,
            inputs=run_id,
            outputs=runs_list,
            js=REMEMBER_RUN_JS,
            show_progress="hidden",
            api_visibility="private",
        )
        run.click(
            on_run,
            [
                editor,
                prompt,
                prior_choice,
                reference,
                motion,
                translation,
                rotation,
                scale,
                shear,
                steps,
                frames,
                fps,
                seed,
                loop,
                video_size,
            ],
            run_outputs,
            concurrency_limit=None,  # the job layer queues runs itself, with positions and "queue full"
            preprocess=False,  # forms.RunForm checks the raw values, with the page's own messages
            show_progress="hidden",
            api_name="run",
        ).then(**list_runs).then(**timing)

        def on_cancel(rid) -> None:
            handlers.cancel_run(services, rid)

        cancel.click(on_cancel, run_id, None, concurrency_limit=None, show_progress="hidden", api_name="cancel")
        run_id.change(**list_runs)
        run_state.change(**list_runs)

        def on_reattach(request: gr.Request):
            yield from handlers.reattach(services, request)

        page.load(
            on_reattach,
            None,
            [*run_outputs, editor, prompt],
            concurrency_limit=None,
            show_progress="hidden",
            api_visibility="private",
        ).then(**list_runs).then(**timing)

        for control in (prior_choice, steps, frames):
            control.change(**timing, trigger_mode="always_last")
        page.load(**timing)
        # A number box shows what will run: typed values are brought into the control's range and step.
        page.load(None, None, None, js=(STATIC / "numbers.js").read_text(encoding="utf-8"))
        # Copy buttons say whether they copied.
        page.load(None, None, None, js=(STATIC / "copy.js").read_text(encoding="utf-8"))
        # Enter in the prompt presses Run in the browser: the same event, nothing wired twice
        prompt.submit(None, None, None, js="() => document.querySelector('#run').click()")
        prior_choice.change(
            lambda choice: handlers.prior_settings(services, choice),
            prior_choice,
            [vocabulary, steps, frames, motion, translation, rotation, scale, shear],
            show_progress="hidden",
            api_visibility="private",
        )
        # The line below the prompt and prior choice, refreshed as the prompt or the prior choice changes (no parse).
        reading_event = dict(
            fn=lambda text, choice, shown: handlers.prompt_changed(services, text, choice, shown),
            inputs=[prompt, prior_choice, progress],
            outputs=[reading, progress],
            preprocess=False,
            show_progress="hidden",
            api_visibility="private",
            trigger_mode="always_last",
        )
        prompt.change(**reading_event)
        prior_choice.change(**reading_event)
        if example_sets:
            prior_choice.change(
                lambda choice: handlers.prompt_hints(services, choice, example_sets),
                prior_choice,
                [prompt, *example_views],
                preprocess=False,
                show_progress="hidden",
                api_visibility="private",
            )
        page.load(
            lambda: handlers.page_state(services),
            None,
            [banner, prior_choice],
            show_progress="hidden",
            api_visibility="private",
        )
    return page
