"""Which backbone family a checkpoint folder holds, and whether livesketch implements its scheduler.

Two families are implemented, each with its own SDS:

- ``modelscope``: diffusers' ``TextToVideoSDPipeline`` layout (ModelScope, ZeroScope, the tiny and
  toy priors): ``unet`` (UNet3DConditionModel), ``vae`` (AutoencoderKL), CLIP ``text_encoder``;
  epsilon prediction only (``sds.py``).
- ``wan``: diffusers' ``WanPipeline`` layout (Wan 2.1 T2V): ``transformer`` (WanTransformer3DModel),
  ``vae`` (AutoencoderKLWan), umT5 ``text_encoder``; flow matching only (``flow_sds.py``).

The family is read from ``model_index.json`` (the pipeline's ``_class_name``, else the classes of its
components), never guessed from a name. A scheduler whose prediction type the family's SDS does not
implement is refused: a v-prediction TextToVideoSD folder would otherwise get epsilon SDS, a wrong
gradient with no error. This module reads JSON only (no torch), so a wrong folder fails at once.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from livesketch.errors import PriorError


@dataclass(frozen=True)
class Family:
    """What a family's checkpoint folder holds and what its SDS implements.

    Attributes:
        name: ``modelscope`` or ``wan``.
        pipelines: the ``_class_name`` values of its ``model_index.json``.
        denoiser: the component folder of the network SDS queries (``unet`` or ``transformer``).
        denoiser_classes: the diffusers classes that network may be.
        networks: the component folders with weights.
        tokenizer_files: one tuple per acceptable tokenizer: files that must all be present.
        predictions: the scheduler ``prediction_type`` values its SDS implements.
    """

    name: str
    pipelines: tuple[str, ...]
    denoiser: str
    denoiser_classes: tuple[str, ...]
    networks: tuple[str, ...]
    tokenizer_files: tuple[tuple[str, ...], ...]
    predictions: tuple[str, ...]

    @property
    def config_files(self) -> tuple[str, ...]:
        """The JSON files a complete folder has."""
        return ("model_index.json", "scheduler/scheduler_config.json") + tuple(
            f"{n}/config.json" for n in self.networks
        )

    def missing(self, files: set[str]) -> list[str]:
        """Files of the layout absent from ``files`` (the first tokenizer option's when none is whole)."""
        absent = [f for f in self.config_files if f not in files]
        options = [[f for f in option if f not in files] for option in self.tokenizer_files]
        if all(options):
            absent += options[0]
        return absent


MODELSCOPE = Family(
    name="modelscope",
    pipelines=("TextToVideoSDPipeline",),
    denoiser="unet",
    denoiser_classes=("UNet3DConditionModel",),
    networks=("unet", "vae", "text_encoder"),
    tokenizer_files=(("tokenizer/vocab.json", "tokenizer/merges.txt"),),
    predictions=("epsilon",),
)
WAN = Family(
    name="wan",
    pipelines=("WanPipeline",),
    denoiser="transformer",
    denoiser_classes=("WanTransformer3DModel",),
    networks=("transformer", "vae", "text_encoder"),
    tokenizer_files=(
        ("tokenizer/tokenizer_config.json", "tokenizer/tokenizer.json"),
        ("tokenizer/tokenizer_config.json", "tokenizer/spiece.model"),
    ),
    predictions=("flow_prediction",),
)
FAMILIES = {f.name: f for f in (MODELSCOPE, WAN)}
#: the Wan 2.1 prior the page offers beside the default (Apache-2.0, diffusers' WanPipeline layout)
WAN_PRIOR = "Wan-AI/Wan2.1-T2V-1.3B-Diffusers"
#: scheduler classes that are flow matching by construction (their config has no prediction_type)
FLOW_SCHEDULERS = ("FlowMatchEulerDiscreteScheduler", "FlowMatchHeunDiscreteScheduler")
#: what each family's SDS computes, for the refusal message
_IMPLEMENTS = {"modelscope": "epsilon-prediction SDS", "wan": "flow-matching SDS"}


def _json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise PriorError(
            f"{path} is not readable JSON ({type(exc).__name__}); download or save the checkpoint again"
        ) from None
    if not isinstance(data, dict):
        raise PriorError(f"{path} holds no JSON object; download or save the checkpoint again")
    return data


def family_of_index(index: dict) -> Family | None:
    """The family a parsed ``model_index.json`` names: its pipeline class, else its denoiser's class."""
    for family in FAMILIES.values():
        if index.get("_class_name") in family.pipelines:
            return family
    for family in FAMILIES.values():
        entry = index.get(family.denoiser)
        if isinstance(entry, list) and len(entry) == 2 and entry[1] in family.denoiser_classes:
            return family
    return None


def family_of_listing(files: set[str]) -> Family | None:
    """The family whose denoiser folder a file listing (a Hub repository's) has, before download."""
    for family in FAMILIES.values():
        if f"{family.denoiser}/config.json" in files:
            return family
    return None


def family_of_folder(folder: Path) -> Family | None:
    """The family of a folder's ``model_index.json``; None when it has none (PriorError when it
    names no family livesketch implements)."""
    path = Path(folder) / "model_index.json"
    if not path.is_file():
        return None
    index = _json(path)
    family = family_of_index(index)
    if family is None:
        shown = str(index.get("_class_name", "no pipeline class"))[:60]
        raise PriorError(
            f"{folder} holds a {shown!r} checkpoint; livesketch runs TextToVideoSDPipeline (ModelScope) "
            "and WanPipeline (Wan 2.1) folders"
        )
    return family


def check_scheduler(folder: Path, family: Family, name: str) -> None:
    """Refuse (one line) a scheduler whose prediction the family's SDS does not implement."""
    config = _json(Path(folder) / "scheduler" / "scheduler_config.json")
    kind = str(config.get("_class_name", ""))
    if kind in FLOW_SCHEDULERS:
        prediction = "flow_prediction"
    else:
        prediction = str(config.get("prediction_type", "epsilon"))
    if prediction not in family.predictions:
        raise PriorError(
            f"prior {name} predicts {prediction[:40]!r} ({kind[:60] or 'scheduler'}), but livesketch's "
            f"{family.name} prior implements {_IMPLEMENTS[family.name]} only ({', '.join(family.predictions)}); "
            "use a checkpoint trained for that"
        )
