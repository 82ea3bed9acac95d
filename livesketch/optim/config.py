"""What a run is asked to do: the settings shared by ``animate`` and ``fit``, and animate's own.

Settings are data: defaults live here once (the global weights come from
:class:`livesketch.field.GlobalWeights`, the upper bounds from :mod:`livesketch.limits`), a prior's
recommended values override them (:meth:`AnimateConfig.for_prior`), and the CLI, the page and batch
jobs build these classes rather than restating the numbers.

Learning rates (documented choice). The paper's text gives local 1e-4 / global 5e-3, the authors'
code local 5e-3 / global 1e-4, and the supplement recommends a local rate in [1e-3, 5e-3] as the
motion-versus-fidelity compromise (higher = more motion, less fidelity). The text's pair looks
swapped (its local rate is below the supplement's range), so the local rate follows the code and the
supplement: the ``motion`` knob in [0, 1] maps log-linearly onto exactly that range,
``lr_local = 1e-3 * 5 ** motion`` (0 -> 1e-3, 0.5 -> 2.2e-3 (default), 1 -> 5e-3 = the code's).
The global rate is 1e-3: the code's 1e-4 relied on its random initialisation already moving the
sketch by several pixels, while this field starts at exactly the identity, and the text's 5e-3 lets
noisy SDS gradients throw the sketch around (docs/benchmarks.md has the measurement). Both rates
follow :func:`livesketch.optim.schedule.lr_multiplier`. Adam with betas (0.9, 0.9), eps 1e-6.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from livesketch import checks
from livesketch.defaults import ANCHORS, GlobalWeights
from livesketch.errors import AnimationError
from livesketch.limits import EXPORT_LIMITS, LIMITS
from livesketch.optim.recipes import get_recipe

if TYPE_CHECKING:
    import torch

#: the supplement's recommended range of local learning rates, spanned by motion 0 .. 1
MOTION_LR_RANGE = (1e-3, 5e-3)
#: the precisions a loaded prior runs in (``livesketch.prior.loading.DTYPES`` and ``auto``)
DTYPES = ("auto", "float16", "bfloat16", "float32")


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
        uniform_scale: one global scale factor for x and y (with ``shear`` 0 the global path is
            a similarity: it moves, turns and scales the drawing but cannot squash or slant it).
        anchor: where the clip keeps the drawing as drawn: ``none`` (nowhere: every frame may
            drift, the paper's field), ``first`` (frame 0 is the drawing) or ``mean`` (the clip's
            mean pose and mean local offsets are the drawing's; see :mod:`livesketch.field`).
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
    translation: float = GlobalWeights.translation
    rotation: float = GlobalWeights.rotation
    scale: float = GlobalWeights.scale
    shear: float = GlobalWeights.shear
    local: bool = True
    global_path: bool = True
    net: bool = True
    loop: bool = False
    uniform_scale: bool = False
    anchor: str = "none"
    preview_every: int = 10
    checkpoint_every: int = 100
    device: str = "auto"
    profile: bool = False
    betas: tuple[float, float] = (0.9, 0.9)
    eps: float = 1e-6

    def validate(self) -> None:
        """Raise AnimationError (one line) on settings that cannot run: a wrong type, NaN or
        infinity, a value out of range (:mod:`livesketch.limits`), before anything is loaded."""
        self._check_counts()
        self._check_rates()
        for name in ("local", "global_path", "net", "loop", "uniform_scale", "profile"):
            checks.flag(getattr(self, name), name, error=AnimationError)
        from livesketch.devices import resolve_device

        resolve_device(self.device, AnimationError)
        if not self.net and not (self.local and self.global_path):
            raise AnimationError("--no-net replaces both paths; do not combine it with --no-local or --no-global")
        if not (self.local or self.global_path):
            raise AnimationError("--no-local and --no-global together leave nothing to optimise; drop one of them")
        if not isinstance(self.anchor, str) or self.anchor not in ANCHORS:
            raise AnimationError(f"unknown anchor {checks.shown(self.anchor)}; choose one of {', '.join(ANCHORS)}")

    def _check_counts(self) -> None:
        """Steps, frames, size, seed and the callback and checkpoint periods: whole numbers in range."""
        for name, least in (("steps", 1), ("frames", 1), ("size", 8)):
            checks.whole(getattr(self, name), name, least, getattr(LIMITS, name), error=AnimationError)
        if not (checks.is_whole(self.seed) and 0 <= self.seed <= LIMITS.seed):
            raise AnimationError(f"the seed must be a whole number from 0 to {LIMITS.seed}; pass another seed")
        for name in ("preview_every", "checkpoint_every"):
            checks.whole(getattr(self, name), name, 1, error=AnimationError)

    def _check_rates(self) -> None:
        """fps within what the GIF and MP4 play, learning rates, weights and Adam's constants finite
        and in range (2**70 or NaN would pass a run's first step and wreck it later)."""
        checks.number(
            self.fps,
            "fps",
            EXPORT_LIMITS.min_fps,
            EXPORT_LIMITS.max_fps,
            error=AnimationError,
            kind="a positive number",
        )
        if self.lr_local is not None:
            checks.number(self.lr_local, "lr_local", 0, LIMITS.learning_rate, error=AnimationError, above=True)
        checks.number(self.lr_global, "lr_global", 0, LIMITS.learning_rate, error=AnimationError)
        for name in ("translation", "rotation", "scale", "shear"):
            checks.number(getattr(self, name), name, 0, LIMITS.weight, error=AnimationError)
        betas = self.betas
        if not (isinstance(betas, (tuple, list)) and len(betas) == 2):
            raise AnimationError(f"betas must be two numbers from 0 to below 1, not {checks.shown(betas)}")
        for beta in betas:
            if checks.number(beta, "each of betas", 0, 1, error=AnimationError) == 1:
                raise AnimationError("each of betas must be below 1; Adam's averages would never move")
        checks.number(self.eps, "eps", 0, 1, error=AnimationError, above=True)

    def resolved_device(self) -> torch.device:
        """The torch device this run uses."""
        from livesketch.devices import resolve_device

        return resolve_device(self.device, AnimationError)

    def weights(self) -> GlobalWeights:
        """The global transform's part weights."""
        return GlobalWeights(self.translation, self.rotation, self.scale, self.shear)


@dataclass
class AnimateConfig(RunSettings):
    """Settings of :func:`animate` (text prompt + video prior). See RunSettings for the rest.

    Attributes:
        steps: optimisation steps; None: the recipe's.
        recipe: ``paper`` or ``fast`` (:mod:`livesketch.optim.recipes`): passes per step and steps.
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
        encoder_grad_frames: how many frames of each SDS evaluation get gradients through the
            encoder (random ones, the others encoded without); None: the recipe's (and a recipe's
            None: every frame). ``frames`` or more is every frame.
        group_view, group_crop, scene_weight: how a scene's groups are scored when they have
            prompts of their own (:mod:`livesketch.optim.views`): each group ``alone`` or in
            ``context``, cropped to its own window or on the full canvas, plus the scene view
            with the scene prompt at this weight (0: none).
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
    encoder_grad_frames: int | None = None
    group_view: str = "alone"
    group_crop: bool = True
    scene_weight: float = 0.0

    def __post_init__(self) -> None:
        if self.steps is None:
            self.steps = get_recipe(self.recipe).steps
        if self.encoder_grad_frames is None:
            self.encoder_grad_frames = get_recipe(self.recipe).encoder_grad_frames

    @classmethod
    def for_prior(cls, prior: Any, **overrides: Any) -> AnimateConfig:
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
        """Raise AnimationError (one line) on settings that cannot run (also the prior's own:
        dtype, encoder and checkpointing are refused here, before a prior is loaded)."""
        super().validate()
        get_recipe(self.recipe)
        checks.choice(self.checkpointing, "checkpointing", ("auto", "on", "off"), error=AnimationError)
        checks.choice(self.dtype, "dtype", DTYPES, error=AnimationError)
        checks.text(self.encoder, "encoder", error=AnimationError)
        checks.flag(self.augment, "augment", error=AnimationError)
        if not (checks.is_real(self.motion) and 0.0 <= self.motion <= 1.0):
            raise AnimationError(f"motion must be between 0 and 1, not {checks.shown(self.motion)}")
        for name in ("guidance_local", "guidance_global"):
            checks.number(getattr(self, name), name, 0, LIMITS.guidance, error=AnimationError)
        if self.encoder_grad_frames is not None:
            checks.whole(self.encoder_grad_frames, "encoder_grad_frames", 1, LIMITS.frames, error=AnimationError)
        checks.choice(self.group_view, "group_view", ("alone", "context"), error=AnimationError)
        checks.flag(self.group_crop, "group_crop", error=AnimationError)
        checks.number(self.scene_weight, "scene_weight", 0, LIMITS.weight, error=AnimationError)


def _default_prior() -> str:
    from livesketch.prior import default_prior

    return default_prior()
