"""The Run form: what the page (or its API) sends, checked into a RunRequest with one-line messages.

The Run event skips Gradio's preprocessing (its range errors would read differently from the
page's), so every input arrives as the JSON the client sent and nothing is assumed about types: a seed of 1e308, a
prior choice of null or an SVG sent as a number get the same kind of sentence as a wrong value
typed in the page, naming the control as the page labels it. The ranges are the page's controls'
ranges: AppConfig's (a public server's policy, within the library's LIMITS) and LIMITS' seed.
"""

from __future__ import annotations

import math
import stat
from dataclasses import dataclass
from pathlib import Path

from livesketch.errors import LiveSketchError
from livesketch.limits import LIMITS
from livesketch.prior.family import WAN_PRIOR
from livesketch.webapp import capacity, prompting
from livesketch.webapp.config import TOY, WAN, AppConfig
from livesketch.webapp.results import EXPORT_SIDES
from livesketch.webapp.runs import FIT, RunRequest

#: the prior radio's value for the configured prior (the others are "wan", "toy" and "fit")
DEFAULT_CHOICE = "default"
NOT_A_FILE = "The reference video must be an uploaded file: upload a GIF, MP4 or animated SVG."
#: the video size radio's value for the sketch's own size (the others are EXPORT_SIDES as text)
SKETCH_SIZE = "sketch"
#: (label, value) of the video size radio: the GIF's and MP4's longer side
VIDEO_SIZES = [(f"Sketch size (at most {max(EXPORT_SIDES)} px)", SKETCH_SIZE)] + [
    (f"{side} px", str(side)) for side in EXPORT_SIDES
]


class FormError(LiveSketchError):
    """A page input cannot be used; the message says which control and what to enter, ``field``
    names the control when the page clears the message once it is filled (views.FIELDS)."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


def regular_file(path: str | Path) -> bool:
    """Whether ``path`` is (or links to) a regular file, as an upload is: an event may name any path
    under Gradio's upload folder, one of its folders too (which fit would read as PNG frames)."""
    try:
        return stat.S_ISREG(Path(path).stat().st_mode)
    except (OSError, ValueError):
        return False


def choice_prior(config: AppConfig, choice: object) -> str:
    """The prior name (or ``"fit"``) a radio value stands for."""
    if choice == DEFAULT_CHOICE:
        return config.prior
    return WAN_PRIOR if choice == WAN else str(choice)


def prior_label(config: AppConfig) -> str:
    """The configured prior as the page names it: its hub id, or a local folder's own name only
    (never a server path), and why it is unavailable here when it is."""
    name = Path(config.prior).name if Path(config.prior).is_absolute() else config.prior
    why = capacity.unavailable(config, config.prior)
    return f"Text-to-video prior: {name}" + (f" (unavailable: {why})" if why else "")


def wan_label(config: AppConfig) -> str:
    """The Wan 2.1 choice as the page names it, and why it is unavailable here when it is."""
    why = capacity.unavailable(config, WAN_PRIOR)
    return f"Wan 2.1 T2V 1.3B (flow matching): {WAN_PRIOR}" + (f" (unavailable: {why})" if why else "")


def prior_choices(config: AppConfig) -> list[tuple[str, str]]:
    """(label, value) of the prior radio: the configured prior, Wan 2.1 (unless it is the configured
    one), the toy one (offline), fit."""
    choices = [(prior_label(config), DEFAULT_CHOICE)]
    if config.prior != WAN_PRIOR:
        choices.append((wan_label(config), WAN))
    if config.prior != TOY:
        choices.append(("Toy prior (offline, small: nine simple motions)", TOY))
    choices.append(("Fit to a reference video (no prior)", FIT))
    return choices


@dataclass(frozen=True)
class NumberField:
    """One numeric control: its page label and the values it accepts."""

    label: str
    lo: float
    hi: float
    whole: bool = False

    def read(self, value: object) -> float | int:
        """``value`` as a number in range, or FormError saying what the control takes."""
        kind = "a whole number" if self.whole else "a number"
        lo, hi = (f"{int(self.lo)}", f"{int(self.hi)}") if self.whole else (f"{self.lo:g}", f"{self.hi:g}")
        wrong = FormError(f"{self.label} must be {kind} from {lo} to {hi}.")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise wrong
        if not math.isfinite(value) or not self.lo <= value <= self.hi:
            raise wrong
        if self.whole:
            if value != int(value):
                raise wrong
            return int(value)
        return float(value)


def number_fields(config: AppConfig) -> dict[str, NumberField]:
    """The numeric controls of the Run form, keyed by RunRequest field (the UI's sliders use the
    same ranges; steps and frames are this server's device's limits)."""
    device = capacity.limits(config)
    return {
        "motion": NumberField("Motion vs fidelity", 0, 1),
        "translation": NumberField("Translation weight", 0, 10),
        "rotation": NumberField("Rotation weight", 0, 0.2),
        "scale": NumberField("Scale weight", 0, 0.5),
        "shear": NumberField("Shear weight", 0, 0.5),
        "steps": NumberField("Steps", 1, device.steps, whole=True),
        "frames": NumberField("Frames", 2, device.frames, whole=True),
        "fps": NumberField("Frames per second", 1, config.max_fps),
        "seed": NumberField("Seed", 0, LIMITS.seed, whole=True),
    }


@dataclass
class RunForm:
    """The page's inputs to Run, in the order of the event's input components (any JSON values)."""

    svg: object
    prompt: object
    prior: object
    reference: object
    motion: object
    translation: object
    rotation: object
    scale: object
    shear: object
    steps: object
    frames: object
    fps: object
    seed: object
    loop: object
    video_size: object = SKETCH_SIZE

    def numbers(self, config: AppConfig) -> dict[str, float | int]:
        """The numeric inputs, checked (FormError on the first wrong one)."""
        return {name: field.read(getattr(self, name)) for name, field in number_fields(config).items()}

    def prior_name(self, config: AppConfig) -> str:
        """The prior name (or ``"fit"``) the radio choice stands for."""
        values = [value for _, value in prior_choices(config)]
        if self.prior not in values:
            raise FormError("Pick a prior: the text-to-video prior, the toy prior or fit to a reference video.")
        name = choice_prior(config, self.prior)
        why = capacity.unavailable(config, name) if name != FIT else None
        if why:
            raise FormError(
                f"The text-to-video prior is unavailable: {why}; choose the toy prior or fit to a reference video."
            )
        return name

    def prompt_text(self, config: AppConfig, name: str) -> str:
        """The prompt for the prior ``name``, stripped; FormError when it is missing (and needed: not
        for fit) or too long. The example in the refusal is one that prior takes (prompting.py)."""
        example = prompting.example_prompt(prompting.prior_vocabulary(name))
        if self.prompt is not None and not isinstance(self.prompt, str):
            raise FormError(f"The prompt must be text: describe the motion, e.g. '{example}'")
        prompt = (self.prompt or "").strip()
        if name != FIT and not prompt:
            raise FormError(f"The prompt is empty: describe the motion, e.g. '{example}'", field="prompt")
        if len(prompt) > config.max_prompt_chars:
            raise FormError(
                f"The prompt is {len(prompt)} characters, over the {config.max_prompt_chars} limit: "
                "describe the motion in a sentence."
            )
        return prompt

    def reference_path(self, config: AppConfig) -> Path:
        """The uploaded reference video for fit; FormError when missing, not a file or too large.

        The page's event sends Gradio's file record (a dict whose ``path`` Gradio has checked to be
        under its upload folder: a client may name a folder there too, so only a regular file is
        taken); a plain path is accepted from Python callers.
        """
        reference = self.reference.get("path") if isinstance(self.reference, dict) else self.reference
        if not reference:
            raise FormError("Fit needs a reference video: upload a GIF, MP4 or animated SVG first.")
        if not isinstance(reference, str):
            raise FormError(NOT_A_FILE)
        path = Path(reference)
        try:
            info = path.stat()
        except (OSError, ValueError):  # uploads expire (AppConfig.upload_ttl_s); ValueError: a NUL in the name
            raise FormError("The reference video is no longer on the server: upload it again.") from None
        if not stat.S_ISREG(info.st_mode):
            raise FormError(NOT_A_FILE)
        if info.st_size > config.max_video_bytes:
            raise FormError(
                f"The reference video is over the {config.max_video_bytes / 1e6:.0f} MB limit: "
                "upload a shorter or smaller one."
            )
        return path

    def loop_flag(self) -> bool:
        """The Loop checkbox (a boolean, also through the API)."""
        if not isinstance(self.loop, bool):
            raise FormError("Loop must be true or false.")
        return self.loop

    def export_size(self) -> int | None:
        """The video size radio: the GIF's and MP4's longer side, None for the sketch's own."""
        sides = {value: int(value) for _, value in VIDEO_SIZES if value != SKETCH_SIZE}
        if self.video_size != SKETCH_SIZE and self.video_size not in sides:
            shown = ", ".join(value for _, value in VIDEO_SIZES[1:])
            raise FormError(f"Video size must be the sketch's size or one of {shown} px.")
        return sides.get(self.video_size)

    def request(self, config: AppConfig, sketch: object) -> RunRequest:
        """Check everything but the sketch (parsed by the caller) into a RunRequest."""
        name = self.prior_name(config)
        numbers = self.numbers(config)
        return RunRequest(
            sketch=sketch,
            prompt=self.prompt_text(config, name),
            prior=name,
            reference=self.reference_path(config) if name == FIT else None,
            loop=self.loop_flag(),
            export_size=self.export_size(),
            **numbers,
        )
