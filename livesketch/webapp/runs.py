"""One run of the page as a job-layer task: the page's settings -> livesketch.animate or fit -> a result.

The run works in its own folder of the result store, named by its run id (its checkpoint goes
there every ``AppConfig.checkpoint_every`` steps and on cancel); when it completes, the folder is
published as a result in one rename. A run the user cancelled is published too, as its last state
(a partial result the user can download and share). A run cancelled because the server stops
keeps its folder (checkpoint.pt, run.json with its settings, its outputs so far): the next
start-up resumes it there. A failed run's folder is removed.
"""

from __future__ import annotations

import logging
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from livesketch import AnimateConfig, FitConfig, animate, fit
from livesketch.defaults import GlobalWeights
from livesketch.errors import AnimationError, LiveSketchError
from livesketch.optim.config import RunSettings
from livesketch.optim.loop import RECENT_STEPS, Progress
from livesketch.prior.recommended import recommended
from livesketch.sketch import Sketch
from livesketch.vocabulary import prompt_reading
from livesketch.webapp.capacity import StepTimes, limits
from livesketch.webapp.config import AppConfig
from livesketch.webapp.jobs import JobContext, Task
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.results import ResultStore
from livesketch.webapp.zerogpu import PROVIDERS, Chunk, run_in_calls, zero_gpu

log = logging.getLogger(__name__)

#: the prior choice that fits a reference video instead of using a text-to-video prior
FIT = "fit"
#: starts a status line the page keeps beside the progress for the whole run (not a passing step)
NOTE = "Note: "


@dataclass
class RunRequest:
    """What the user asked for (already validated by the page).

    ``prior`` is a prior name for :class:`PriorProvider` or :data:`FIT`; ``reference`` is the
    uploaded video for ``fit``; ``export_size`` is the longer side of the GIF and MP4 (None: the
    sketch's own, results.export_side). The rest have their AnimateConfig meaning.
    """

    sketch: Sketch
    prompt: str
    prior: str
    reference: Path | None = None
    motion: float = 0.5
    translation: float = GlobalWeights.translation
    rotation: float = GlobalWeights.rotation
    scale: float = GlobalWeights.scale
    shear: float = GlobalWeights.shear
    steps: int = 500
    frames: int = 24
    fps: float = 8.0
    seed: int = 1000
    loop: bool = False
    export_size: int | None = None


def render_size(prior: str, app: AppConfig) -> int:
    """The side in pixels a run with ``prior`` renders at here: the prior's own recommendation
    (as the toy prior's), else the page's, within this server's device's limit."""
    own = recommended(prior)["animate"].get("size") if prior != FIT else None
    return min(int(own or app.size), limits(app).size)


def preview_due(step: int, total: int, every: int) -> bool:
    """Whether the page gets a preview (the animation so far) at ``step`` of ``total``."""
    return step % max(int(every), 1) == 0 or step >= total


def _reporter(ctx: JobContext, every: int) -> Callable[[Progress], None]:
    """The optimiser's callback: every step to the page, the animation only with a preview
    (preview_due), so a step's event carries numbers alone (and a Ray worker ships no more)."""

    def report(progress: Progress) -> None:
        if not preview_due(progress.step, progress.total, every):
            progress = Progress(
                progress.step,
                progress.total,
                progress.loss,
                progress.eta_s,
                build=_no_preview,
                step_s=progress.step_s,
                measured=progress.measured,
            )
        ctx.progress(progress)

    return report


def _no_preview() -> None:
    """The animation of a step that has no preview: none is built."""
    return None


def settings(request: RunRequest, app: AppConfig) -> RunSettings:
    """The optimiser's settings for ``request`` on this server (FitConfig for ``fit``)."""
    common = dict(
        steps=int(request.steps),
        frames=int(request.frames),
        fps=float(request.fps),
        size=render_size(request.prior, app),
        seed=int(request.seed),
        translation=float(request.translation),
        rotation=float(request.rotation),
        scale=float(request.scale),
        shear=float(request.shear),
        loop=bool(request.loop),
        preview_every=1,  # every step moves the page's bar; the previews come every app.preview_every
        checkpoint_every=app.checkpoint_every,
        device=app.device,
    )
    if request.prior == FIT:
        return FitConfig(**common)
    # a prior's own settings (the toy prior's) fill what the page does not set
    return AnimateConfig.for_prior(request.prior, motion=float(request.motion), **common)


@dataclass
class RunTask:
    """A job-layer task that runs ``request`` with ``priors``, publishes its result into ``store``
    (``ctx.result``) and returns its Animation.

    Kept as data (not a closure) so a runner on other machines can ship the request and the
    settings to a worker and rebuild the task there around that worker's own priors and store.
    ``run_id`` names the work folder (a restarted server finds its checkpoint there); with
    ``resume`` the run continues from that checkpoint.
    """

    request: RunRequest
    priors: PriorProvider
    store: ResultStore
    app: AppConfig
    run_id: str | None = None
    resume: bool = False

    def __call__(self, ctx: JobContext) -> object:
        request, config = self.request, settings(self.request, self.app)
        run = self.store.new_run(self.run_id)
        kept = False
        try:
            animation = _optimise(request, config, self.priors, ctx, run, self.resume, self.app)
            kept = ctx.stopping and bool(animation.info.get("cancelled"))
            if not kept:  # finished, or cancelled by the user: its last state is a (partial) result
                ctx.status("Packing the downloads.")
                ctx.result = self.store.publish(run, animation, request.export_size)
            return animation
        except LiveSketchError as exc:  # e.g. a non-finite loss naming its checkpoint: no server path in the page
            raise type(exc)(str(exc).replace(str(run), "the run's folder")) from None
        except OSError as exc:  # writing the outputs: nearly always a full disk; the log has the rest
            log.exception("writing a run's outputs failed")
            raise AnimationError(
                "Saving the result failed (the server log says why); "
                "check the results folder's disk space and run again."
            ) from exc
        finally:
            if not kept:
                shutil.rmtree(run, ignore_errors=True)


def _optimise(
    request: RunRequest,
    config: RunSettings,
    priors: PriorProvider,
    ctx: JobContext,
    run: Path,
    resume: bool,
    app: AppConfig,
) -> object:
    if request.prior == FIT:
        ctx.status("Fitting the sketch to the reference video.")
    else:
        if not priors.holds(request.prior, config.frames):
            ctx.status("Loading the prior (a first use downloads it from the Hugging Face hub).")
        prior = priors.get(request.prior, config.frames, report=ctx.status)
        read = prior.encode_prompt(request.prompt).read  # cached: animate reuses this embedding
        reading = prompt_reading(request.prompt, request.prior)  # what the page said before Run
        notes = [reading.sentence()] if reading is not None else []
        notes += [read.notice()] if read is not None and read.cut else []
        if notes:
            ctx.status(NOTE + " ".join(notes))
        ctx.status("Optimising.")
    spaces = zero_gpu()
    if spaces is not None:  # borrowed GPU calls of bounded length, each resuming from the checkpoint
        return _in_gpu_calls(spaces, request, config, priors, ctx, run, resume, app)
    if request.prior == FIT:
        return fit(
            request.sketch,
            request.reference,
            config=config,
            callback=_reporter(ctx, app.preview_every),
            cancel=ctx.cancel,
            out_dir=run,
            resume=resume,
        )
    return animate(
        request.sketch,
        request.prompt,
        prior=prior,
        config=config,
        callback=_reporter(ctx, app.preview_every),
        cancel=ctx.cancel,
        out_dir=run,
        resume=resume,
    )


def _in_gpu_calls(
    spaces: object,
    request: RunRequest,
    config: RunSettings,
    priors: PriorProvider,
    ctx: JobContext,
    run: Path,
    resume: bool,
    app: AppConfig,
) -> object:
    """The run as several ZeroGPU calls (zerogpu.run_in_calls), the page hearing of each call's end."""
    PROVIDERS[str(app.results_dir)] = priors  # where a forked call finds the prior loaded here
    per_frame = StepTimes(app.results_dir).per_frame_step(request.prior, config.size)
    step_s = per_frame * config.frames if per_frame is not None else None

    def report(animation: object) -> None:
        done, losses = animation.info["steps_done"], animation.info["loss"]
        loss = float(np.mean([v[-1] for v in losses.values() if v])) if losses else float("nan")
        per_step = animation.info["timings_ms"]["per_step"]
        own = float(np.median(per_step[-RECENT_STEPS:])) / 1000.0 if per_step else step_s
        eta = (config.steps - done) * (own or 0.0)
        measured = len(per_step) if per_step else 0
        ctx.progress(Progress(done, config.steps, loss, eta, lambda: animation, step_s=own, measured=measured))

    chunk = Chunk(request, config, run, str(app.results_dir))
    return run_in_calls(spaces, chunk, step_s, resume, report, ctx.cancel)


def make_task(
    request: RunRequest,
    priors: PriorProvider,
    store: ResultStore,
    app: AppConfig,
    run_id: str | None = None,
    resume: bool = False,
) -> Task:
    """A task that runs ``request`` in the job worker (in the folder of ``run_id``, resuming it
    from its checkpoint with ``resume``), publishes its result and returns its Animation."""
    return RunTask(request, priors, store, app, run_id, resume)
