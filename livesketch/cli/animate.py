"""``livesketch animate`` (text prompt + video prior) and ``livesketch fit`` (reference video).

Both write into OUT_DIR: animation.svg, animation.json (Lottie), frames/, animation.mp4,
animation.gif, run.json, checkpoint.pt and the pictures motion.svg and onion.svg
(livesketch.metrics.pictures), show a progress bar, and stop cleanly on Ctrl-C: the run so far is saved
(rerun with ``--resume`` to continue) and the command exits 130.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from livesketch.cli.flags import add_field_flags, field_settings
from livesketch.errors import AnimationError
from livesketch.limits import LIMITS
from livesketch.optim.config import AnimateConfig, RunSettings
from livesketch.optim.recipes import RECIPES


def _add_common(p: argparse.ArgumentParser, steps_default: int | str, frames_default: str) -> None:
    p.add_argument("sketch", type=Path, help="the SVG sketch to animate")
    p.add_argument("-o", "--out", type=Path, required=True, metavar="OUT_DIR", help="folder for every output")
    p.add_argument(
        "--steps", type=int, default=None, help=f"optimisation steps, at most {LIMITS.steps} (default {steps_default})"
    )
    p.add_argument(
        "--frames", type=int, default=None, help=f"frames of the animation, at most {LIMITS.frames} ({frames_default})"
    )
    p.add_argument(
        "--fps", type=float, default=RunSettings.fps, help=f"playback frames per second (default {RunSettings.fps:g})"
    )
    p.add_argument(
        "--size",
        type=int,
        default=None,
        help=(
            f"render size in pixels the loss sees, 8 to {LIMITS.size} "
            f"(default {RunSettings.size}, or the prior's recommended)"
        ),
    )
    p.add_argument(
        "--seed",
        type=int,
        default=RunSettings.seed,
        help=f"random seed, a whole number from 0 to {LIMITS.seed} (default {RunSettings.seed})",
    )
    add_field_flags(p)
    p.add_argument("--loop", action="store_true", help="make the last frame lead seamlessly back into the first")
    p.add_argument("--device", default="auto", help="where to run: auto, cpu, cuda or cuda:N (default auto)")
    p.add_argument(
        "--profile", action="store_true", help="time every part of every step into run.json (synchronises the GPU)"
    )
    p.add_argument("--resume", action="store_true", help="continue from OUT_DIR/checkpoint.pt when it exists")
    p.add_argument(
        "--checkpoint-every",
        type=int,
        default=RunSettings.checkpoint_every,
        help=f"steps between checkpoints (default {RunSettings.checkpoint_every})",
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``animate`` and ``fit``."""
    a = subparsers.add_parser("animate", help="animate a sketch from a text prompt (text-to-video SDS)")
    _add_common(
        a, "the recipe's, or the prior's recommended", f"default {RunSettings.frames}, or the prior's recommended"
    )
    a.add_argument(
        "--prompt",
        default=None,
        help="what should happen, e.g. 'The cat is playing.' (with --group: the scene's prompt, optional)",
    )
    a.add_argument(
        "--group",
        action="append",
        default=None,
        metavar="ID=PROMPT",
        help="animate the sketch's group ID (a top-level <g id> or an automatic object-N) by its own prompt; "
        "repeat for more groups; groups without one follow --prompt, or stay as drawn without it",
    )
    a.add_argument(
        "--groups",
        choices=("file", "auto"),
        default="file",
        help="file: the groups of the file's top-level named <g>; auto: split the strokes into objects by their "
        "layout, named object-1, object-2... (livesketch inspect --groups auto lists them) (default file)",
    )
    a.add_argument(
        "--scene-weight",
        type=float,
        default=None,
        help="with --group: weight of a score of the whole scene against --prompt, beside each group's own "
        f"(default {AnimateConfig.scene_weight:g})",
    )
    a.add_argument(
        "--prior",
        default=None,
        help="model id, local diffusers folder, or toy (the small offline prior shipped with livesketch; its settings "
        "become the defaults) (default $LIVESKETCH_PRIOR or ModelScope 1.7B)",
    )
    a.add_argument(
        "--recipe",
        choices=tuple(RECIPES),
        default=None,
        help="paper: 2 SDS passes x 1000 steps; fast: 1 joint pass x 400 steps, a fifth of the FLOPs "
        "(default paper, or the prior's recommended: fast for Wan)",
    )
    a.add_argument(
        "--encoder",
        default="vae",
        help="SDS encoder: vae (the prior's), taesd, or an AutoencoderTiny id/folder (default vae)",
    )
    a.add_argument(
        "--checkpointing",
        choices=("auto", "on", "off"),
        default="auto",
        help="recompute the encoder in the backward pass: auto = only when memory is short (default auto)",
    )
    a.add_argument(
        "--encoder-grad-frames",
        type=int,
        default=None,
        metavar="K",
        help="back-propagate through the encoder for K random frames of each SDS evaluation, encoding the others "
        "without gradients; the frame count or more: every frame (default: the recipe's)",
    )
    a.add_argument(
        "--dtype",
        choices=("auto", "float16", "bfloat16", "float32"),
        default="auto",
        help="prior precision: auto = float16 on CUDA (bfloat16 for Wan), float32 on CPU; "
        "bfloat16 on GPUs that have it",
    )
    a.add_argument(
        "--motion",
        type=float,
        default=None,
        help="motion vs fidelity in [0, 1] (local learning rate; default 0.5, or the prior's own rate)",
    )
    a.add_argument("--no-augment", action="store_true", help="score unwarped renderings (for studies)")
    a.set_defaults(func=_animate)
    f = subparsers.add_parser("fit", help="make a sketch follow a reference video (GIF, MP4, PNG folder, animated SVG)")
    _add_common(f, "300", "default: as many as the reference has")
    f.add_argument("--reference", required=True, help="the video to follow: GIF, MP4, folder of PNGs or animated SVG")
    f.set_defaults(func=_fit)


def _settings(args: argparse.Namespace) -> dict:
    """The settings given on the command line (unset ones are left to the defaults)."""
    given = dict(
        frames=args.frames,
        fps=args.fps,
        size=args.size,
        seed=args.seed,
        loop=args.loop,
        device=args.device,
        profile=args.profile,
        checkpoint_every=args.checkpoint_every,
        preview_every=1,  # the callback only moves the progress bar here
    )
    return {k: v for k, v in given.items() if v is not None} | field_settings(args)


class _Bar:
    """A tqdm bar fed by the progress callback; Ctrl-C sets the cancel flag instead of killing."""

    def __init__(self, total: int, label: str) -> None:
        self.total = total
        self.label = label
        self.bar = None  # made at the first step, so setup errors print one clean line
        self.cancel = threading.Event()

    def __call__(self, progress) -> None:
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, desc=self.label, unit="step", file=sys.stderr, dynamic_ncols=True)
            notice = progress.animation.info.get("prompt_notice")  # built once, at the first step
            if notice:
                tqdm.write(f"livesketch: note: {notice}", file=sys.stderr)
        self.bar.n = progress.step
        self.bar.set_postfix(loss=f"{progress.loss:.4g}", refresh=False)
        self.bar.refresh()

    def run(self, job):
        previous = signal.getsignal(signal.SIGINT) if threading.current_thread() is threading.main_thread() else None
        if previous is not None:
            signal.signal(signal.SIGINT, lambda *_: self.cancel.set())
        try:
            return job(self, self.cancel)
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
            if self.bar is not None:
                self.bar.close()


def _finish(animation, out: Path) -> int:
    info = animation.info
    if info.get("cancelled"):
        print(f"livesketch: interrupted at step {info['steps_done']}; rerun with --resume to continue", file=sys.stderr)
        return 130
    mean = info["timings_ms"]["mean_per_step"].get("step", 0.0)
    print(f"wrote {out / 'animation.svg'} ({info['steps_done']} steps, {mean:.0f} ms/step, {info['wall_s']:.1f} s)")
    return 0


def _check(config, out: Path) -> None:
    """Refuse bad settings and an unusable OUT_DIR before the sketch and the prior are loaded."""
    from livesketch.optim.checkpoint import prepare_out_dir

    config.validate()
    prepare_out_dir(out)


def _note_reading(prompt: str, prior: str | None) -> None:
    """Say what the prior's declared vocabulary makes of the prompt (nothing when it declares none)."""
    from livesketch.prior import default_prior
    from livesketch.vocabulary import prompt_reading

    reading = prompt_reading(prompt, prior if prior is not None else default_prior())
    if reading is not None:
        print(f"livesketch: note: {reading.sentence()}", file=sys.stderr)


def group_prompts(given: list[str] | None) -> dict[str, str]:
    """``--group ID=PROMPT`` values as {ID: PROMPT}; one line for a value without ``=``, an empty
    ID or prompt, or an ID given twice."""
    out: dict[str, str] = {}
    for value in given or []:
        name, sep, text = value.partition("=")
        name, text = name.strip(), text.strip()
        if not sep or not name or not text:
            raise AnimationError("--group takes ID=PROMPT, e.g. --group cat='A cat moving to the left.'")
        if name in out:
            raise AnimationError("--group names the same group twice; give each group one prompt")
        out[name] = text
    return out


def _animate(args: argparse.Namespace) -> int:
    from livesketch.optim.animate import animate

    groups = group_prompts(args.group)
    if args.prompt is None and not groups:
        raise AnimationError("give --prompt 'WHAT HAPPENS', or --group ID=PROMPT for the groups of a scene")
    settings = _settings(args)
    if args.recipe is not None:
        settings["recipe"] = args.recipe
    settings.update(
        augment=not args.no_augment,
        encoder=args.encoder,
        checkpointing=args.checkpointing,
        dtype=args.dtype,
    )
    if args.motion is not None:
        settings.update(motion=args.motion, lr_local=None)  # the knob replaces a prior's own local rate
    if args.steps is not None:
        settings["steps"] = args.steps
    if args.encoder_grad_frames is not None:
        settings["encoder_grad_frames"] = args.encoder_grad_frames
    if args.scene_weight is not None:
        settings["scene_weight"] = args.scene_weight
    config = AnimateConfig.for_prior(args.prior, **settings)
    _check(config, args.out)
    sketch = args.sketch
    if args.groups == "auto" or groups:  # the groups are checked against the sketch before anything is loaded
        from livesketch.optim.animate import resolve_groups
        from livesketch.svg.load import load_svg

        sketch = load_svg(args.sketch)
        if args.groups == "auto":
            from livesketch.grouping import group_automatically

            sketch = group_automatically(sketch)
        groups = resolve_groups(sketch, groups)
    for text in ([args.prompt] if args.prompt else []) + list(groups.values()):
        _note_reading(text, args.prior)
    bar = _Bar(config.steps, "animate")
    animation = bar.run(
        lambda cb, cancel: animate(
            sketch,
            args.prompt,
            **({"groups": groups} if groups else {}),
            prior=args.prior,
            config=config,
            callback=cb,
            cancel=cancel,
            out_dir=args.out,
            resume=args.resume,
        )
    )
    return _finish(animation, args.out)


def _fit(args: argparse.Namespace) -> int:
    from livesketch.optim.fit import FitConfig, fit

    settings = _settings(args)
    if args.steps is not None:
        settings["steps"] = args.steps
    config = FitConfig(**settings)
    if config.frames is None:
        config = config.for_reference(args.reference)
        print(
            f"fit: {config.frames} frames, the reference's own count (at most {LIMITS.frames}; --frames sets another)",
            file=sys.stderr,
        )
    _check(config, args.out)
    bar = _Bar(config.steps, "fit")
    animation = bar.run(
        lambda cb, cancel: fit(
            args.sketch, args.reference, config=config, callback=cb, cancel=cancel, out_dir=args.out, resume=args.resume
        )
    )
    return _finish(animation, args.out)
