"""Text-to-video priors and score distillation.

``load_prior`` gives a :class:`DiffusersPrior` for any TextToVideoSD checkpoint (the paper's
ModelScope model by default, ZeroScope, a local folder; epsilon SDS) and a :class:`WanPrior` for a
Wan 2.1 one (flow-matching SDS); ``make_tiny`` writes a tiny random checkpoint of either family
for tests and offline dry runs (its motion means nothing). diffusers and transformers
are imported only when a prior is actually built, so ``import livesketch`` stays fast.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from livesketch.prior.base import FlowSDSConfig, Prior, PromptEmbedding, SDSConfig
from livesketch.prior.checkpoint import DEFAULT_PRIOR, default_prior
from livesketch.prior.loading import load_prior

if TYPE_CHECKING:
    from livesketch.prior.diffusers_prior import DiffusersPrior
    from livesketch.prior.tiny import make_tiny
    from livesketch.prior.wan_prior import WanPrior

_LAZY = {
    "DiffusersPrior": "livesketch.prior.diffusers_prior",
    "WanPrior": "livesketch.prior.wan_prior",
    "make_tiny": "livesketch.prior.tiny",
}

__all__ = [
    "DEFAULT_PRIOR",
    "DiffusersPrior",
    "FlowSDSConfig",
    "Prior",
    "PromptEmbedding",
    "SDSConfig",
    "WanPrior",
    "default_prior",
    "load_prior",
    "make_tiny",
]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'livesketch.prior' has no attribute {name!r}")
