"""Prompts longer than the text encoder reads (77 CLIP tokens) run on what it reads, and say so."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from transformers import CLIPTokenizer

import livesketch
from livesketch.prior.prompts import read_prompt
from livesketch.webapp.config import TINY, AppConfig
from livesketch.webapp.forms import DEFAULT_CHOICE, RunForm
from livesketch.webapp.handlers import run_page
from livesketch.webapp.jobs import JobRunner
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.results import ResultStore
from livesketch.webapp.services import Services

TOY_TOKENIZER = Path(livesketch.__file__).parent / "prior" / "toy" / "weights" / "tokenizer"
LONG = "A cat moving to the left, " + "slowly and gently along the ground while its tail waves, " * 6 + "then it jumps."


def test_read_prompt_counts_tokens_and_keeps_what_the_encoder_reads():
    tokenizer = CLIPTokenizer.from_pretrained(TOY_TOKENIZER)
    short = read_prompt(tokenizer, "A cat moving to the left.")
    assert not short.cut and short.max_tokens == 77 and short.used == "a cat moving to the left ."
    long = read_prompt(tokenizer, LONG)
    assert long.cut and long.tokens > 77
    kept = tokenizer(LONG, truncation=True, max_length=77).input_ids  # exactly what the encoder is fed
    assert long.used == tokenizer.decode(kept, skip_special_tokens=True).strip()
    assert long.used.startswith("a cat moving to the left") and "jumps" not in long.used
    assert f"{long.tokens} tokens" in long.notice() and "reads 77" in long.notice()


def test_the_page_runs_a_long_prompt_and_keeps_the_notice_beside_the_progress(tmp_path):
    config = AppConfig(prior=TINY, results_dir=tmp_path, steps=2, frames=2, size=32, preview_every=1, device="cpu")
    services = Services(config, JobRunner(config.queue_size), PriorProvider(tmp_path / "cache", "cpu"), ResultStore(tmp_path))
    sketch = livesketch.Sketch.from_strokes([np.array([[20, 20], [60, 30], [90, 70], [120, 110]], float)])
    svg = livesketch.static_animation(sketch, 1).frame_svg(0)
    form = RunForm(svg, LONG, DEFAULT_CHOICE, None, 0.5, 1.0, 0.01, 0.05, 0.1, 2, 2, 8, 7, False)
    updates = list(run_page(services, form))
    final = updates[-1][0]
    assert updates[-1][4].startswith("/a/") and "done." in final
    assert "the text encoder reads 77" in final and "jumps" not in final
    assert any("reads 77" in u[0] for u in updates if "<progress" in str(u[0]) and "step 1 " in str(u[0]))
    services.runner.shutdown()
