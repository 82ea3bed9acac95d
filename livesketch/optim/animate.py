"""``animate``: bring a sketch to life from a text prompt by score distillation.

The prompt is encoded once; the field is built from the settings; the recipe's SDS passes score the
rendered frames with the prior (guidance 30 for the local pass and 40 for the global one in the
paper's recipe); :func:`livesketch.optim.loop.run_passes` optimises and writes the outputs.

Scenes (``groups={"cat": "A cat moving to the left."}``): each group with a prompt of its own, and
each group without one when there is a scene prompt (it follows the scene prompt), gets a field of
its own (:class:`livesketch.field.GroupedField`) and is scored on its own view
(:mod:`livesketch.optim.views`); a group without either stays as drawn. Without group prompts a
grouped sketch is animated as one drawing, as any other (its groups are kept in the outputs).
Cost: every step renders, encodes and denoises one clip per animated group (plus the scene view),
all in one batched prior call, so the time per step grows with the groups by the encode and the
larger batch, not by a whole run per group.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch

from livesketch import checks
from livesketch.errors import AnimationError, PriorError, SketchError, one_line
from livesketch.optim.config import AnimateConfig
from livesketch.optim.loop import Control, Progress, run_passes
from livesketch.optim.passes import LossFn, Pass, build_field, field_groups
from livesketch.optim.provenance import base_info, fingerprint
from livesketch.optim.recipes import get_recipe
from livesketch.optim.timing import StepClock, clocked
from livesketch.prior.base import batched_sds_loss, encoder_gradients
from livesketch.vocabulary import prompt_reading

if TYPE_CHECKING:
    from livesketch.prior.base import Prior
    from livesketch.sketch import Sketch


def load_sketch(sketch: Sketch | str | Path) -> Sketch:
    """``sketch`` itself, or the SVG at that path / in that text (:func:`livesketch.load_svg`)."""
    import livesketch

    if isinstance(sketch, livesketch.Sketch):
        return sketch
    return livesketch.load_svg(sketch)


def check_sketch(sketch: object) -> None:
    """Refuse, before anything is loaded, a sketch that is neither a Sketch nor what load_svg reads."""
    from livesketch.sketch import Sketch

    if not isinstance(sketch, (Sketch, str, os.PathLike, bytes, bytearray)):
        raise SketchError(f"the sketch must be a Sketch, an SVG path, SVG text or bytes, not {checks.shown(sketch)}")


def check_prior(prior: object) -> None:
    """None, a model id or folder, or an object with a Prior's methods (checked before it is used)."""
    if prior is None or isinstance(prior, (str, Path)):
        if isinstance(prior, str) and not prior.strip():
            raise PriorError("the prior name is empty; give a model id, a folder or toy, or None for the default")
        return
    if not all(callable(getattr(prior, method, None)) for method in ("encode_prompt", "sds_loss")):
        raise PriorError(f"prior must be a Prior, a model id or a folder, not {checks.shown(prior)}")


def check_group_prompts(groups: object) -> dict[str, str]:
    """``groups`` (None, or group name -> prompt) as a dict, refused in one line when it is no
    mapping of names to non-empty prompts."""
    if groups is None:
        return {}
    if not isinstance(groups, dict):
        raise AnimationError(f"groups must be a dict of group name -> prompt, not {checks.shown(groups)}")
    out = {}
    for name, text in groups.items():
        if not isinstance(name, str) or not isinstance(text, str) or not text.strip():
            raise AnimationError(
                "groups must map each group's name to a non-empty prompt, e.g. {'cat': 'A cat jumping.'}"
            )
        out[name] = text
    return out


def resolve_groups(sketch: Sketch, prompts: dict[str, str]) -> dict[str, str]:
    """The prompts keyed by the sketch's own group names: a key may be the name or the text it
    was sanitised from (``"Layer 1"`` for ``Layer-1``); an unknown one is refused in one line
    naming the groups the sketch has."""
    from livesketch.groups import sanitise

    names = [name for name, _ in sketch.groups()]
    out = {}
    for key, text in prompts.items():
        name = key if key in names else sanitise(key)
        if name not in names:
            have = f"its groups are {', '.join(names)}" if names else "it has no groups (no top-level <g id>)"
            raise AnimationError(f"the sketch has no group {one_line(repr(key), 60)}; {have}")
        out[name] = text
    return out


def scene_plan(sketch: Sketch, prompt: str | None, prompts: dict[str, str]) -> list[tuple[str, Any, str | None]]:
    """(name, stroke indices, prompt or None) of every group: its own prompt, else the scene's,
    else None (it stays as drawn)."""
    return [(name, strokes, prompts.get(name, prompt)) for name, strokes in sketch.groups()]


def animate(
    sketch: Sketch | str | Path,
    prompt: str | None,
    *,
    groups: dict[str, str] | None = None,
    prior: Prior | str | None = None,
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
        prompt: what should happen (the scene prompt); None only with ``groups``.
        groups: group name -> what that group does (``{"cat": "A cat moving to the left."}``),
            for a sketch with groups (:meth:`livesketch.Sketch.groups`); each named group is
            animated on its own (see the module docstring).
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

    When the prior declares a vocabulary (:mod:`livesketch.vocabulary`), ``info["prompt_reading"]``
    (and run.json) records what it makes of the prompt: ``{"motions": [...], "negated": [...],
    "known": bool}``; :func:`livesketch.prompt_reading` gives the sentence before any run.
    A grouped sketch's ``info["groups"]`` lists each group's id, strokes and prompt (None: still).
    """
    check_sketch(sketch)
    group_prompts = check_group_prompts(groups)
    if prompt is None and not group_prompts:
        raise AnimationError("the prompt is empty; describe the motion, e.g. --prompt 'The cat is playing.'")
    if prompt is not None and not isinstance(prompt, str):
        raise AnimationError(f"the prompt must be text describing the motion, not {checks.shown(prompt)}")
    if prompt is not None and not prompt.strip():
        raise AnimationError("the prompt is empty; describe the motion, e.g. --prompt 'The cat is playing.'")
    check_prior(prior)
    control = Control(callback, cancel, out_dir, resume, pause_at)
    control.validate()
    if config is not None and not isinstance(config, AnimateConfig):
        raise AnimationError(f"config must be an AnimateConfig or None, not {checks.shown(config)}")
    config = config or AnimateConfig.for_prior(prior)
    config.validate()
    from livesketch.prior import default_prior, load_prior

    reading = prompt_reading(prompt, prior if prior is not None else default_prior()) if prompt else None
    sketch = load_sketch(sketch)
    group_prompts = resolve_groups(sketch, group_prompts)
    device = config.resolved_device()
    recipe = get_recipe(config.recipe)
    if prior is None or isinstance(prior, (str, Path)):
        name = str(prior) if prior is not None else default_prior()
        prior = load_prior(
            name,
            device=str(device),
            num_frames=config.frames,
            dtype=config.dtype,
            chunk_size=recipe.encoder_chunk,
            encoder=config.encoder,
            checkpointing=config.checkpointing,
        )
    plan = scene_plan(sketch, prompt, group_prompts)
    scored = [(name, strokes, text) for name, strokes, text in plan if text is not None] if group_prompts else None
    views = None
    if scored is not None:
        from livesketch.optim.views import SceneViews

        views = SceneViews(
            sketch,
            scored,
            prompt,
            size=config.size,
            view=config.group_view,
            crop=config.group_crop,
            scene_weight=config.scene_weight,
        )
        moving = [(name, sketch.point_index(strokes)) for name, strokes, _ in scored]
        embeddings = {text: prior.encode_prompt(text) for text in dict.fromkeys(views.prompts)}
        embedding = embeddings.get(prompt) if prompt is not None else None
    else:
        moving = None
        embedding = prior.encode_prompt(prompt)
    field_ = build_field(sketch, config, moving)
    # The prior's noise is drawn where the prior computes (a CUDA generator cannot fill CPU
    # tensors); priors that do not say where they live get the run's device.
    prior_device = torch.device(getattr(prior, "device", device))
    generators = {
        "augment": torch.Generator().manual_seed(config.seed + 1),
        "prior": torch.Generator(device=prior_device).manual_seed(config.seed + 2),
    }

    def sds(guidance: float) -> LossFn:
        if views is not None:
            texts = [embeddings[text] for text in views.prompts]
            return lambda clips, step: batched_sds_loss(
                prior, clips, texts, guidance, views.weights, generator=generators["prior"]
            )
        return lambda frames, step: prior.sds_loss(frames, embedding, guidance, generator=generators["prior"])

    groups = field_groups(field_, config.local_lr(), config.lr_global)
    guidance = {"local": config.guidance_local, "global": config.guidance_global}
    clock = StepClock(device, config.profile)
    passes = [
        Pass(
            plan.name,
            groups[plan.name],
            sds(guidance[plan.guidance]),
            augment=config.augment,
            roll=config.loop,
            timing="prior",
        )
        for plan in recipe.passes
        if groups[plan.name]
    ]
    info = base_info("animate", sketch, config, field_)
    info.update(prompt=prompt, prior=prior.name, lr_local=config.local_lr(), lr_global=config.lr_global)
    if reading is not None:  # what the prior's declared vocabulary makes of the prompt (livesketch.vocabulary)
        info["prompt_reading"] = reading.record()
    if sketch.grouped:
        info["groups"] = [
            {"id": name, "strokes": len(strokes), "prompt": text if group_prompts else prompt}
            for name, strokes, text in plan
        ]
        if views is not None:
            info["scene_views"] = [{"name": v.name, "weight": v.weight} for v in views.views]
    read = getattr(embedding, "read", None)
    if read is not None and read.cut:  # a prompt past the encoder's 77 tokens runs on what it reads
        info.update(prompt_used=read.used, prompt_notice=read.notice())
    # the prior generator's device is part of its saved state: a resume must draw on the same one
    extra = {"prompt": prompt, "prior": prior.name, "prior_device": str(prior_device)}
    if group_prompts:
        extra["groups"] = {name: text for name, _, text in plan}
    run_fingerprint = fingerprint("animate", sketch, config, extra)
    with clocked(prior, clock), encoder_gradients(prior, config.encoder_grad_frames):
        return run_passes(
            sketch,
            field_,
            passes,
            config,
            fingerprint=run_fingerprint,
            info=info,
            control=control,
            generators=generators,
            clock=clock,
            render=views,
        )
