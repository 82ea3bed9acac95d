"""Find a checkpoint on disk: a local folder, the Hugging Face cache, or the Hub.

The folder's family (TextToVideoSD or Wan, ``family.py``) says which files a complete one has; its
scheduler must predict what that family's SDS implements, else the checkpoint is refused here.

The cache is looked at first and without network, so a cached model loads offline and a missing
one fails in well under a second when there is no network (or HF_HUB_OFFLINE=1) with a one-line
:class:`~livesketch.errors.PriorError` that says how to point at a local folder instead.
Only the files the prior needs are downloaded (the ModelScope repo also holds ~10 GB of original
weights it never uses), choosing one weight format per component.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

from huggingface_hub import HfApi, constants, is_offline_mode, snapshot_download, try_to_load_from_cache
from huggingface_hub.errors import GatedRepoError, RepositoryNotFoundError

from livesketch.errors import PriorError
from livesketch.prior.family import MODELSCOPE, Family, check_scheduler, family_of_folder, family_of_listing
from livesketch.prior.toy import TOY, toy_folder

DEFAULT_PRIOR = "ali-vilab/text-to-video-ms-1.7b"
#: Hub ids that name the same repository (the ModelScope model moved; the old id redirects), so a
#: cache filled under either name is reused
ALIASES = {
    "ali-vilab/text-to-video-ms-1.7b": ("damo-vilab/text-to-video-ms-1.7b",),
    "damo-vilab/text-to-video-ms-1.7b": ("ali-vilab/text-to-video-ms-1.7b",),
}
ENV_PRIOR = "LIVESKETCH_PRIOR"
#: seconds to wait for the Hub's file listing before giving up
HUB_TIMEOUT_S = 10.0
_HOW_TO_POINT = (
    f"point at a local diffusers folder with --prior /path/to/folder or {ENV_PRIOR}=/path/to/folder; "
    "--prior toy (the small prior shipped with livesketch) works offline with no download"
)


@dataclass(frozen=True)
class Checkpoint:
    """A complete checkpoint folder of one family and, per network, the weight variant to load
    (None or "fp16") and its format (``safetensors`` or ``bin``)."""

    name: str
    folder: Path
    variants: dict[str, str | None]
    formats: dict[str, str]
    family: str = MODELSCOPE.name

    @classmethod
    def chosen(
        cls, name: str, folder: Path, chosen: dict[str, tuple[str | None, str, list[str]]], family: Family = MODELSCOPE
    ) -> Checkpoint:
        """From :func:`choose_weights`' answer."""
        variants = {k: v for k, (v, _, _) in chosen.items()}
        return cls(name, folder, variants, {k: f for k, (_, f, _) in chosen.items()}, family.name)


def _first_line(exc: BaseException, limit: int = 160) -> str:
    """``Type: first line of the message``, short enough for a one-line error."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0][:limit]}" if text else type(exc).__name__


def default_prior() -> str:
    """The prior used when none is named: ``$LIVESKETCH_PRIOR`` or the paper's ModelScope model."""
    return os.environ.get(ENV_PRIOR) or DEFAULT_PRIOR


#: the fp16 variant tag in every naming diffusers and transformers write: ``x.fp16.safetensors``,
#: shards ``x.fp16-00001-of-00002.safetensors`` (today's) and ``x-00001-of-00002.fp16.safetensors``
#: (legacy), indexes ``x.safetensors.index.fp16.json`` and ``x.safetensors.fp16.index.json``
_FP16 = re.compile(r"\.fp16(\.|-\d{5}-of-\d{5}\.|$)")


def _weight_groups(files: list[str], network: str) -> dict[tuple[str | None, str], list[str]]:
    """Weight files of one network grouped by (variant, format); sharded indexes travel along."""
    groups: dict[tuple[str | None, str], list[str]] = {}
    for path in files:
        folder, _, name = path.partition("/")
        if folder != network or "/" in name or "model" not in name:
            continue
        fmt = "safetensors" if ".safetensors" in name else "bin" if name.endswith((".bin", ".bin.index.json")) else None
        if fmt is None:
            continue
        variant = "fp16" if _FP16.search(name) else None
        groups.setdefault((variant, fmt), []).append(path)
    return groups


def choose_weights(
    files: list[str], prefer_fp16: bool, family: Family = MODELSCOPE
) -> dict[str, tuple[str | None, str, list[str]]] | None:
    """For each network of ``family``, the variant, format and files to load; None when a network
    has no weights.

    Preference: the wanted precision (fp16 variant on GPUs, full precision otherwise) before the
    other, safetensors before pickled ``.bin``.
    """
    variants = ("fp16", None) if prefer_fp16 else (None, "fp16")
    order = [(v, fmt) for v in variants for fmt in ("safetensors", "bin")]
    chosen: dict[str, tuple[str | None, str, list[str]]] = {}
    for network in family.networks:
        groups = _weight_groups(files, network)
        key = next((k for k in order if k in groups), None)
        if key is None:
            return None
        chosen[network] = (key[0], key[1], groups[key])
    return chosen


def _list_folder(folder: Path) -> list[str]:
    """Every file under ``folder``, relative, following links: a model folder assembled from links to
    its component folders (``unet -> .../snapshots/<commit>/unet``) is as complete as a copy
    (``Path.rglob`` before Python 3.13 does not descend into a linked folder)."""
    return sorted(
        (Path(root) / name).relative_to(folder).as_posix()
        for root, _, names in os.walk(folder, followlinks=True)
        for name in names
        if (Path(root) / name).is_file()
    )


def _from_folder(name: str, folder: Path, prefer_fp16: bool) -> Checkpoint | None:
    """The complete checkpoint in ``folder`` (its family from its model_index.json), or None."""
    family = family_of_folder(folder) or MODELSCOPE
    files = _list_folder(folder)
    chosen = choose_weights(files, prefer_fp16, family)
    if family.missing(set(files)) or chosen is None:
        return None
    check_scheduler(folder, family, name)
    return Checkpoint.chosen(name, folder, chosen, family)


_HUB_ID = re.compile(r"[A-Za-z0-9][\w.-]*(/[\w.-]+)?")


def _looks_like_path(name: str) -> bool:
    """Hub ids are ``name`` or ``owner/name``; anything else (``./x``, ``/a/b``, ``a/b/c``) is a path."""
    return _HUB_ID.fullmatch(name) is None


def _toy_checkpoint(prefer_fp16: bool) -> Checkpoint:
    """The toy prior shipped in the package (``--prior toy``)."""
    checkpoint = _from_folder(TOY, toy_folder(), prefer_fp16)
    if checkpoint is None:
        raise PriorError(
            "the toy prior's weights are missing from this installation; "
            "reinstall livesketch or retrain them with `livesketch prior train-toy DIR`"
        )
    return checkpoint


def resolve_checkpoint(name_or_path: str | Path, *, prefer_fp16: bool) -> Checkpoint:
    """Return a complete local checkpoint for a folder, a Hub id or ``"toy"`` (the shipped toy
    prior), downloading only if needed."""
    name = str(name_or_path)
    if name == TOY:
        return _toy_checkpoint(prefer_fp16)
    folder = Path(name).expanduser()
    if folder.is_dir():
        checkpoint = _from_folder(name, folder, prefer_fp16)
        if checkpoint is None:
            family = family_of_folder(folder) or MODELSCOPE
            missing = family.missing(set(_list_folder(folder))) or [f"weights of {'/'.join(family.networks)}"]
            raise PriorError(
                f"{name} is not a diffusers text-to-video checkpoint (missing {', '.join(missing[:3])}); "
                "save one with TextToVideoSDPipeline or WanPipeline.save_pretrained, "
                "or `livesketch prior make-tiny DIR`"
            )
        return checkpoint
    if folder.exists():
        raise PriorError(f"prior {name} is a file, not a checkpoint folder; give the folder holding model_index.json")
    if isinstance(name_or_path, Path) or _looks_like_path(name):
        raise PriorError(f"prior folder {name} does not exist; give an existing folder or a Hugging Face model id")
    return _from_hub(name, prefer_fp16)


def _cached(repo_id: str, prefer_fp16: bool) -> Checkpoint | None:
    """A complete cached copy of ``repo_id``, or of the same repository under another name."""
    for cache_id in (repo_id, *ALIASES.get(repo_id, ())):
        try:
            index = try_to_load_from_cache(cache_id, "model_index.json")
        except ValueError as exc:  # not a valid repo id
            raise PriorError(
                f"{repo_id!r} is neither a folder nor a Hugging Face model id ({_first_line(exc)}); {_HOW_TO_POINT}"
            ) from None
        found = _from_folder(repo_id, Path(index).parent, prefer_fp16) if isinstance(index, str) else None
        if found is not None:
            return found
    return None


def _from_hub(repo_id: str, prefer_fp16: bool) -> Checkpoint:
    cached = _cached(repo_id, prefer_fp16)
    if cached is not None:
        return cached
    where = f"the Hugging Face cache ({constants.HF_HUB_CACHE})"
    if is_offline_mode():
        raise PriorError(
            f"prior {repo_id} is not in {where} and HF_HUB_OFFLINE is set; download it once online, or {_HOW_TO_POINT}"
        )
    try:
        files = [s.rfilename for s in HfApi().model_info(repo_id, timeout=HUB_TIMEOUT_S).siblings or []]
    except GatedRepoError:
        raise PriorError(
            f"prior {repo_id} is gated on the Hub; accept its licence and log in (hf auth login), or {_HOW_TO_POINT}"
        ) from None
    except RepositoryNotFoundError:
        raise PriorError(
            f"prior {repo_id} is not a model on the Hugging Face Hub (or it is private); "
            f"check the id, or {_HOW_TO_POINT}"
        ) from None
    except Exception as exc:  # noqa: BLE001 - whatever broke the connection, the user's options are the same
        raise PriorError(
            f"cannot reach the Hugging Face Hub for prior {repo_id} ({_first_line(exc)}) and it is not in {where}; "
            f"connect to the internet, or {_HOW_TO_POINT}"
        ) from None
    family = family_of_listing(set(files)) or MODELSCOPE
    chosen = choose_weights(files, prefer_fp16, family)
    if chosen is None or family.missing(set(files)):
        raise PriorError(f"{repo_id} on the Hub is not a diffusers text-to-video checkpoint; {_HOW_TO_POINT}")
    wanted = list(family.config_files) + ["tokenizer/*"] + [f for _, _, paths in chosen.values() for f in paths]
    try:
        folder = Path(snapshot_download(repo_id, allow_patterns=wanted))
    except Exception as exc:  # noqa: BLE001 - interrupted or refused downloads
        raise PriorError(
            f"downloading prior {repo_id} failed ({_first_line(exc)}); retry, or {_HOW_TO_POINT}"
        ) from None
    found = _from_folder(repo_id, folder, prefer_fp16)
    if found is None:
        raise PriorError(f"{repo_id} on the Hub did not download whole; retry, or {_HOW_TO_POINT}")
    return found


def materialised(model, what: str):
    """``model`` if every weight was in its files; PriorError when some stayed unloaded (meta)."""
    missing = [n for n, p in model.named_parameters() if p.is_meta]
    if missing:
        raise PriorError(
            f"the weights of {what} lack {len(missing)} tensors (e.g. {missing[0]}); "
            "the checkpoint does not fit its config: download or save it again"
        )
    return model
