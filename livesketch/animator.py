"""The animator: optimise a displacement field so the rendered video satisfies a loss.

One loop serves both commands. ``animate`` drives it with score distillation from a text-to-video
prior; ``fit`` (livesketch.fitting) with an image loss against a reference video. Each step runs one or
more *passes*: render every frame -> (loop: circular shift) -> (augment) -> loss -> backward -> one
optimiser step. Gradients of the whole field are zeroed before each pass (the reference code never
zeroes its global optimiser, so its global gradients pile up forever).

SDS passes come from the run's recipe (:mod:`livesketch.recipes`). The paper's: pass A scores with
guidance 30 and steps the local optimiser (shared + local parameters), pass B with guidance 40
steps the global optimiser (shared + global parameters); each draws its own augmentation, timestep
and noise. ``fast`` makes one joint pass per step that steps every parameter. With a path switched
off its pass is skipped; the "no network" ablation has one pass over the free offsets.

Learning rates (documented choice). The paper's text gives local 1e-4 / global 5e-3, the authors'
code local 5e-3 / global 1e-4, and the supplement recommends a local rate in [1e-3, 5e-3] as the
motion-versus-fidelity compromise (higher = more motion, less fidelity). The text's pair looks
swapped (its local rate is below the supplement's range), so the local rate follows the code and the
supplement: the ``motion`` knob in [0, 1] maps log-linearly onto exactly that range,
``lr_local = 1e-3 * 5 ** motion`` (0 -> 1e-3, 0.5 -> 2.2e-3 (default), 1 -> 5e-3 = the code's).
The global rate is 1e-3: the code's 1e-4 relied on its random initialisation already moving the
sketch by up to ~9 px, while this field starts at exactly the identity. Measured with the tests'
point-mass prior pulling steadily towards a 40 px translation (global path only, 1000 steps): at
1e-4 the sketch had moved 4.8 px at the end; at 1e-3 it moved 16.5 px by step 250 and reached the
40 px by step 750. The text's 5e-3 would let noisy SDS gradients throw the sketch around.
Both rates follow :func:`livesketch.schedule.lr_multiplier`. Adam with betas (0.9, 0.9), eps 1e-6.

Loop option: the field's frame encoding becomes periodic and every pass shows the prior the video
circularly shifted by a random number of frames, so the seam from the last frame back to the first
(where the exporter repeats frame 0) is judged like any other transition.

Robustness: a checkpoint (``checkpoint.pt``: field, optimisers, random generators, losses) is
written atomically every ``checkpoint_every`` steps, at the end and on cancel; ``resume`` continues
from it and gives exactly the uninterrupted result (``steps`` may be raised on resume; the
schedule then follows the new total). A NaN or inf in a loss or a gradient stops the
run with :class:`~livesketch.errors.AnimationError` naming the step; the last good checkpoint is
left untouched.

Reproducibility: on the CPU the same seed gives bit-identical results. On CUDA it gives the same
random draws (the prior's generator lives on the GPU), but not bit-identical results run to run:
the rasterizer's backward accumulates gradients with ``index_add_`` (atomic adds in an order that
varies) and cuDNN may pick different convolution algorithms (``cudnn.benchmark``); the last-bit
differences grow over a run's steps, so two CUDA runs agree in look, not in every coordinate.

Timings: with ``profile`` set, every part of a step (field, render, augment, prior, encode,
backward, optimiser) is timed with a device synchronisation around it; otherwise only whole steps
are, and the GPU runs ahead freely.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import platform
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from livesketch.augment import augment as augment_frames
from livesketch.devices import resolve_device
from livesketch.errors import AnimationError
from livesketch.limits import LIMITS
from livesketch.field import ANCHORS, DIRECT_LR_SCALE, DirectField, DisplacementField, GlobalWeights, count_parameters
from livesketch.pictures import write_pictures
from livesketch.recipes import get_recipe
from livesketch.schedule import lr_multiplier

if TYPE_CHECKING:
    from livesketch.prior.base import Prior
    from livesketch.sketch import Sketch

CHECKPOINT = "checkpoint.pt"
RUN_JSON = "run.json"
_CHECKPOINT_VERSION = 1
#: the supplement's recommended range of local learning rates, spanned by motion 0 .. 1
MOTION_LR_RANGE = (1e-3, 5e-3)


@dataclass
class RunSettings:
    """Settings shared by ``animate`` and ``fit``.

    Attributes:
        steps: optimisation steps.
        frames: frames F of the animation.
        fps: playback rate of the outputs.
        size: render size (pixels) the loss sees.
        seed: seeds the field's initialisation, the augmentations and the prior's noise.
        lr_local: base learning rate of the shared + local parameters.
        lr_global: base learning rate of the global parameters.
        translation, rotation, scale, shear: weights of the global transform's parts.
        local, global_path: keep the local / global path of the field (ablations).
        net: False optimises every frame's points directly (the "no network" ablation).
        loop: make the motion loop seamlessly (periodic frame encoding; SDS also sees the seam).
        mean_free: with both paths, local offsets keep each frame's centroid (translation is global).
        uniform_scale: one global scale factor for x and y (with ``shear`` 0 the global path is
            a similarity: it moves, turns and scales the drawing but cannot squash or slant it).
        anchor: where the clip keeps the drawing as drawn: ``none`` (nowhere: every frame may
            drift, the paper's field), ``first`` (frame 0 is the drawing) or ``mean`` (the clip's
            mean pose and mean local offsets are the drawing's; see :mod:`livesketch.field`).
        split_encoding: frame and point codes on distinct channels of the field's token encoding.
        preview_every: call the progress callback every this many steps (and at the end); its
            ``animation`` is built only when the callback reads it.
        checkpoint_every: write ``checkpoint.pt`` every this many steps (needs ``out_dir``).
        device: ``"auto"`` (CUDA when available), ``"cpu"``, ``"cuda"`` or ``"cuda:N"``.
        profile: time every part of every step (synchronising the GPU around each part).
        betas, eps: Adam's.
    """

    steps: int = 1000
    frames: int = 24
    fps: float = 8.0
    size: int = 256
    seed: int = 1000
    lr_local: float | None = None
    lr_global: float = 1e-3
    translation: float = 1.0
    rotation: float = 0.01
    scale: float = 0.05
    shear: float = 0.1
    local: bool = True
    global_path: bool = True
    net: bool = True
    loop: bool = False
    mean_free: bool = True
    uniform_scale: bool = False
    anchor: str = "none"
    split_encoding: bool = True
    preview_every: int = 10
    checkpoint_every: int = 100
    device: str = "auto"
    profile: bool = False
    betas: tuple[float, float] = (0.9, 0.9)
    eps: float = 1e-6

    def validate(self) -> None:
        """Raise AnimationError (one line) on settings that cannot run."""
        if self.steps < 1 or self.frames < 1 or self.size < 8:
            raise AnimationError("steps and frames must be at least 1 and size at least 8; pass sensible values")
        for name in ("steps", "frames", "size"):
            if getattr(self, name) > getattr(LIMITS, name):
                raise AnimationError(f"{name} must be at most {getattr(LIMITS, name)}, not {getattr(self, name)}; pass a smaller value")
        if not 0 <= self.seed <= LIMITS.seed:
            raise AnimationError(f"the seed must be a whole number from 0 to {LIMITS.seed}; pass another seed")
        if not (math.isfinite(self.fps) and self.fps > 0):
            raise AnimationError(f"fps must be a positive number, not {self.fps}")
        if self.preview_every < 1 or self.checkpoint_every < 1:
            raise AnimationError("preview_every and checkpoint_every must be at least 1")
        resolve_device(self.device, AnimationError)
        if not self.net and not (self.local and self.global_path):
            raise AnimationError("--no-net replaces both paths; do not combine it with --no-local or --no-global")
        if not (self.local or self.global_path):
            raise AnimationError("--no-local and --no-global together leave nothing to optimise; drop one of them")
        if self.anchor not in ANCHORS:
            raise AnimationError(f"unknown anchor {self.anchor!r}; choose one of {', '.join(ANCHORS)}")
        for name in ("translation", "rotation", "scale", "shear", "lr_global"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise AnimationError(f"{name} must be a finite number >= 0, not {value}")

    def resolved_device(self) -> torch.device:
        """The torch device this run uses."""
        return resolve_device(self.device, AnimationError)

    def weights(self) -> GlobalWeights:
        """The global transform's part weights."""
        return GlobalWeights(self.translation, self.rotation, self.scale, self.shear)


@dataclass
class AnimateConfig(RunSettings):
    """Settings of :func:`animate` (text prompt + video prior). See RunSettings for the rest.

    Attributes:
        steps: optimisation steps; None: the recipe's.
        recipe: ``paper`` or ``fast`` (:mod:`livesketch.recipes`): passes per step and steps.
        motion: motion vs fidelity in [0, 1], mapped to ``lr_local = 1e-3 * 5 ** motion`` (the
            supplement's range; 1.0 is the authors' code's 5e-3). Ignored when ``lr_local`` is set.
        guidance_local, guidance_global: classifier-free guidance of the local and global passes
            (``fast``'s joint pass uses ``guidance_local``).
        augment: score randomly warped renderings (the paper's); off only for tests and studies.
        encoder: when animate loads the prior: ``vae`` (the checkpoint's), ``taesd`` or the Hub id /
            folder of a diffusers AutoencoderTiny.
        checkpointing: when animate loads the prior: recompute the encoder in the backward pass
            ``on``, ``off`` or ``auto`` (only when its activations would not fit in free memory).
        dtype: when animate loads the prior: ``auto`` (float16 on CUDA, float32 on CPU),
            ``float16``, ``bfloat16`` (GPUs that have it) or ``float32``.
    """

    steps: int | None = None
    recipe: str = "paper"
    motion: float = 0.5
    guidance_local: float = 30.0
    guidance_global: float = 40.0
    augment: bool = True
    encoder: str = "vae"
    checkpointing: str = "auto"
    dtype: str = "auto"

    def __post_init__(self) -> None:
        if self.steps is None:
            self.steps = get_recipe(self.recipe).steps

    @classmethod
    def for_prior(cls, prior: Any, **overrides: Any) -> "AnimateConfig":
        """The settings ``prior`` (a name, folder or loaded prior) recommends next to its weights
        (``livesketch.json``; the toy prior's), under ``overrides``; the class defaults otherwise.
        """
        from livesketch.prior.recommended import recommended

        base = recommended(prior if prior is not None else _default_prior())["animate"]
        return cls(**{**base, **overrides})

    def local_lr(self) -> float:
        """The base local learning rate: ``lr_local`` if set, else the motion knob's."""
        if self.lr_local is not None:
            return float(self.lr_local)
        lo, hi = MOTION_LR_RANGE
        return lo * (hi / lo) ** self.motion

    def validate(self) -> None:
        """Raise AnimationError (one line) on settings that cannot run."""
        super().validate()
        get_recipe(self.recipe)
        if self.checkpointing not in ("auto", "on", "off"):
            raise AnimationError(f"checkpointing must be auto, on or off, not {self.checkpointing!r}")
        if not 0.0 <= self.motion <= 1.0:
            raise AnimationError(f"motion must be between 0 and 1, not {self.motion}")
        if self.lr_local is not None and not (math.isfinite(self.lr_local) and self.lr_local > 0):
            raise AnimationError(f"lr_local must be a positive number, not {self.lr_local}")


@dataclass
class Progress:
    """What the progress callback receives every ``preview_every`` steps.

    ``animation`` (the frames so far as a livesketch.Animation) is built on first access only, so
    a callback that just moves a progress bar costs nothing.
    """

    step: int
    total: int
    loss: float
    eta_s: float
    build: Callable[[], Any] = field(repr=False)
    _animation: Any = field(default=None, init=False, repr=False)

    @property
    def animation(self) -> Any:
        """The current animation (built once, on first access)."""
        if self._animation is None:
            self._animation = self.build()
        return self._animation


#: (frames (F, 3, H, W), step index) -> scalar loss
LossFn = Callable[[torch.Tensor, int], torch.Tensor]


@dataclass
class Pass:
    """One render -> loss -> backward -> optimiser step within a step.

    Attributes:
        name: label of its losses in the loss curve (``local``, ``global``, ``image``).
        groups: Adam parameter groups as (parameters, base learning rate).
        loss: (frames (F, 3, H, W), step index) -> scalar loss.
        augment: warp the frames before the loss.
        roll: circularly shift the frames by a random amount before the loss (loop seams).
        timing: label of the loss's time in the timings (``prior`` or ``loss``).
        split: returns (and resets) milliseconds spent in named parts of the loss (``encode``);
            they are reported on their own and taken out of ``timing``.
    """

    name: str
    groups: list[tuple[list[torch.nn.Parameter], float]]
    loss: LossFn
    augment: bool = False
    roll: bool = False
    timing: str = "loss"
    split: Callable[[], dict[str, float]] | None = None
    optimizer: torch.optim.Optimizer | None = field(default=None, repr=False)


def build_field(sketch: "Sketch", settings: RunSettings) -> torch.nn.Module:
    """The field for these settings, initialised from ``settings.seed`` (the same on every device)."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(settings.seed)
        if not settings.net:
            return DirectField(sketch.points, sketch.centre(), sketch.canvas, settings.frames)
        return DisplacementField(
            sketch.points,
            sketch.centre(),
            sketch.canvas,
            settings.frames,
            local=settings.local,
            global_=settings.global_path,
            weights=settings.weights(),
            loop=settings.loop,
            mean_free=settings.mean_free,
            uniform_scale=settings.uniform_scale,
            anchor=settings.anchor,
            split_encoding=settings.split_encoding,
        )


def field_groups(field_: torch.nn.Module, lr_local: float, lr_global: float) -> dict[str, list[tuple[list, float]]]:
    """Adam groups as (parameters, base lr): ``local`` and ``global`` for the two SDS optimisers
    (empty where that path is off; the shared parameters join both) and ``joint`` for one
    optimiser over everything (fit). The "no network" offsets get ``lr_local * DIRECT_LR_SCALE``.
    """
    g = field_.parameter_groups()
    local_lr = lr_local * (DIRECT_LR_SCALE if isinstance(field_, DirectField) else 1.0)
    return {
        "local": [(g["shared"] + g["local"], local_lr)] if g["local"] else [],
        "global": [(g["shared"] + g["global"], lr_global)] if g["global"] else [],
        "joint": [(ps, lr) for ps, lr in ((g["shared"] + g["local"], local_lr), (g["global"], lr_global)) if ps],
    }


def package_versions() -> dict[str, str]:
    """Versions of what shapes a run's result, for run.json."""
    import importlib.metadata as md

    versions = {"python": platform.python_version(), "platform": platform.platform()}
    for name in ("livesketch", "torch", "numpy", "diffusers", "transformers"):
        try:
            versions[name] = md.version(name)
        except md.PackageNotFoundError:
            versions[name] = "not installed"
    versions["cuda"] = torch.version.cuda or "none"
    return versions


def sketch_digest(sketch: "Sketch") -> str:
    """A short hash of the sketch's geometry and structure (checkpoints must match it)."""
    h = hashlib.sha256()
    for arr in (sketch.points, sketch.offsets, sketch.closed, sketch.widths):
        h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()[:16]


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


@contextlib.contextmanager
def _writing(folder: Path):
    """Turn a failed write into one line (disk full, read-only, a file where a folder should be)."""
    try:
        yield
    except OSError as exc:
        why = os.strerror(exc.errno) if exc.errno else type(exc).__name__
        raise AnimationError(f"cannot write into {folder} ({why}); free some space or choose another output folder") from None


def prepare_out_dir(out: Path) -> None:
    """Create the output folder (and its parents), or say in one line why it cannot be."""
    with _writing(out):
        out.mkdir(parents=True, exist_ok=True)


def _save_checkpoint(path: Path, state: dict) -> None:
    # Atomic: a crash mid-write must never replace the last good checkpoint with a broken one,
    # and a failed write (a full disk) leaves no partial file behind.
    tmp = path.with_name(path.name + ".tmp")
    with _writing(path.parent):
        try:
            torch.save(state, tmp)
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)


#: what a checkpoint holds; anything else was not written by livesketch
_CHECKPOINT_KEYS = frozenset(("version", "fingerprint", "steps_done", "field", "optimizers", "generators", "losses", "timings"))


def _not_a_checkpoint(path: Path) -> AnimationError:
    return AnimationError(f"{path.name} is not a livesketch checkpoint; delete it or drop --resume")


def _load_checkpoint(path: Path, fingerprint: dict) -> dict:
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # any unreadable file is the same problem for the user
        raise AnimationError(f"cannot read {path} ({type(exc).__name__}); delete it or rerun without --resume") from None
    if not isinstance(state, dict) or not _CHECKPOINT_KEYS <= set(state):
        raise _not_a_checkpoint(path)
    steps = state["steps_done"]
    if not isinstance(steps, int) or isinstance(steps, bool) or not 0 <= steps <= LIMITS.steps or not isinstance(state["fingerprint"], dict):
        raise _not_a_checkpoint(path)
    if state.get("version") != _CHECKPOINT_VERSION:
        raise AnimationError(f"{path} is from another livesketch version; rerun without --resume")
    saved = state.get("fingerprint", {})
    differ = sorted(k for k in set(saved) | set(fingerprint) if saved.get(k) != fingerprint.get(k))
    if differ:
        raise AnimationError(
            f"{path} was made with different settings ({', '.join(differ)}); rerun with the same settings or without --resume"
        )
    return state


class _Run:
    """The state of one optimisation run: field, optimisers, generators, curves, checkpoint."""

    def __init__(self, sketch: "Sketch", field_: torch.nn.Module, passes: list[Pass], settings: RunSettings,
                 fingerprint: dict, info: dict, generators: dict[str, torch.Generator], out: Path | None) -> None:
        from livesketch.raster import Rasterizer

        self.sketch, self.field, self.passes, self.settings = sketch, field_, passes, settings
        self.fingerprint, self.info, self.generators = fingerprint, info, generators
        self.device = settings.resolved_device()
        field_.to(self.device)
        self.rasterizer = Rasterizer(sketch, size=settings.size)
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
        state = _load_checkpoint(self.ckpt, self.fingerprint)
        try:
            self.field.load_state_dict(state["field"])
            for p, opt_state in zip(self.passes, state["optimizers"], strict=True):
                p.optimizer.load_state_dict(opt_state)
            for name, gen_state in state["generators"].items():
                self.generators[name].set_state(gen_state)
            self.losses = {k: list(v) for k, v in state["losses"].items()}
            self.timings = {k: list(v) for k, v in state["timings"].items()}
        except (KeyError, TypeError, ValueError, RuntimeError, AttributeError):
            raise _not_a_checkpoint(self.ckpt) from None
        self.steps_done = self.last_good = int(state["steps_done"])

    def checkpoint(self) -> None:
        """Write everything a resume needs (atomically); a no-op without an output folder."""
        if self.ckpt is None:
            return
        _save_checkpoint(
            self.ckpt,
            {
                "version": _CHECKPOINT_VERSION,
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
            glob = _global_transforms(self.field)
        info = dict(self.info)
        if glob is not None:
            info["global_transforms"] = glob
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
            f"step {step}: {what} is not finite (NaN or inf); {kept}; lower the learning rates (--motion) or try another --seed"
        )

    def step(self, step: int) -> float:
        """Run every pass of optimisation step ``step``; return the mean of its losses."""
        mult = lr_multiplier(step, self.settings.steps)
        times: dict[str, float] = {}
        values = []

        def tick(label: str, t0: float) -> float:
            if not self.settings.profile:
                return t0
            _sync(self.device)
            now = time.perf_counter()
            times[label] = times.get(label, 0.0) + (now - t0) * 1000.0
            return now

        t_step = time.perf_counter()
        for p in self.passes:
            for group in p.optimizer.param_groups:
                group["lr"] = group["base_lr"] * mult
            self.field.zero_grad(set_to_none=True)  # each pass sees only its own gradient
            t0 = time.perf_counter()
            points = self.field()
            t0 = tick("field", t0)
            frames = self.rasterizer(points)
            t0 = tick("render", t0)
            if p.roll:
                shift = int(torch.randint(0, self.settings.frames, (1,), generator=self.generators["augment"]))
                frames = torch.roll(frames, shift, dims=0)
            if p.augment:
                frames = augment_frames(frames, self.generators["augment"])
                t0 = tick("augment", t0)
            loss = p.loss(frames, step)
            value = float(loss.detach())
            t0 = tick(p.timing, t0)
            for label, ms in (p.split() if p.split is not None and self.settings.profile else {}).items():
                times[label] = times.get(label, 0.0) + ms
                times[p.timing] -= ms
            if not math.isfinite(value):
                raise self._fail(step + 1, f"the {p.name} loss")
            loss.backward()
            t0 = tick("backward", t0)
            grads = [q.grad for g in p.optimizer.param_groups for q in g["params"] if q.grad is not None]
            if grads and not bool(torch.stack([torch.isfinite(g).all() for g in grads]).all()):
                raise self._fail(step + 1, f"the {p.name} gradient")
            p.optimizer.step()
            tick("optimiser", t0)
            self.losses[p.name].append(value)
            values.append(value)
        times["step"] = (time.perf_counter() - t_step) * 1000.0
        for k, v in times.items():
            self.timings.setdefault(k, []).append(round(v, 3))
        self.steps_done = step + 1
        return float(np.mean(values))


def run_passes(
    sketch: "Sketch",
    field_: torch.nn.Module,
    passes: list[Pass],
    settings: RunSettings,
    *,
    fingerprint: dict,
    info: dict,
    callback: Callable[[Progress], None] | None = None,
    cancel: threading.Event | None = None,
    out_dir: str | Path | None = None,
    resume: bool = False,
    pause_at: int | None = None,
    generators: dict[str, torch.Generator],
) -> Any:
    """The optimisation loop shared by animate and fit; returns the Animation.

    ``generators["augment"]`` (CPU) draws warps and loop shifts; every generator's state is saved
    in checkpoints so a resumed run replays exactly. ``info`` is extended and becomes
    ``animation.info`` (and run.json when ``out_dir`` is given). ``pause_at``: stop once that many
    steps are done, with the checkpoint written and no outputs (``info["paused"]``); resuming it
    continues exactly as if it had never stopped (a run split over several GPU calls).
    """
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        prepare_out_dir(out)
    run = _Run(sketch, field_, passes, settings, fingerprint, info, generators, out)
    if resume and run.ckpt is not None and run.ckpt.exists():
        run.restore()
    start = run.steps_done
    info.update(resumed_from=start or None)
    t_session = time.perf_counter()
    cancelled = False
    end = settings.steps if pause_at is None else min(settings.steps, max(pause_at, start))
    for step in range(start, end):
        if cancel is not None and cancel.is_set():
            cancelled = True
            break
        loss = run.step(step)
        done = run.steps_done
        if done % settings.checkpoint_every == 0 and done < settings.steps:
            run.checkpoint()
        if callback is not None and (done % settings.preview_every == 0 or done == settings.steps):
            rate = (time.perf_counter() - t_session) / (done - start)
            callback(Progress(done, settings.steps, loss, rate * (settings.steps - done), lambda: run.animation(False)))
    run.checkpoint()
    result = run.animation(cancelled)
    result.info["wall_s"] = round(time.perf_counter() - t_session, 3)
    paused = not cancelled and run.steps_done < settings.steps
    if paused:
        result.info["paused"] = True
    if out is not None and not paused:
        with _writing(out):
            result.save(out)
            (out / RUN_JSON).write_text(json.dumps(result.info, indent=1, default=str) + "\n", encoding="utf-8")
            write_pictures(result, out)  # motion.svg and onion.svg
    return result


def _global_transforms(field_: torch.nn.Module) -> dict[str, list] | None:
    """Per-frame translation (px), rotation (rad), scale and shear of a field's global path."""
    if not isinstance(field_, DisplacementField) or field_.heads is None:
        return None
    t = field_.transforms()
    return {k: np.round(t[k].detach().cpu().double().numpy(), 6).tolist() for k in ("translation", "rotation", "scale", "shear")}


def _timing_summary(timings: dict[str, list[float]]) -> dict[str, Any]:
    """Mean milliseconds per step of each part, and the per-step totals."""
    mean = {k: round(float(np.mean(v)), 3) for k, v in timings.items() if v}
    return {"mean_per_step": mean, "per_step": list(timings.get("step", []))}


class _EncodeClock:
    """Times a prior's ``encode_frames`` (when it has one), so run.json splits the VAE encode from
    the UNet inside ``sds_loss``. It shadows the method with an instance attribute for the run only,
    and only when ``enabled`` (profiled runs: it synchronises the device after every encode).
    """

    def __init__(self, prior: Any, device: torch.device, enabled: bool = True) -> None:
        self.prior = prior
        self.device = device
        self.enabled = enabled
        self.ms = 0.0
        self.own = "encode_frames" in getattr(prior, "__dict__", {})
        self.original = getattr(prior, "encode_frames", None)
        self.active = False

    def __enter__(self) -> "_EncodeClock":
        if self.enabled and callable(self.original):

            def timed(*args: Any, **kwargs: Any) -> Any:
                t0 = time.perf_counter()
                out = self.original(*args, **kwargs)
                _sync(self.device)
                self.ms += (time.perf_counter() - t0) * 1000.0
                return out

            try:
                self.prior.encode_frames = timed
                self.active = True
            except AttributeError:  # a prior that forbids new attributes is simply not split
                pass
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.active:
            if self.own:
                self.prior.encode_frames = self.original
            else:
                del self.prior.encode_frames

    def take(self) -> dict[str, float]:
        """Milliseconds spent encoding since the last call."""
        ms, self.ms = self.ms, 0.0
        return {"encode": ms} if self.active else {}


def _load_sketch(sketch: "Sketch | str | Path") -> "Sketch":
    import livesketch

    if isinstance(sketch, livesketch.Sketch):
        return sketch
    return livesketch.load_svg(sketch)


def base_info(kind: str, sketch: "Sketch", settings: RunSettings, field_: torch.nn.Module) -> dict:
    """The run description common to animate and fit (the start of run.json)."""
    device = settings.resolved_device()
    return {
        "kind": kind,
        "seed": settings.seed,
        "device": str(device),
        "config": asdict(settings),
        "sketch": {"strokes": sketch.num_strokes, "points": sketch.num_points, "digest": sketch_digest(sketch)},
        "field": {"type": type(field_).__name__, "parameters": count_parameters(field_)},
        "versions": package_versions(),
    }


def _fingerprint(kind: str, sketch: "Sketch", settings: RunSettings, extra: dict) -> dict:
    # Everything that changes the optimisation; steps may grow on resume (the schedule follows).
    cfg = asdict(settings)
    for key in ("steps", "preview_every", "checkpoint_every"):
        cfg.pop(key)
    cfg["device"] = str(settings.resolved_device())
    cfg["betas"] = list(cfg["betas"])
    return {"kind": kind, "sketch": sketch_digest(sketch), **{f"config.{k}": v for k, v in cfg.items()}, **extra}


def animate(
    sketch: "Sketch | str | Path",
    prompt: str,
    *,
    prior: "Prior | str | None" = None,
    config: AnimateConfig | None = None,
    callback: Callable[[Progress], None] | None = None,
    cancel: threading.Event | None = None,
    out_dir: str | Path | None = None,
    resume: bool = False,
    pause_at: int | None = None,
) -> Any:
    """Animate a sketch from a text prompt by score distillation; returns a livesketch.Animation.

    Args:
        sketch: a Sketch, or an SVG path/text for :func:`livesketch.load_svg`.
        prompt: what should happen.
        prior: a :class:`~livesketch.prior.base.Prior`, or a model id / local folder for
            :func:`livesketch.prior.load_prior` (default ``$LIVESKETCH_PRIOR`` or ModelScope 1.7B).
        config: the settings (default: what the prior recommends, ``AnimateConfig.for_prior``).
        callback: receives a :class:`Progress` every ``config.preview_every`` steps.
        cancel: when set, the loop stops at the next step and returns the animation so far
            (``info["cancelled"] = True``).
        out_dir: where checkpoint.pt goes during the run and, at the end, animation.svg,
            animation.json (Lottie), frames/, animation.gif, animation.mp4, run.json, motion.svg
            and onion.svg.
        resume: continue from ``out_dir/checkpoint.pt`` when it exists.
        pause_at: stop once this many steps are done (checkpoint written, no outputs,
            ``info["paused"]``); a resume then continues exactly where it stopped.
    """
    config = config or AnimateConfig.for_prior(prior)
    config.validate()
    if not prompt or not prompt.strip():
        raise AnimationError("the prompt is empty; describe the motion, e.g. --prompt 'The cat is playing.'")
    sketch = _load_sketch(sketch)
    device = config.resolved_device()
    recipe = get_recipe(config.recipe)
    if prior is None or isinstance(prior, (str, Path)):
        from livesketch.prior import load_prior

        name = str(prior) if prior is not None else _default_prior()
        prior = load_prior(
            name,
            device=str(device),
            num_frames=config.frames,
            dtype=config.dtype,
            chunk_size=recipe.encoder_chunk,
            encoder=config.encoder,
            checkpointing=config.checkpointing,
        )
    embedding = prior.encode_prompt(prompt)
    field_ = build_field(sketch, config)
    # The prior's noise is drawn where the prior computes (a CUDA generator cannot fill CPU
    # tensors); priors that do not say where they live get the run's device.
    prior_device = torch.device(getattr(prior, "device", device))
    generators = {
        "augment": torch.Generator().manual_seed(config.seed + 1),
        "prior": torch.Generator(device=prior_device).manual_seed(config.seed + 2),
    }

    def sds(guidance: float) -> LossFn:
        return lambda frames, step: prior.sds_loss(frames, embedding, guidance, generator=generators["prior"])

    groups = field_groups(field_, config.local_lr(), config.lr_global)
    guidance = {"local": config.guidance_local, "global": config.guidance_global}
    clock = _EncodeClock(prior, prior_device, enabled=config.profile)
    passes = [
        Pass(plan.name, groups[plan.name], sds(guidance[plan.guidance]), augment=config.augment, roll=config.loop, timing="prior", split=clock.take)
        for plan in recipe.passes
        if groups[plan.name]
    ]
    info = base_info("animate", sketch, config, field_)
    info.update(prompt=prompt, prior=prior.name, lr_local=config.local_lr(), lr_global=config.lr_global)
    read = getattr(embedding, "read", None)
    if read is not None and read.cut:  # a prompt past the encoder's 77 tokens runs on what it reads
        info.update(prompt_used=read.used, prompt_notice=read.notice())
    # the prior generator's device is part of its saved state: a resume must draw on the same one
    extra = {"prompt": prompt, "prior": prior.name, "prior_device": str(prior_device)}
    fingerprint = _fingerprint("animate", sketch, config, extra)
    with clock:
        return run_passes(
            sketch,
            field_,
            passes,
            config,
            fingerprint=fingerprint,
            info=info,
            callback=callback,
            cancel=cancel,
            out_dir=out_dir,
            resume=resume,
            pause_at=pause_at,
            generators=generators,
        )


def _default_prior() -> str:
    from livesketch.prior import default_prior

    return default_prior()
