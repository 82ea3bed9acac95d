"""The optimisation loop shared by ``animate`` and ``fit``.

Each step runs the run's passes (:mod:`livesketch.optim.passes`) in order, and each pass reads as
the data flow: the field gives every frame's control points -> the rasterizer draws the frames
(for a scene of groups, a renderer draws several views, each a clip: :mod:`livesketch.optim.views`)
-> (loop: a random circular shift, so the seam from the last frame back to the first is judged like
any other transition; every view by the same shift) -> (augment: a random warp, one per view) ->
the loss -> backward -> the pass's Adam step. The field's gradients are zeroed before each pass
(the reference code never zeroes its global
optimiser, so its global gradients pile up forever).

A NaN or inf in a loss or a gradient stops the run with :class:`~livesketch.errors.AnimationError`
naming the step; the last good checkpoint (:mod:`livesketch.optim.checkpoint`) is left untouched.

Reproducibility: on the CPU the same seed gives bit-identical results. On CUDA it gives the same
random draws (the prior's generator lives on the GPU), but not bit-identical results run to run:
the rasterizer's backward accumulates gradients with ``index_add_`` (atomic adds in an order that
varies) and cuDNN may pick different convolution algorithms (``cudnn.benchmark``); the last-bit
differences grow over a run's steps, so two CUDA runs agree in look, not in every coordinate.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from livesketch import checks
from livesketch.errors import AnimationError
from livesketch.field import DisplacementField, GroupedField
from livesketch.metrics.pictures import write_pictures
from livesketch.optim.augment import augment as augment_frames
from livesketch.optim.checkpoint import (
    CHECKPOINT,
    CHECKPOINT_VERSION,
    RUN_JSON,
    load_checkpoint,
    not_a_checkpoint,
    prepare_out_dir,
    save_checkpoint,
    writing,
)
from livesketch.optim.config import RunSettings
from livesketch.optim.passes import Pass
from livesketch.optim.schedule import lr_multiplier
from livesketch.optim.timing import StepClock

if TYPE_CHECKING:
    from livesketch.sketch import Sketch


#: steps of this session whose median time the time left is reckoned from
RECENT_STEPS = 20


@dataclass
class Progress:
    """What the progress callback receives every ``preview_every`` steps.

    ``animation`` (the frames so far as a livesketch.Animation) is built on first access only, so
    a callback that just moves a progress bar costs nothing.

    ``step_s`` is the median wall time of this session's last ``RECENT_STEPS`` steps (a median,
    so the first step's one-off set-up and a passing stall do not set the pace), ``measured`` how
    many steps this session has timed, and ``eta_s = step_s x (total - step)``, the time left at
    this run's own pace. Every pass of a step is inside its time, so a recipe of two passes is
    reckoned at its own cost.
    """

    step: int
    total: int
    loss: float
    eta_s: float
    build: Callable[[], Any] = field(repr=False)
    step_s: float | None = None
    measured: int = 0
    _animation: Any = field(default=None, init=False, repr=False)

    @property
    def animation(self) -> Any:
        """The current animation (built once, on first access)."""
        if self._animation is None:
            self._animation = self.build()
        return self._animation


class Run:
    """The state of one optimisation run: field, optimisers, generators, curves, checkpoint."""

    def __init__(
        self,
        sketch: Sketch,
        field_: torch.nn.Module,
        passes: list[Pass],
        settings: RunSettings,
        fingerprint: dict,
        info: dict,
        generators: dict[str, torch.Generator],
        out: Path | None,
        clock: StepClock | None = None,
        render: Callable[[torch.Tensor], torch.Tensor] | None = None,
    ) -> None:
        from livesketch.raster import Rasterizer

        self.sketch, self.field, self.passes, self.settings = sketch, field_, passes, settings
        self.fingerprint, self.info, self.generators = fingerprint, info, generators
        self.device = settings.resolved_device()
        self.clock = clock if clock is not None else StepClock(self.device, settings.profile)
        field_.to(self.device)
        self.rasterizer = render if render is not None else Rasterizer(sketch, size=settings.size)
        for p in passes:
            p.optimizer = torch.optim.Adam(
                [{"params": ps, "lr": lr, "base_lr": lr} for ps, lr in p.groups], betas=settings.betas, eps=settings.eps
            )
        self.ckpt = out / CHECKPOINT if out is not None else None
        self.losses: dict[str, list[float]] = {p.name: [] for p in passes}
        self.timings: dict[str, list[float]] = {}
        self.steps_done = 0
        self.last_good: int | None = None

    def restore(self) -> None:
        """Continue from the checkpoint (its settings must match this run's)."""
        state = load_checkpoint(self.ckpt, self.fingerprint)
        try:
            self.field.load_state_dict(state["field"])
            for p, opt_state in zip(self.passes, state["optimizers"], strict=True):
                p.optimizer.load_state_dict(opt_state)
            for name, gen_state in state["generators"].items():
                self.generators[name].set_state(gen_state)
            self.losses = {k: list(v) for k, v in state["losses"].items()}
            self.timings = {k: list(v) for k, v in state["timings"].items()}
        except (KeyError, TypeError, ValueError, RuntimeError, AttributeError):
            raise not_a_checkpoint(self.ckpt) from None
        self.steps_done = self.last_good = int(state["steps_done"])

    def checkpoint(self) -> None:
        """Write everything a resume needs (atomically); a no-op without an output folder."""
        if self.ckpt is None:
            return
        save_checkpoint(
            self.ckpt,
            {
                "version": CHECKPOINT_VERSION,
                "fingerprint": self.fingerprint,
                "steps_done": self.steps_done,
                "field": self.field.state_dict(),
                "optimizers": [p.optimizer.state_dict() for p in self.passes],
                "generators": {k: g.get_state() for k, g in self.generators.items()},
                "losses": self.losses,
                "timings": self.timings,
            },
        )
        self.last_good = self.steps_done

    def animation(self, cancelled: bool) -> Any:
        """The current frames as a livesketch.Animation with the run's info (copied, not shared)."""
        import livesketch

        with torch.no_grad():
            frames = self.field().detach().to("cpu", torch.float64).numpy()
            if isinstance(self.field, GroupedField):  # the groups that do not move stay exactly as drawn
                still = self.field.still.cpu().numpy()
                frames[:, still] = self.sketch.points[still]
            glob = _global_transforms(self.field)
            per_group = (
                {n: _global_transforms(f) for n, f in zip(self.field.names, self.field.fields)}
                if isinstance(self.field, GroupedField)
                else None
            )
        info = dict(self.info)
        if glob is not None:
            info["global_transforms"] = glob
        if per_group is not None:
            info["group_transforms"] = per_group
        if self.sketch.grouped:  # each group's motion on its own points, as livesketch eval reports it
            from livesketch.metrics.report import group_rows

            info["group_motion"] = group_rows(self.sketch, frames)
        info.update(
            steps_done=self.steps_done,
            cancelled=cancelled,
            loss={k: list(v) for k, v in self.losses.items()},
            timings_ms=_timing_summary(self.timings),
        )
        return livesketch.Animation(self.sketch, frames, fps=self.settings.fps, info=info)

    def _fail(self, step: int, what: str) -> AnimationError:
        kept = (
            f"the last good checkpoint (step {self.last_good}) is kept in {self.ckpt}"
            if self.last_good is not None
            else "no checkpoint was saved yet"
        )
        return AnimationError(
            f"step {step}: {what} is not finite (NaN or inf); {kept}; "
            "lower the learning rates (--motion) or try another --seed"
        )

    def step(self, step: int) -> float:
        """Run every pass of optimisation step ``step``; return the mean of its losses."""
        mult = lr_multiplier(step, self.settings.steps)
        clock = self.clock
        values = []
        t_step = time.perf_counter()
        for p in self.passes:
            for group in p.optimizer.param_groups:
                group["lr"] = group["base_lr"] * mult
            self.field.zero_grad(set_to_none=True)  # each pass sees only its own gradient
            with clock.part("field"):
                points = self.field()
            with clock.part("render"):
                frames = self.rasterizer(points)
            clips = frames.dim() == 5  # (views, F, 3, H, W): a scene's views
            if p.roll:
                shift = int(torch.randint(0, self.settings.frames, (1,), generator=self.generators["augment"]))
                frames = torch.roll(frames, shift, dims=1 if clips else 0)
            if p.augment:
                with clock.part("augment"):
                    if clips:
                        frames = torch.stack([augment_frames(f, self.generators["augment"]) for f in frames])
                    else:
                        frames = augment_frames(frames, self.generators["augment"])
            with clock.part(p.timing):
                loss = p.loss(frames, step)
                value = float(loss.detach())
            if not math.isfinite(value):
                raise self._fail(step + 1, f"the {p.name} loss")
            with clock.part("backward"):
                loss.backward()
            grads = [q.grad for g in p.optimizer.param_groups for q in g["params"] if q.grad is not None]
            if grads and not bool(torch.stack([torch.isfinite(g).all() for g in grads]).all()):
                raise self._fail(step + 1, f"the {p.name} gradient")
            with clock.part("optimiser"):
                p.optimizer.step()
            self.losses[p.name].append(value)
            values.append(value)
        times = clock.take()
        times["step"] = (time.perf_counter() - t_step) * 1000.0
        for k, v in times.items():
            self.timings.setdefault(k, []).append(round(v, 3))
        self.steps_done = step + 1
        return float(np.mean(values))


@dataclass
class Control:
    """How a run is driven from outside (``animate``'s and ``fit``'s keyword arguments).

    Attributes:
        callback: receives a :class:`Progress` every ``preview_every`` steps and at the end.
        cancel: when set, the loop stops at the next step and returns the animation so far
            (``info["cancelled"]``).
        out_dir: where checkpoint.pt goes during the run and the outputs at the end.
        resume: continue from ``out_dir/checkpoint.pt`` when it exists.
        pause_at: stop once that many steps are done, with the checkpoint written and no outputs
            (``info["paused"]``); resuming continues exactly as if it had never stopped (a run
            split over several GPU calls).
    """

    callback: Callable[[Progress], None] | None = None
    cancel: threading.Event | None = None
    out_dir: str | Path | None = None
    resume: bool = False
    pause_at: int | None = None

    def validate(self) -> None:
        """Raise AnimationError (one line) unless each field has its type (a string callback or a
        float pause would otherwise fail only mid-run)."""
        checks.function_or_none(self.callback, "callback", error=AnimationError)
        if self.cancel is not None and not callable(getattr(self.cancel, "is_set", None)):
            raise AnimationError(f"cancel must be a threading.Event or None, not {checks.shown(self.cancel)}")
        checks.optional_path(self.out_dir, "out_dir", error=AnimationError)
        checks.flag(self.resume, "resume", error=AnimationError)
        if self.pause_at is not None:
            checks.whole(self.pause_at, "pause_at", 0, error=AnimationError)


def run_passes(
    sketch: Sketch,
    field_: torch.nn.Module,
    passes: list[Pass],
    settings: RunSettings,
    *,
    fingerprint: dict,
    info: dict,
    generators: dict[str, torch.Generator],
    control: Control | None = None,
    clock: StepClock | None = None,
    render: Callable[[torch.Tensor], torch.Tensor] | None = None,
) -> Any:
    """The optimisation loop shared by animate and fit; returns the Animation.

    ``render`` draws the field's points for the losses (default: the whole sketch at
    ``settings.size``; a scene's :class:`livesketch.optim.views.SceneViews` gives its views).

    ``generators["augment"]`` (CPU) draws warps and loop shifts; every generator's state is saved
    in checkpoints so a resumed run replays exactly. ``info`` is extended and becomes
    ``animation.info`` (and run.json when there is an output folder). ``clock`` times the parts of
    each step (one the prior also times its own parts with; a new one when None).
    """
    control = control or Control()
    out = Path(control.out_dir) if control.out_dir is not None else None
    if out is not None:
        prepare_out_dir(out)
    run = Run(sketch, field_, passes, settings, fingerprint, info, generators, out, clock, render)
    if control.resume and run.ckpt is not None and run.ckpt.exists():
        run.restore()
    start = run.steps_done
    info.update(resumed_from=start or None)
    t_session = time.perf_counter()
    timed_before = len(run.timings.get("step", []))  # a resumed run's earlier sessions ran at another pace
    cancelled = False
    pause_at = control.pause_at
    end = settings.steps if pause_at is None else min(settings.steps, max(pause_at, start))
    for step in range(start, end):
        if control.cancel is not None and control.cancel.is_set():
            cancelled = True
            break
        loss = run.step(step)
        done = run.steps_done
        if done % settings.checkpoint_every == 0 and done < settings.steps:
            run.checkpoint()
        if control.callback is not None and (done % settings.preview_every == 0 or done == settings.steps):
            session = run.timings["step"][timed_before:]
            step_s = float(np.median(session[-RECENT_STEPS:])) / 1000.0
            control.callback(
                Progress(
                    done,
                    settings.steps,
                    loss,
                    step_s * (settings.steps - done),
                    lambda: run.animation(False),
                    step_s=step_s,
                    measured=len(session),
                )
            )
    run.checkpoint()
    result = run.animation(cancelled)
    result.info["wall_s"] = round(time.perf_counter() - t_session, 3)
    paused = not cancelled and run.steps_done < settings.steps
    if paused:
        result.info["paused"] = True
    if out is not None and not paused:
        with writing(out):
            result.save(out)
            (out / RUN_JSON).write_text(json.dumps(result.info, indent=1, default=str) + "\n", encoding="utf-8")
            write_pictures(result, out)  # motion.svg and onion.svg
    return result


def _global_transforms(field_: torch.nn.Module) -> dict[str, list] | None:
    """Per-frame translation (px), rotation (rad), scale and shear of a field's global path."""
    if not isinstance(field_, DisplacementField) or field_.heads is None:
        return None
    t = field_.transforms()
    return {
        k: np.round(t[k].detach().cpu().double().numpy(), 6).tolist()
        for k in ("translation", "rotation", "scale", "shear")
    }


def _timing_summary(timings: dict[str, list[float]]) -> dict[str, Any]:
    """Mean milliseconds per step of each part, and the per-step totals."""
    mean = {k: round(float(np.mean(v)), 3) for k, v in timings.items() if v}
    return {"mean_per_step": mean, "per_step": list(timings.get("step", []))}
