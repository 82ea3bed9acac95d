"""Keep diffusers/transformers/huggingface_hub quiet while livesketch loads or writes checkpoints.

Their progress bars and notices (e.g. "TextToVideoSDPipeline is deprecated") would drown the
CLI's one-line outputs; real problems still surface as exceptions.
"""

from __future__ import annotations

import logging

import diffusers
import transformers


def quiet_libraries() -> None:
    """Turn off the libraries' progress bars and log only their errors."""
    diffusers.utils.logging.disable_progress_bar()
    diffusers.utils.logging.set_verbosity_error()
    transformers.utils.logging.disable_progress_bar()
    transformers.utils.logging.set_verbosity_error()
    logging.getLogger("huggingface_hub").setLevel(logging.ERROR)
